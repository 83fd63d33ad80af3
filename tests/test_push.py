"""husls_lib.push: a pelvis impulse during walking, its sweep and the maximum recoverable impulse."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from husls_lib import paths as P
from husls_lib import report as RE
from husls_lib import push as PU
from husls_lib import scenarios as S

ROOT = Path(__file__).resolve().parent.parent


@pytest.fixture(scope="module")
def policy():
    from husls_lib.policy_files import POLICIES_DIR, load_any

    return load_any(POLICIES_DIR / "curriculum")


def test_a_large_push_topples_the_walker_that_survives_without_it(policy):
    cfg = S.ScenarioConfig(duration=4.0, seeds=(0,))
    built = S.setup("neutral", cfg)
    calm = PU.run_push_trial("neutral", policy, 0, PU.PushConfig(impulse=0.0, earliest=2.0), cfg, built=built)
    hard = PU.run_push_trial("neutral", policy, 0, PU.PushConfig(impulse=200.0, earliest=2.0), cfg, built=built)
    assert calm["survived"] and calm["push_step"] >= 100
    assert not hard["survived"] and hard["fall_step"] > hard["push_step"] == calm["push_step"]
    assert hard["impulse_applied"] == pytest.approx(200.0)
    side = PU.run_push_trial("neutral", policy, 0, PU.PushConfig(impulse=0.0, earliest=2.0, phase="double"), cfg,
                             built=built)
    assert side["push_step"] >= 100 and side["push_step"] != calm["push_step"]  # another phase, another step


@pytest.mark.parametrize("kw, match", [({"direction": "up"}, "direction 'up'"), ({"impulse": float("nan")}, "impulse nan"),
                                       ({"phase": "flight"}, "phase 'flight'"), ({"duration": 0.0}, "duration 0.0")])
def test_bad_pushes_are_refused(kw, match):
    with pytest.raises(ValueError, match=match):
        PU.PushConfig(**kw).validated()


def test_push_cli(tmp_path):
    env = dict(os.environ, HUSLS_FAST="1")
    # 5 s: the push comes in the first left single support after 3 s, and a fall takes ~0.7 s to register
    r = subprocess.run([sys.executable, "-m", "husls_lib.push", "--impulses", "0", "150", "--seeds", "1",
                        "--trial-seconds", "5", "--out", str(tmp_path / "p")], cwd=ROOT, env=env,
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr[-1500:]
    out = json.loads((tmp_path / "p" / "push_sweep.json").read_text())
    assert [lv["survived"] for lv in out["levels"]] == [1, 0] and out["push"]["direction"] == "y+"
    r = subprocess.run([sys.executable, "-m", "husls_lib.push", "--impulses", "0", "--out", "data/study"],
                       cwd=ROOT, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 2 and "shipped folder" in r.stderr and "Traceback" not in r.stderr


def test_controllers_are_compared_on_the_same_seeds(policy, tmp_path):
    cfg = S.ScenarioConfig(duration=3.2, seeds=(0, 1))
    push = PU.PushConfig(earliest=2.0)
    res = PU.compare_controllers(policy, ["off", "momentum"], ["y+"], [0.0, 200.0], push, cfg,
                                 progress=False, n_boot=20)
    off, mom = res["sweeps"]["off", "y+"], res["sweeps"]["momentum", "y+"]
    np.testing.assert_array_equal(off["seeds"], mom["seeds"])
    assert off["survived"][0].all() and not off["survived"][1].any()  # 0 N s walks on, 200 N s topples
    rows = {r["controller"]: r for r in res["rows"]}
    assert rows["momentum"]["diff_n_s"] is not None and "diff_n_s" not in rows["off"]
    assert "momentum" in RE.format_push_table(res["rows"])
    with pytest.raises(ValueError, match="unknown controller 'pid'"):
        PU.controller_cell("pid")


def test_the_push_command_round_trips_and_checks_its_values():
    from husls_lib import commands as CM

    cmd = PU.PushCommand(impulses=(0.0, 45.5, 90.0), seeds=5, controllers=("off", "momentum"),
                         directions=("y+", "y-"), hardware_limits=True, out="runs/push_x").validated()
    line = cmd.command()
    assert line.startswith("python -m husls_lib.push") and "--hardware-limits" in line
    assert CM.parse_command(PU.PushCommand, line) == cmd
    for bad, says in ((dict(seeds=0), "seeds 0"), (dict(impulses=(-1.0,)), "impulses -1"),
                      (dict(controllers=("pid",)), "unknown controller"), (dict(directions=("y+",)), "needs controllers"),
                      (dict(trial_seconds=2.0), "trial_seconds 2")):
        with pytest.raises(ValueError, match=says):
            PU.PushCommand(**bad).validated()


def test_reproduce_push_runs_the_protocol_table_draws_and_reuses(tmp_path, monkeypatch):
    """reproduce --push: every protocol row is a push_table.json of every controller, paired; the
    table section and the figure follow; --reuse reads a row whose command matches instead of running."""
    import matplotlib

    matplotlib.use("Agg")
    from husls_lib import figures as F
    from husls_lib import push as PU
    from husls_lib import reproduce as RP

    monkeypatch.setattr(PU, "PUSH_PROTOCOL", {"y+": (("y+",), False, (30.0, 150.0))})
    cfg = RP.ReproduceConfig(push=True, push_seeds=2, push_seconds=5.0)
    tables = RP.run_push(cfg, tmp_path / "push", P.POLICIES_DIR, reuse=False)
    rows = tables["y+"]["rows"]
    assert [r["controller"] for r in rows] == list(PU.PUSH_CONTROLLERS)
    assert all(r["survived"][0] == 2 and r["survived"][1] == 0 for r in rows)  # 30 N s walks on, 150 N s falls
    assert (tmp_path / "push" / "y+" / "push_table.json").is_file()
    md = RE.format_markdown(dict(_empty_tables(), push=RE.push_rows(tables)))
    assert "## Push recovery" in md and "| y+ | qp |" in md
    from husls_lib.writes import save_figure

    save_figure(F.push_recovery(tables), tmp_path / "fig")
    assert (tmp_path / "fig.png").stat().st_size > 1000
    monkeypatch.setattr(PU, "run_command", lambda cmd: (_ for _ in ()).throw(AssertionError("ran again")))
    saved = json.loads((tmp_path / "push" / "y+" / "push_table.json").read_text())
    assert RP.run_push(cfg, tmp_path / "push", P.POLICIES_DIR, reuse=True)["y+"] == saved


def _empty_tables() -> dict:
    """The parts format_markdown always reads, empty."""
    return {"contrasts": [], "verdicts": [], "pooled_grf": {}, "falls": {}, "summaries": {}, "thesis_name": {}}


def test_the_push_figure_of_the_shipped_tables(tmp_path):
    tables = sorted((P.DATA_DIR / "experiments" / "push_tables_curriculum").glob("push_table_*.json"))
    out = PU.run_command(PU.PushCommand(figure=tuple(map(str, tables)), out=str(tmp_path)))
    assert list(out["tables"]) == ["y+", "y-", "y+ limits"] and (tmp_path / "push_recovery.png").stat().st_size > 1000
    with pytest.raises(FileNotFoundError, match="does not exist"):
        PU.run_command(PU.PushCommand(figure=("nope.json",), out=str(tmp_path)))
    with pytest.raises(ValueError, match="runs no --controllers"):
        PU.PushCommand(figure=("a.json",), controllers=("off",)).validated()


def test_push_thresholds_run_ship_and_refuse_a_changed_record(policy, tmp_path):
    from husls_lib import ship as SH

    cmd = PU.PushCommand(controllers=("off", "thesis"), directions=("y+",), thresholds=True, seeds=2,
                         trial_seconds=3.6, tolerance=40.0, out=str(tmp_path / "t"))
    rec = PU.run_command(cmd)
    PU.check_thresholds(json.loads((tmp_path / "t" / PU.THRESHOLDS_FILE).read_text()))
    assert rec["trial_scheme"] == "distinct" and "--thresholds" in rec["command"]
    for e in rec["directions"]["y+"]["per_seed"]["off"]:
        assert e["outcomes"] and all(isinstance(ok, bool) for _, ok in e["outcomes"])
    bad = json.loads((tmp_path / "t" / PU.THRESHOLDS_FILE).read_text())
    bad["directions"]["y+"]["rows"][0]["i50"] = 1.0
    with pytest.raises(ValueError, match="do not recompute"):
        PU.check_thresholds(bad)
    with pytest.raises(ValueError, match="quick look"):
        SH.ship("experiment", tmp_path / "t", "push_thresholds_test")
    with pytest.raises(ValueError, match="thresholds needs controllers"):
        PU.PushCommand(thresholds=True).validated()


def test_the_push_thresholds_figure_of_the_shipped_records(tmp_path):
    files = sorted((P.DATA_DIR / "experiments" / "push_thresholds_curriculum").glob("push_thresholds_*.json"))
    assert len(files) == len(PU.PUSH_PROTOCOL)
    out = PU.draw_figure(files, tmp_path)
    assert [p.name for p in out["figure"]] == ["push_thresholds.png", "push_thresholds.pdf"]
    assert all(p.stat().st_size > 10_000 for p in out["figure"]) and len(out["tables"]) == 3
    with pytest.raises(ValueError, match="not both"):
        PU.draw_figure([files[0], P.DATA_DIR / "experiments" / "push_tables_curriculum" / "push_table_0.json"], tmp_path)
    # the same records as if from a second policy: the table over policies is written, and rows must match
    twins = []
    for f in files:
        rec = json.loads(f.read_text())
        rec["policy"] = "data/policies/twin"
        twins.append(tmp_path / f"twin_{f.name}")
        twins[-1].write_text(json.dumps(rec))
    both = PU.draw_figure(files + twins, tmp_path / "both")
    table = (tmp_path / "both" / "push_thresholds_policies.md").read_text()
    assert len(both["tables"]) == 6 and table.count("\n") == 2 + 3 * 3  # header, 3 rows x 3 controllers
    assert "| y+ | thesis | " in table and "(0.50) |" in table  # two policies: the smallest sign-flip p is 0.5
    with pytest.raises(ValueError, match="push rows differ"):
        PU.draw_figure(files + twins[:1], tmp_path / "odd")


def test_docs_quote_the_envelope_walkers_push_thresholds():
    """docs/results.md "On the four envelope walkers": every line of the table over walkers is
    report.threshold_policy_markdown of the shipped files (four walkers x the three protocol rows)."""
    from husls_lib import report as RE

    folder = P.DATA_DIR / "experiments" / "push_thresholds_envelope_seeds"
    records = {}
    for f in PU.threshold_files(folder).values():
        rec = json.loads(f.read_text())
        records.setdefault(rec["policy"], {})[PU.threshold_label(rec)] = rec
    assert sorted(records) == [f"data/policies/{w}" for w in ("envelope", "envelope_s1", "envelope_s3", "envelope_s6")]
    assert all(sorted(v) == sorted(PU.threshold_label({"directions": d, "hardware_limits": lim})
                                   for d, lim, _ in PU.PUSH_PROTOCOL.values()) for v in records.values())
    records = {p: dict(sorted(v.items(), key=lambda kv: ["y+", "y-", "y+ limits"].index(kv[0]))) for p, v in records.items()}
    docs = (P.ROOT / "docs" / "results.md").read_text()
    for line in RE.threshold_policy_markdown(records).splitlines():
        assert line in docs, line

