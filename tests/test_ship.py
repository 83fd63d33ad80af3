"""husls_lib.ship / writes: one door into the shipped folders, results files that identify
themselves, atomic writes, locked folders, listed checkpoints, validated bundles.

Each test is one of the attacks of the artefact-safety issue: it fails on the code before it."""
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from husls_lib import bundle as BU
from husls_lib import paths as P
from husls_lib import policy_files as PF
from husls_lib import scenarios as S
from husls_lib import recording as RC
from husls_lib import ship as SH
from husls_lib import study as ST
from husls_lib import writes as W

ROOT = Path(__file__).resolve().parent.parent
ENV = dict(os.environ, HUSLS_FAST="1")


def _cli(*args, timeout=300):
    return subprocess.run([sys.executable, "-m", *args], cwd=ROOT, env=ENV, capture_output=True, text=True,
                          timeout=timeout)


def _shipped_status() -> str:
    return subprocess.run(["git", "status", "--porcelain", "data", "figures"], cwd=ROOT, capture_output=True,
                          text=True).stdout


# ----------------------------------------------------------------------- the door --
@pytest.mark.parametrize("args", [
    # full-size subsets that replaced shipped files before
    ["husls_lib.reproduce", "--seeds", "10", "--duration", "10", "--reuse", "--out", "data/study",
     "--figures", "figures", "--scenarios", "baseline"],
    ["husls_lib.evaluate", "--policy", "data/policies/curriculum", "--episodes", "100", "--duration", "10",
     "--conditions", "neutral", "--no-cross-physics", "--out", "data/policies/curriculum"],
    ["husls_lib.scenarios", "--sweep", "--variants", "thesis", "--gains", "0.5", "--seeds", "10",
     "--out", "data/study"],
    ["husls_lib.scenarios", "--seeds", "10", "--scenarios", "neutral_balanced", "--balancer", "sagittal",
     "--gain", "0.2", "--out", "data/study"],
    ["husls_lib.train", "--steps", "1000000", "--variant", "baseline", "--overwrite", "--out",
     "data/policies/baseline"],
    ["husls_lib.export", "--policy", "data/policies/baseline", "--out", "data/policies/baseline/bundle"],
    ["husls_lib.robot", "--render", "figures/robot"],
    ["husls_lib.reference", "plot", "--out", "figures/reference_cycle"],
])
def test_no_command_but_ship_writes_a_shipped_folder(args):
    before = _shipped_status()
    r = _cli(*args)
    assert r.returncode == 2 and "shipped folder" in r.stderr and "Traceback" not in r.stderr, r.stderr[-1500:]
    assert _shipped_status() == before
    assert (P.POLICIES_DIR / "baseline" / "checkpoints").is_dir()


def test_check_output_refuses_shipped_folders_at_any_size(tmp_path):
    for p in (P.DATA_DIR, P.RESULTS_DIR, P.POLICIES_DIR / "x", P.FIGURES_DIR / "sub"):
        with pytest.raises(ValueError, match="shipped folder"):
            P.check_output(p)
    assert P.check_output(tmp_path / "new") == tmp_path / "new"


# ------------------------------------------------------------ results identify themselves --
def test_results_files_identify_themselves(tmp_path):
    src = P.RESULTS_DIR / "neutral.npz"
    shutil.copy(src, tmp_path / "static_reach.npz")  # a cell copied over another
    with pytest.raises(ValueError, match=r"static_reach.npz: meta.scenario is 'neutral'"):
        RC.load_results(tmp_path / "static_reach.npz", cell="static_reach")
    res = RC.load_results(src, cell="neutral")
    n = len(res["meta"]["seeds"])
    cut = {k: (v[:3] if isinstance(v, np.ndarray) and v.ndim and v.shape[0] == n else v) for k, v in res.items()}
    RC.save_results(cut, tmp_path / "neutral.npz")  # 3 trials under metadata that claims n
    with pytest.raises(ValueError, match=f"has 3 trials, meta.seeds lists {n}"):
        RC.load_results(tmp_path / "neutral.npz")
    (tmp_path / "junk.npz").write_bytes(b"not a zip")
    with pytest.raises(ValueError, match="junk.npz is unreadable"):
        RC.load_results(tmp_path / "junk.npz")


def test_reuse_refuses_a_file_of_another_cell(tmp_path):
    from husls_lib import reproduce as RP

    (tmp_path / "r").mkdir()
    shutil.copy(P.RESULTS_DIR / "neutral.npz", tmp_path / "r" / "static_reach.npz")
    with pytest.raises(ValueError, match="--reuse: .*static_reach.npz: meta.scenario"):
        RP.reproduce(RP.ReproduceConfig(seeds=10, duration=10.0, no_replays=True, out=str(tmp_path / "r"),
                                        figures=str(tmp_path / "f"), reuse=True, scenarios=("static_reach",)),
                     progress=False)


def test_reuse_and_ship_refuse_a_cell_made_by_another_policy(tmp_path, study):
    """A reused or shipped cell must be the run's policy's: its recorded path, and its recorded
    checkpoint sha256 where the file has one (every file written since 2026-12-18)."""
    from husls_lib import reproduce as RP
    from husls_lib.policy_files import policy_digest

    (tmp_path / "r").mkdir()
    res = RC.load_results(P.RESULTS_DIR / "neutral.npz")
    RC.save_results(dict(res, meta={**res["meta"], "policy": "data/policies/curriculum_s1"}), tmp_path / "r" / "neutral.npz")
    cfg = RP.ReproduceConfig(seeds=30, duration=10.0, masses=(), controllers=(), out=str(tmp_path / "r"),
                             figures=str(tmp_path / "f"), reuse=True, scenarios=("neutral",))
    with pytest.raises(ValueError, match=r"--reuse: .*neutral.npz was made by another policy \(policy "
                                         r"'data/policies/curriculum_s1', this run's is 'data/policies/curriculum'\)"):
        RP.reproduce(cfg, progress=False)
    RC.save_results(dict(res, meta={**res["meta"], "policy_sha256": "0" * 64}), tmp_path / "r" / "neutral.npz")
    with pytest.raises(ValueError, match="made by another policy \\(policy_sha256 000000000000"):
        RP.reproduce(cfg, progress=False)
    good = {**res["meta"], "policy_sha256": policy_digest(P.POLICIES_DIR / "curriculum")}
    assert RC.policy_difference(good, P.POLICIES_DIR / "curriculum") is None
    tmp, _ = study
    sub = tmp_path / "sub"
    shutil.copytree(tmp / "results", sub)
    RC.save_results(dict(res, meta={**res["meta"], "policy_sha256": "0" * 64}), sub / "neutral.npz")
    with pytest.raises(ValueError, match="neutral.npz was not made by the shipped policy"):
        SH.ship("results", sub, tmp / "figures")


def _study_files():
    from husls_lib import reproduce as RP

    return ([f"{c}.npz" for c in S.SCENARIOS] + [RP.mass_file(c, m) for m in ST.MASS_LEVELS for c in ST.MASS_CELLS]
            + [RP.controller_file(c) for c in ST.STUDY_CONTROLLERS])


STUDY_FILES = _study_files()  # every file of the shipped study (the cells, the mass and the arm-controller cells)


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """The shipped study recomputed from copies of its files (--reuse: no simulation)."""
    from husls_lib import reproduce as RP

    tmp = tmp_path_factory.mktemp("study")
    (tmp / "results").mkdir()
    for f in STUDY_FILES:
        shutil.copy(P.RESULTS_DIR / f, tmp / "results" / f)
    meta = RC.load_results(P.RESULTS_DIR / "baseline.npz")["meta"]
    out = RP.reproduce(RP.ReproduceConfig(seeds=len(meta["seeds"]), duration=meta["duration_s"], no_replays=True,
                                          out=str(tmp / "results"), figures=str(tmp / "figures"), reuse=True),
                       progress=False)
    return tmp, out


def test_results_md_records_its_inputs_and_ship_checks_them(study, tmp_path, monkeypatch):
    from husls_lib import report as RE

    tmp, out = study
    rec = RE.recorded_digests(tmp / "figures" / "results.md")
    assert set(rec) == set(STUDY_FILES)
    assert rec == RE.input_digests(tmp / "results" / f for f in STUDY_FILES)
    assert not list((tmp / "figures").glob(".staging-*")) and not list((tmp / "results").glob(".staging-*"))
    dest_r, dest_f = tmp_path / "data_results", tmp_path / "figs"
    monkeypatch.setattr(P, "RESULTS_DIR", dest_r)
    monkeypatch.setattr(P, "FIGURES_DIR", dest_f)
    done = SH.ship("results", tmp / "results", tmp / "figures")
    assert {p.name for p in done} >= {"baseline.npz", "results.md", "factorial.png", "torque_demand.pdf"}
    assert (dest_r / "neutral.npz").read_bytes() == (tmp / "results" / "neutral.npz").read_bytes()
    # a subset, or result files that are not the ones the table was made from, are refused
    sub = tmp_path / "subset"
    shutil.copytree(tmp / "results", sub)
    (sub / "neutral_balanced.npz").unlink()
    with pytest.raises(ValueError, match=r"study cells missing: \['neutral_balanced.npz'\]"):
        SH.ship("results", sub, tmp / "figures")
    shutil.copy(tmp / "results" / "neutral_balanced.npz", sub / "neutral_balanced.npz")
    res = RC.load_results(sub / "neutral.npz")
    RC.save_results(dict(res, meta={**res["meta"], "wall_time_s": 0.0}), sub / "neutral.npz")  # other bytes
    with pytest.raises(ValueError, match="made from other result files"):
        SH.ship("results", sub, tmp / "figures")
    # an arm controller's cell (reproduce --controllers) ships only with the table made from it
    shutil.copy(tmp / "results" / "neutral.npz", sub / "neutral.npz")
    shutil.copy(tmp / "results" / "neutral_balanced.npz", sub / "neutral_balanced_momentum.npz")
    with pytest.raises(ValueError, match="made from other result files"):
        SH.ship("results", sub, tmp / "figures")
    # a table that drops a section or an input of the shipped one (here: reproduce --controllers) is refused
    assert RE.dropped_content(dest_f / "results.md", tmp / "figures" / "results.md") == []
    thin = tmp_path / "thin"
    shutil.copytree(tmp / "figures", thin)
    md = (thin / "results.md").read_text()
    head = "\n## Each arm controller in unperturbed walking"
    cut = md[md.index(head):md.index("\n## ", md.index(head) + 5)]
    (thin / "results.md").write_text(md.replace(cut, ""))
    with pytest.raises(ValueError, match="drops what the shipped table holds: .*Each arm controller"):
        SH.ship("results", tmp / "results", thin)
    (thin / "results.md").write_text(md.replace("* `neutral_balanced_qp.npz`", "* `gone.npz`"))
    assert RE.dropped_content(dest_f / "results.md", thin / "results.md") == ["input neutral_balanced_qp.npz"]


def test_ship_refuses_incomplete_sweeps_evaluations_and_running_runs(tmp_path):
    sweep = json.loads((P.RESULTS_DIR / S.SWEEP_FILE).read_text())
    part = dict(sweep, rows=sweep["rows"][:2])
    (tmp_path / "gain_sweep.json").write_text(json.dumps(part))
    with pytest.raises(ValueError, match="2 rows"):
        SH.ship("sweep", tmp_path / "gain_sweep.json")
    (tmp_path / "gain_sweep.json").write_text(json.dumps({k: v for k, v in sweep.items() if k != "trial_scheme"}))
    with pytest.raises(ValueError, match="draw scheme repeat"):
        SH.ship("sweep", tmp_path / "gain_sweep.json")
    ev = json.loads((P.POLICIES_DIR / "curriculum" / "evaluation.json").read_text())
    from husls_lib import evaluate as EV
    from husls_lib import walking_bar as WB

    have = {r["condition"] for r in ev["conditions"]}  # the shipped file predates the envelope rows
    ev["conditions"] += [dict(ev["conditions"][1], condition=c) for c in WB.ENVELOPE if c not in have]
    (tmp_path / "ev").mkdir()
    (tmp_path / "ev" / "evaluation.json").write_text(json.dumps(ev))  # and the distinct episodes
    with pytest.raises(ValueError, match="draw scheme repeat"):
        SH.ship("evaluation", tmp_path / "ev", P.POLICIES_DIR / "curriculum")
    ev["config"]["trial_scheme"] = "distinct"
    one = dict(ev, conditions=ev["conditions"][:1])
    (tmp_path / "ev" / "evaluation.json").write_text(json.dumps(one))
    with pytest.raises(ValueError, match="conditions"):
        SH.ship("evaluation", tmp_path / "ev", P.POLICIES_DIR / "curriculum")
    (tmp_path / "ev" / "evaluation.json").write_text(json.dumps(dict(ev, cross_physics=[])))
    with pytest.raises(ValueError, match="cross-physics rows missing"):
        SH.ship("evaluation", tmp_path / "ev", P.POLICIES_DIR / "curriculum")
    (tmp_path / "ev" / "evaluation.json").write_text(json.dumps(dict(ev, checkpoint_sha256="0" * 64)))
    with pytest.raises(ValueError, match="evaluate the shipped policy"):
        SH.ship("evaluation", tmp_path / "ev", P.POLICIES_DIR / "curriculum")
    meta = json.loads((P.POLICIES_DIR / "curriculum" / "run.json").read_text())
    digest = meta["checkpoint_sha256"][str(meta["checkpoints"][-1])]
    (tmp_path / "ev" / "evaluation.json").write_text(json.dumps(dict(ev, checkpoint_sha256=digest)))  # complete;
    # its corner bands are not
    (tmp_path / "ev" / EV.CORNER_BANDS_NAME).write_text(json.dumps({"checkpoint_sha256": "0" * 64, "rows": []}))
    with pytest.raises(ValueError, match="ran another checkpoint"):
        SH.ship("evaluation", tmp_path / "ev", P.POLICIES_DIR / "curriculum")
    run = tmp_path / "run"
    shutil.copytree(P.POLICIES_DIR / "baseline", run, ignore=shutil.ignore_patterns("bundle", "*.mp4"))
    meta = json.loads((run / "run.json").read_text())
    (run / "run.json").write_text(json.dumps(dict(meta, status="running")))
    with pytest.raises(ValueError, match="only a finished run is shipped"):
        SH.ship("policy", run, "x")


def test_ship_policy_swaps_in_a_verified_copy(tmp_path, monkeypatch):
    data = tmp_path / "data"
    monkeypatch.setattr(P, "POLICIES_DIR", data / "policies")
    monkeypatch.setattr(P, "DATA_DIR", data)
    monkeypatch.setattr(P, "SHIPPED_DIRS", (data,))
    run = tmp_path / "runs_copy"
    shutil.copytree(P.ROOT / "data" / "policies" / "baseline", run, ignore=shutil.ignore_patterns("bundle", "*.mp4"))
    meta = json.loads((run / "run.json").read_text())
    (run / "run.json").write_text(json.dumps(dict(meta, status="finished")))
    (data / "policies" / "b").mkdir(parents=True)
    (data / "policies" / "b" / "stale.txt").write_text("old")
    dest, = SH.ship("policy", run, "b")
    assert dest == data / "policies" / "b" and not (P.ROOT / "data" / "policies" / "b").exists()  # never the checkout's
    assert not (dest / "stale.txt").exists() and PF.listed_checkpoint(dest)[1] == meta["checkpoints"][-1]
    assert json.loads((dest / "run.json").read_text())["shipped_from"]
    assert not [p for p in dest.parent.iterdir() if p.name.startswith(".staging-")]


# ------------------------------------------------------------------ atomic writes, locks --
def test_a_failed_write_leaves_the_old_file(tmp_path):
    f = tmp_path / "run.json"
    W.write_json(f, {"a": 1})
    with pytest.raises(ValueError):
        W.write_json(f, {"a": float("nan")})  # refused before a byte is written
    with pytest.raises(OSError):
        with W.atomic_path(f) as tmp:
            tmp.write_text("{half")
            raise OSError(28, "No space left on device")  # a full disk mid-write
    assert json.loads(f.read_text()) == {"a": 1} and [p.name for p in tmp_path.iterdir()] == ["run.json"]


def test_a_killed_writer_leaves_no_partial_figure(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig = plt.figure()
    W.save_figure(fig, tmp_path / "a")
    old = (tmp_path / "a.png").read_bytes()
    code = ("import os, signal, matplotlib; matplotlib.use('Agg'); import matplotlib.pyplot as plt; "
            "from husls_lib import writes as W; fig = plt.figure(); "
            "fig.savefig = lambda p, **k: (open(p, 'wb').write(b'x'), os.kill(os.getpid(), signal.SIGKILL)); "
            f"W.save_figure(fig, {str(tmp_path / 'a')!r})")
    r = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, timeout=120)
    assert r.returncode == -9
    assert (tmp_path / "a.png").read_bytes() == old  # not a 0-byte or 1-byte PNG
    with W.folder_lock(tmp_path):  # the next writer clears the killed one's temporary file
        assert not [p for p in tmp_path.iterdir() if p.name.startswith(W.TMP_PREFIX)]


def test_stale_staging_folders_go_at_the_next_start(tmp_path):
    (tmp_path / ".staging-abc").mkdir()
    (tmp_path / ".staging-abc" / "x.npz").write_bytes(b"1")
    with W.folder_lock(tmp_path):
        assert not (tmp_path / ".staging-abc").exists()


def _hold_lock(folder, seconds=60):
    code = (f"import time; from husls_lib import writes as W\nwith W.folder_lock({str(folder)!r}):\n"
            f"    print('held', flush=True); time.sleep({seconds})")
    proc = subprocess.Popen([sys.executable, "-c", code], cwd=ROOT, stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "held"
    return proc


def test_a_second_writer_is_refused(tmp_path):
    from husls_lib import train as T

    run = tmp_path / "run"
    shutil.copytree(P.POLICIES_DIR / "baseline", run, ignore=shutil.ignore_patterns("bundle", "*.mp4"))
    before = sorted(p.relative_to(run) for p in run.rglob("*"))
    proc = _hold_lock(run)
    try:
        assert W.is_locked(run)
        with pytest.raises(ValueError, match=r"being written by another process \(pid \d+\)"):
            T.train(T.RunConfig(preset="smoke", variant="baseline", out=str(run), overwrite=True), progress=False)
        with pytest.raises(ValueError, match="being written by another process"):
            SH.ship("policy", run, "x")
    finally:
        proc.kill()
        proc.wait()
    after = sorted(p.relative_to(run) for p in run.rglob("*") if p.name != W.LOCK_NAME)
    assert after == before  # nothing deleted
    time.sleep(0.1)
    assert not W.is_locked(run)  # a dead holder releases it


# ----------------------------------------------------------------- listed checkpoints --
def test_only_listed_checkpoints_load(tmp_path):
    run = tmp_path / "baseline"
    shutil.copytree(P.POLICIES_DIR / "baseline", run, ignore=shutil.ignore_patterns("bundle", "*.mp4"))
    ckpt, step = PF.latest_checkpoint(run)
    shutil.copytree(ckpt, run / "checkpoints" / f"{step + 1:012d}")  # a complete, unlisted newer one
    with pytest.raises(ValueError, match="is not listed with a sha256"):
        PF.load_policy(run)
    assert PF.listed_checkpoint(run, allow_unlisted=True)[1] == step + 1
    shutil.rmtree(run / "checkpoints" / f"{step + 1:012d}")
    meta = json.loads((run / "run.json").read_text())
    (run / "run.json").write_text(json.dumps(dict(meta, variant="sl")))  # run.json and checkpoint disagree
    with pytest.raises(ValueError, match="contradicts itself"):
        PF.load_policy(run)
    from husls_lib import export as EX

    with pytest.raises(ValueError, match="contradicts itself"):
        EX.export(run, tmp_path / "bundle")
    (run / "run.json").write_text("")  # a 0-byte run.json (full disk)
    with pytest.raises(ValueError, match="run.json is not valid JSON"):
        PF.policy_variant(run)


# -------------------------------------------------------------------- bundle validation --
def _spoiled_bundle(tmp_path, **changes):
    out = tmp_path / "b"
    shutil.copytree(P.POLICIES_DIR / "baseline" / "bundle", out, dirs_exist_ok=True)
    with np.load(out / BU.NPZ) as z:
        arrays = {k: z[k] for k in z.files}
    for k, v in changes.items():
        arrays[k] = v(arrays[k]) if callable(v) else v
    np.savez(out / BU.NPZ, **arrays)
    return _resign(out)


def _resign(out):
    """Record the npz's new sha256 (to test the checks behind the digest)."""
    meta = json.loads((out / BU.META).read_text())
    (out / BU.META).write_text(json.dumps(dict(meta, npz_sha256=BU.file_digest(out / BU.NPZ))))
    return out


def test_a_changed_or_corrupt_bundle_is_refused_in_one_line(tmp_path):
    """policy.json records policy.npz's sha256: a changed finite weight, a flipped byte or a missing
    digest is a one-line ValueError; so is a flipped byte in a results file under --reuse."""
    out = tmp_path / "b"
    shutil.copytree(P.POLICIES_DIR / "baseline" / "bundle", out)
    assert BU.load(out).meta["npz_sha256"] == BU.file_digest(out / BU.NPZ)
    with np.load(out / BU.NPZ) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["W0"] = arrays["W0"] * 1.01  # finite, plausible, wrong
    np.savez(out / BU.NPZ, **arrays)
    with pytest.raises(ValueError, match="b/policy.npz is not the file policy.json records"):
        BU.load(out)
    shutil.copy(P.POLICIES_DIR / "baseline" / "bundle" / BU.NPZ, out / BU.NPZ)
    raw = bytearray((out / BU.NPZ).read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    (out / BU.NPZ).write_bytes(bytes(raw))
    with pytest.raises(ValueError, match="not the file policy.json records"):
        BU.load(out)
    _resign(out)  # the digest recorded for the corrupt file: the zip's own CRC is what refuses it now
    with pytest.raises(ValueError, match="policy.npz is unreadable"):
        BU.load(out)
    meta = json.loads((out / BU.META).read_text())
    del meta["npz_sha256"]
    (out / BU.META).write_text(json.dumps(meta))
    with pytest.raises(ValueError, match="records no npz_sha256"):
        BU.load(out)
    raw = bytearray((P.RESULTS_DIR / "baseline.npz").read_bytes())
    raw[len(raw) // 2] ^= 0xFF
    (tmp_path / "r").mkdir()
    (tmp_path / "r" / "baseline.npz").write_bytes(bytes(raw))
    with pytest.raises(ValueError, match="baseline.npz is unreadable"):
        RC.load_results(tmp_path / "r" / "baseline.npz")
    assert P.is_shipped(P.BUNDLED_DIR / "policies" / "baseline")  # a wheel's bundled policies are shipped


def test_bundle_validates_at_load(tmp_path, monkeypatch):
    nan = _spoiled_bundle(tmp_path, W1=lambda w: np.where(np.arange(w.size).reshape(w.shape) == 5, np.nan, w))
    with pytest.raises(ValueError, match=r"b/policy.npz: non-finite values in \['W1'\]"):
        BU.load(nan)
    with pytest.raises(ValueError, match="obs_std has 1 values <= 0"):
        BU.load(_spoiled_bundle(tmp_path, obs_std=lambda s: np.where(np.arange(s.size) == 0, 0.0, s)))
    with pytest.raises(ValueError, match=r"W1 is float\d+ \(256, 7\)"):  # a middle layer, refused at load
        BU.load(_spoiled_bundle(tmp_path, W1=np.zeros((256, 7))))
    big = _spoiled_bundle(tmp_path, W0=np.zeros((59, 256)))
    with np.load(big / BU.NPZ) as z:
        arrays = {k: z[k] for k in z.files}
    arrays["W0"] = np.zeros((4000, 256), np.float32)  # far larger than the header's expected shape
    np.savez_compressed(big / BU.NPZ, **arrays)
    _resign(big)
    read = []
    monkeypatch.setattr(np, "load", lambda *a, **k: read.append(a) or pytest.fail("array data read"))
    with pytest.raises(ValueError, match=r"W0 is float32 \(4000, 256\)"):
        BU.load(big)
    assert not read


def test_every_shipped_json_is_strict():
    def refuse(c):
        raise ValueError(f"bare {c}")
    for f in sorted(list(P.DATA_DIR.rglob("*.json")) + list(P.FIGURES_DIR.rglob("*.json"))):
        try:
            json.loads(f.read_text(), parse_constant=refuse)
        except ValueError as err:
            pytest.fail(f"{f.relative_to(P.ROOT)}: {err}")


def test_a_refused_command_leaves_no_folder(tmp_path):
    with pytest.raises(ValueError, match="boom"):
        with W.folder_lock(tmp_path / "new"):
            raise ValueError("boom")
    assert not (tmp_path / "new").exists()
    r = _cli("husls_lib.evaluate", "--policy", "data/policies/baseline", "--conditions", "neutral",
             "--out", str(tmp_path / "ev"))  # neutral needs an sl policy: refused inside evaluate()
    assert r.returncode == 2 and "needs a 'sl' policy" in r.stderr and "Traceback" not in r.stderr, r.stderr[-800:]
    assert not (tmp_path / "ev").exists()


def test_a_run_json_without_variant_is_named(tmp_path):
    (tmp_path / "run.json").write_text(json.dumps({"status": "finished"}))
    with pytest.raises(ValueError, match="run.json names no variant"):
        PF.policy_variant(tmp_path)
    r = _cli("husls_lib.view", "--policy", str(tmp_path), "--headless", "--seconds", "0.2",
             "--out", str(tmp_path / "x.npz"))
    assert r.returncode == 2 and "names no variant" in r.stderr and "Traceback" not in r.stderr, r.stderr[-800:]


def test_push_tables_ship_only_at_the_protocols_size(tmp_path, monkeypatch):
    monkeypatch.setattr(P, "DATA_DIR", tmp_path / "data")
    row = {"controller": "off", "direction": "y+", "trials": 20}
    table = {"rows": [row, dict(row, controller="momentum")], "impulses": [40, 55, 65, 75]}
    (tmp_path / "t").mkdir()
    (tmp_path / "t" / "push_table.json").write_text(json.dumps(table))
    out, = SH.ship("push", [tmp_path / "t"], "push_x")
    assert json.loads((out / "push_table_0.json").read_text()) == table
    for bad, says in ((dict(table, rows=[dict(r, trials=10) for r in table["rows"]]), "quick look"),
                      (dict(table, rows=[dict(row, controller="qp"), dict(row, controller="momentum")]), "'off'"),
                      (dict(table, impulses=[40, 60]), "quick look"), ({"rows": []}, "not a push table")):
        (tmp_path / "t" / "push_table.json").write_text(json.dumps(bad))
        with pytest.raises(ValueError, match=says):
            SH.ship("push", [tmp_path / "t"], "push_x")


HOLD = """
import sys, time
from husls_lib import writes as W
with W.folder_lock(sys.argv[1]):
    print("held", flush=True)
    time.sleep(60)
"""

KILLED = """
import os, shutil, signal, sys
from pathlib import Path
from husls_lib import paths as P, ship as SH
P.DATA_DIR, P.RESULTS_DIR = Path(sys.argv[1]), Path(sys.argv[1]) / "results"
real = shutil.copyfile
def half_then_die(src, dst):  # the process dies half-way through staging the file
    Path(dst).write_bytes(Path(src).read_bytes()[:1000])
    os.kill(os.getpid(), signal.SIGKILL)
shutil.copyfile = half_then_die
SH.ship("sweep", sys.argv[2])
"""


def test_a_second_ship_is_refused_while_one_publishes(tmp_path, monkeypatch):
    """ship holds one lock on data/ across its destinations: a concurrent ship is a one-line refusal."""
    data = tmp_path / "data"
    data.mkdir()
    monkeypatch.setattr(P, "DATA_DIR", data)
    monkeypatch.setattr(P, "RESULTS_DIR", data / "results")
    holder = subprocess.Popen([sys.executable, "-c", HOLD, str(data)], stdout=subprocess.PIPE, text=True)
    try:
        assert holder.stdout.readline().strip() == "held"
        with pytest.raises(ValueError, match=r"data is being written by another process \(pid \d+\)"):
            SH.ship("sweep", P.ROOT / "data" / "study" / S.SWEEP_FILE)
    finally:
        holder.kill()
        holder.wait()
    assert not (data / "results" / S.SWEEP_FILE).exists()
    SH.ship("sweep", P.ROOT / "data" / "study" / S.SWEEP_FILE)  # the lock died with its holder
    assert (data / "results" / S.SWEEP_FILE).read_bytes() == (P.ROOT / "data" / "study" / S.SWEEP_FILE).read_bytes()


def test_a_killed_ship_leaves_the_old_file_and_its_staging_is_cleaned_and_ignored(tmp_path, monkeypatch):
    data = tmp_path / "data"
    (data / "results").mkdir(parents=True)
    (data / "results" / S.SWEEP_FILE).write_text("old")
    r = subprocess.run([sys.executable, "-c", KILLED, str(data), str(P.RESULTS_DIR / S.SWEEP_FILE)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == -9
    stale = [p.name for p in (data / "results").iterdir() if p.name != S.SWEEP_FILE]
    assert len(stale) == 1 and stale[0].startswith(W.TMP_PREFIX)  # half a file, under a staging name
    assert (data / "results" / S.SWEEP_FILE).read_text() == "old"
    ignored = subprocess.run(["git", "check-ignore", "-q", f"data/study/{stale[0]}"], cwd=P.ROOT)
    assert ignored.returncode == 0, f"{stale[0]} is not git-ignored"
    monkeypatch.setattr(P, "DATA_DIR", data)
    monkeypatch.setattr(P, "RESULTS_DIR", data / "results")
    SH.ship("sweep", P.ROOT / "data" / "study" / S.SWEEP_FILE)
    assert sorted(p.name for p in (data / "results").iterdir()) == [S.SWEEP_FILE]  # stale staging removed


def test_written_and_shipped_files_honour_the_umask(tmp_path):
    """atomic_path's temporary files are 0600; the file it leaves has the mode open() would give."""
    old = os.umask(0o022)
    try:
        assert (W.write_text(tmp_path / "a.md", "x").stat().st_mode & 0o777) == 0o644
        done = W.replace_files({"b.md": tmp_path / "a.md"}, tmp_path / "dest")
        assert (done[0].stat().st_mode & 0o777) == 0o644
        folder = W.swap_folder({"c.md": tmp_path / "a.md"}, tmp_path / "swapped")
        assert (folder.stat().st_mode & 0o777) == 0o755
        os.umask(0o077)
        assert (W.write_text(tmp_path / "d.md", "x").stat().st_mode & 0o777) == 0o600
    finally:
        os.umask(old)


def test_ship_is_a_generic_publisher_over_the_producers_declarations():
    """Every kind but the experiments folder's is declared by the module that writes it; each kind's
    CLI arguments are its producer's parameters (one declaration, no translation)."""
    import inspect

    for kind, k in SH.KINDS.items():
        assert k.publication.__module__ != "husls_lib.ship" or kind == "experiment", kind
        params = set(inspect.signature(k.publication).parameters)
        dests = {kw.get("dest", name.lstrip("-").replace("-", "_")) for name, kw in k.args}
        assert dests == params, (kind, dests, params)
    assert len(Path(SH.__file__).read_text().splitlines()) <= 250
    with pytest.raises(ValueError, match="allowed"):
        SH.ship("nothing")


def test_refresh_makes_a_shipped_folders_metadata_relative(tmp_path, monkeypatch):
    data = tmp_path / "data"
    monkeypatch.setattr(P, "DATA_DIR", data)
    monkeypatch.setattr(P, "SHIPPED_DIRS", (data,))
    folder = data / "policies" / "x"
    shutil.copytree(P.ROOT / "data" / "policies" / "baseline", folder, ignore=shutil.ignore_patterns("bundle", "*.mp4"))
    meta = json.loads((folder / "run.json").read_text())
    (folder / "run.json").write_text(json.dumps(dict(meta, command=f"train --out {P.ROOT}/runs/x")))
    done = SH.ship("refresh", folder)
    again = json.loads((folder / "run.json").read_text())
    assert str(P.ROOT) not in again["command"] and again["checkpoint_sha256"] == meta["checkpoint_sha256"]
    assert folder / "run.json" in done and PF.listed_checkpoint(folder)[1] == meta["checkpoints"][-1]
