"""The one door into the shipped folders (``data/``, ``figures/``).

Every command writes under ``runs/`` (its default; a shipped folder as ``--out`` is refused).
This command publishes a finished run: it checks that the run is *complete* (every study cell,
every evaluation condition and cross-physics row, the whole sweep grid, a training run that
finished), copies it beside the shipped folder and swaps it in with ``os.replace``::

    python -m husls_lib.ship policy runs/NAME NAME [--experiment] [--stopped]
    python -m husls_lib.ship evaluation runs/eval/NAME data/policies/NAME
    python -m husls_lib.ship bundle runs/bundles/NAME data/policies/NAME
    python -m husls_lib.ship results runs/results runs/figures
    python -m husls_lib.ship seeds runs/results_sets runs/figures_sets  # reproduce --policy-sets
    python -m husls_lib.ship sweep runs/results/gain_sweep.json
    python -m husls_lib.ship reference runs/reference
    python -m husls_lib.ship figure runs/robot robot            # or reference_cycle
    python -m husls_lib.ship experiment runs/NAME NAME          # scenario results -> data/experiments
    python -m husls_lib.ship refresh data/policies/NAME          # relative paths, digests

A source folder that another process is writing (its lock is held) is refused.
"""
from __future__ import annotations

import argparse
import contextlib
import functools
import json
import os
import shutil
import tempfile
from pathlib import Path

from husls_lib import bundle as BU
from husls_lib import commands as CM
from husls_lib import evaluate as EV
from husls_lib import export as EX
from husls_lib import manipulation_study as MS
from husls_lib import paths as P
from husls_lib import policy_files as PF
from husls_lib import push as PU
from husls_lib import recording as RC
from husls_lib import reproduce as R
from husls_lib import report as RE
from husls_lib import scenarios as S
from husls_lib import study as ST
from husls_lib import writes as W
from husls_lib.balancers import CONTROLLERS
from husls_lib.cli import run_main
from husls_lib.provenance import strict_json
from husls_lib.reference.files import CSV_NAME, CYCLE_NAME, META_NAME
from husls_lib.reference.generator import GaitConfig

SKIP = (W.LOCK_NAME,)  # never shipped


def _read_json(path) -> dict:
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"{path} does not exist")
    try:
        return json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise ValueError(f"{path} is not valid JSON ({err})") from None


def _source(path, what: str) -> Path:
    p = Path(path)
    if not p.exists():
        raise FileNotFoundError(f"{what} {str(p)!r} does not exist")
    folder = p if p.is_dir() else p.parent
    if W.is_locked(folder):
        raise ValueError(f"{folder} is being written by another process: ship it when that run ends")
    return p


_HELD = []  # this process's publishing lock, while held (publishing() is re-entrant)


@contextlib.contextmanager
def publishing():
    """``with publishing():`` this process alone publishes: an exclusive lock on the shipped
    ``data/`` folder (:func:`husls_lib.writes.folder_lock`), held across every destination of one
    ship. A second ship meanwhile is refused with a one-line ``ValueError``."""
    if _HELD:
        yield
        return
    with W.folder_lock(P.DATA_DIR):
        _HELD.append(True)
        try:
            yield
        finally:
            _HELD.clear()


def _published(fn):
    """Decorator: ``fn`` (a ``ship_*`` kind) runs under :func:`publishing`."""
    @functools.wraps(fn)
    def wrapper(*args, **kwargs):
        with publishing():
            return fn(*args, **kwargs)
    return wrapper


def swap_folder(src_files: dict, dest) -> Path:
    """Make folder ``dest`` hold exactly ``src_files`` (relative name -> source path): built in
    a staging folder beside it, then swapped in by two renames (the old folder is removed after)."""
    dest = Path(dest)
    dest.parent.mkdir(parents=True, exist_ok=True)
    W.remove_stale(dest.parent)  # leftovers of a killed ship (we hold the publishing lock)
    stage = Path(tempfile.mkdtemp(prefix=W.STAGING_PREFIX + dest.name + "-", dir=dest.parent))
    os.chmod(stage, 0o777 & ~W.umask())  # the folder as mkdir would make it (mkdtemp's are 0700)
    try:
        for rel, src in src_files.items():
            (stage / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copyfile(src, stage / rel)
        old = None
        if dest.exists():
            old = dest.parent / f"{W.STAGING_PREFIX}old-{dest.name}-{stage.name[-8:]}"
            dest.rename(old)
        stage.rename(dest)
        if old is not None:
            shutil.rmtree(old, ignore_errors=True)
    finally:
        if stage.exists():
            shutil.rmtree(stage, ignore_errors=True)
    return dest


def replace_files(src_files: dict, dest_dir) -> list[Path]:
    """Copy ``src_files`` (name -> source) into ``dest_dir``: each copied beside its target under a
    unique staging name first, then every target replaced (``os.replace``) once all copies exist;
    staging files a killed ship left are removed first."""
    dest_dir = Path(dest_dir)
    dest_dir.mkdir(parents=True, exist_ok=True)
    W.remove_stale(dest_dir)  # leftovers of a killed ship (we hold the publishing lock)
    staged = []
    try:
        for name, src in src_files.items():
            fd, tmp = tempfile.mkstemp(prefix=f"{W.TMP_PREFIX}{Path(name).stem}-", suffix=Path(name).suffix,
                                       dir=dest_dir)  # a unique staging name
            os.close(fd)
            staged.append((Path(tmp), dest_dir / name))
            shutil.copyfile(src, tmp)
            os.chmod(tmp, 0o666 & ~W.umask())
        for tmp, target in staged:
            tmp.replace(target)
    finally:
        for tmp, _ in staged:
            tmp.unlink(missing_ok=True)
    return [t for _, t in staged]


# ----------------------------------------------------------------------------- kinds --
@_published
def ship_policy(run, name: str, experiment: bool = False, stopped: bool = False) -> Path:
    """A training run -> ``data/policies/<name>`` (or ``data/experiments/<name>``) with its newest
    listed checkpoint (digest checked), its log up to that step and its run.json. The run must
    have finished (``stopped``: or have been stopped / interrupted)."""
    run = _source(run, "training run").resolve()
    if P.is_shipped(run):
        raise ValueError(f"{run} is already shipped; ship a run from runs/")
    meta = _read_json(run / PF.META_NAME)
    allowed = ("finished", "stopped", "interrupted", "running") if stopped else ("finished",)
    if meta.get("status") not in allowed:
        raise ValueError(f"{run}: status {meta.get('status')!r}; only a finished run is shipped "
                         "(--stopped also takes one that was stopped or interrupted)")
    if not name or "/" in name or name.startswith("."):
        raise ValueError(f"name {name!r} must be a plain folder name")
    ckpt, step = PF.listed_checkpoint(run)
    dest = (P.DATA_DIR / "experiments" if experiment else P.POLICIES_DIR) / name
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        shutil.copy(run / PF.LOG_NAME, tmp / PF.LOG_NAME)
        dropped = PF.truncate_log(tmp / PF.LOG_NAME, step)
        if meta["status"] != "finished":
            meta["status"] = "stopped"
        meta.update(checkpoints=[step], shipped_from=P.repo_relative(run), shipped_step=step,
                    log_rows_dropped_past_checkpoint=dropped,
                    checkpoint_sha256={str(step): meta["checkpoint_sha256"][str(step)]})
        (tmp / PF.META_NAME).write_text(json.dumps(relativize(meta), indent=1, allow_nan=False))
        files = {PF.LOG_NAME: tmp / PF.LOG_NAME, PF.META_NAME: tmp / PF.META_NAME}
        for f in sorted(p for p in ckpt.rglob("*") if p.is_file()):
            files[f"{PF.CKPT_DIR}/{ckpt.name}/{f.relative_to(ckpt).as_posix()}"] = f
        for f in sorted((run / PF.PATCH_DIR).glob("*.patch")):  # a dirty tree's code, per segment
            files[f"{PF.PATCH_DIR}/{f.name}"] = f
        swap_folder(files, dest)
    PF.relative_commit_marker(dest / PF.CKPT_DIR / ckpt.name)
    PF.listed_checkpoint(dest)  # the shipped copy verifies
    return dest


@_published
def ship_evaluation(eval_dir, policy_dir, name: str | None = None) -> Path:
    """``evaluation.json`` (+ ``walk.mp4``, + ``corner_bands.json`` if ``evaluate --corner-bands`` wrote
    one there) of a full-size evaluation with every condition of the
    policy's variant and every cross-physics row -> the shipped policy folder it evaluated (the
    checkpoint's digest must match). ``name``: another file name (e.g. an extra gain)."""
    eval_dir, policy_dir = _source(eval_dir, "evaluation folder"), Path(policy_dir)
    if not P.is_shipped(policy_dir) or not (policy_dir / PF.META_NAME).is_file():
        raise ValueError(f"{policy_dir} is not a shipped policy folder (data/policies/<name>)")
    result = _read_json(eval_dir / EV.EVAL_NAME)
    EV.check_evaluation(result, eval_dir / EV.EVAL_NAME)
    _, step = PF.listed_checkpoint(policy_dir)
    want = _read_json(policy_dir / PF.META_NAME)["checkpoint_sha256"][str(step)]
    if result.get("checkpoint_sha256") != want:
        raise ValueError(f"{eval_dir / EV.EVAL_NAME} evaluated checkpoint {result.get('checkpoint_sha256')!r}, "
                         f"{policy_dir} ships {want!r}: evaluate the shipped policy")
    result.update(shipped_from=P.repo_relative(eval_dir), policy=P.repo_relative(policy_dir))
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / EV.EVAL_NAME
        out.write_text(json.dumps(result, indent=1, allow_nan=False))
        files = {name or EV.EVAL_NAME: out}
        if name is None and (eval_dir / EV.VIDEO_NAME).is_file():
            files[EV.VIDEO_NAME] = eval_dir / EV.VIDEO_NAME
        bands = eval_dir / EV.CORNER_BANDS_NAME
        if name is None and bands.is_file():  # evaluate --corner-bands into the same folder
            if _read_json(bands).get("checkpoint_sha256") != want:
                raise ValueError(f"{bands} ran another checkpoint than {policy_dir} ships: rerun it on the shipped policy")
            files[EV.CORNER_BANDS_NAME] = bands
        replace_files(files, policy_dir)
    return policy_dir / (name or EV.EVAL_NAME)


@_published
def ship_bundle(bundle_dir, policy_dir) -> Path:
    """A numpy bundle (validated by :func:`husls_lib.bundle.load`) of the shipped policy's own
    checkpoint, with its ``policy.onnx`` where ``export --onnx`` made one (built from that bundle)
    -> ``<policy_dir>/bundle``."""
    bundle_dir = _source(bundle_dir, "bundle folder")
    BU.load(bundle_dir)
    meta = _read_json(bundle_dir / BU.META)
    _, step = PF.listed_checkpoint(policy_dir)
    want = _read_json(Path(policy_dir) / PF.META_NAME)["checkpoint_sha256"][str(step)]
    if meta.get("checkpoint_sha256") != want:
        raise ValueError(f"{bundle_dir / BU.META} was exported from checkpoint {meta.get('checkpoint_sha256')!r}, "
                         f"{policy_dir} ships {want!r}")
    files = {BU.NPZ: bundle_dir / BU.NPZ, BU.META: bundle_dir / BU.META}
    if (bundle_dir / EX.ONNX).is_file():  # export --onnx: the same policy for onnxruntime
        if EX.onnx_source_digest(bundle_dir / EX.ONNX) != meta["npz_sha256"]:
            raise ValueError(f"{bundle_dir / EX.ONNX} was built from another bundle than {bundle_dir / BU.NPZ}")
        files[EX.ONNX] = bundle_dir / EX.ONNX
    return swap_folder(files, Path(policy_dir) / "bundle")


@_published
def ship_results(results_dir, figures_dir) -> list[Path]:
    """Every study cell's ``<cell>.npz`` (self-consistent, one trial setting, full size) ->
    ``data/study``; ``results.md``/``.csv`` (whose recorded input digests match those files)
    and every results figure -> ``figures/``. Refused when the new table drops a section or an
    input file of the shipped one (:func:`husls_lib.report.dropped_content`), or a cell holds two identical trials
    (a sample of copies: the draw scheme, :data:`husls_lib.task.TRIAL_SCHEMES`)."""
    results_dir, figures_dir = _source(results_dir, "results folder"), _source(figures_dir, "figures folder")
    cell_of = {f"{c}.npz": c for c in S.SCENARIOS}  # file -> the cell it must hold (mass runs too)
    cell_of.update({R.mass_file(c, m): c for m in ST.MASS_LEVELS for c in ST.MASS_CELLS})
    npz = {name: results_dir / name for name in cell_of}
    missing = [n for n, p in npz.items() if not p.is_file()]

    extra = {R.controller_file(c): "neutral_balanced" for c in CONTROLLERS if (results_dir / R.controller_file(c)).is_file()}
    cell_of.update(extra)
    npz.update({name: results_dir / name for name in extra})
    if missing:
        raise ValueError(f"{results_dir}: study cells missing: {missing}; run `python -m husls_lib.reproduce`")
    settings = set()
    for name, path in npz.items():
        res = RC.load_results(path, cell=cell_of[name])
        settings.add((res["meta"]["duration_s"], tuple(res["meta"]["seeds"])))
        other = R.policy_difference(res["meta"], P.POLICIES_DIR / S.get_scenario(cell_of[name]).policy)
        if other:
            raise ValueError(f"{path} was not made by the shipped policy ({other})")
        copies = RC.identical_trials(res)
        if copies:
            raise ValueError(f"{path}: trials {copies} (by index) are identical copies; rerun with "
                             "`--trial-scheme distinct`")
    if len(settings) != 1:
        raise ValueError(f"{results_dir}: the cells were run with different trial settings {sorted(settings)}")
    (duration, seeds), = settings
    if not R.ReproduceConfig(seeds=len(seeds), duration=duration).full_size:
        raise ValueError(f"{results_dir}: {len(seeds)} trials of {duration:g} s is a quick look, below the study's size")
    digests = RE.input_digests(npz.values())
    recorded = RE.recorded_digests(figures_dir / "results.md")
    if recorded != digests:
        raise ValueError(f"{figures_dir / 'results.md'} was made from other result files than {results_dir} "
                         f"(recorded {recorded}, found {digests})")
    dropped = RE.dropped_content(P.FIGURES_DIR / "results.md", figures_dir / "results.md")
    if dropped:
        raise ValueError(f"{figures_dir / 'results.md'} drops what the shipped table holds: {dropped}; rerun "
                         "`python -m husls_lib.reproduce` with the options that made it (its input files and sections)")
    figs = {f"{n}.{ext}": figures_dir / f"{n}.{ext}" for n in R.FIGURE_NAMES for ext in ("png", "pdf")}
    figs.update({n: figures_dir / n for n in ("results.md", "results.csv")})
    if (figures_dir / "push_recovery.png").is_file():  # reproduce --push
        figs.update({f"push_recovery.{ext}": figures_dir / f"push_recovery.{ext}" for ext in ("png", "pdf")})
    missing = [n for n, p in figs.items() if not p.is_file()]
    if missing:
        raise ValueError(f"{figures_dir}: files missing: {missing}")
    return replace_files(npz, P.RESULTS_DIR) + replace_files(figs, P.FIGURES_DIR)


@_published
def ship_sweep(path) -> Path:
    """A gain sweep with the whole grid (off + every variant x every default gain) on the full
    tuning set, of distinct trials -> ``data/study/gain_sweep.json``."""
    path = _source(path, "sweep file")
    sweep = _read_json(path)
    try:
        cells = {(r["variant"], float(r["gain"])) for r in sweep["rows"]}
        seeds, duration = list(sweep["seeds"]), float(sweep["duration_s"])
    except (KeyError, TypeError) as err:
        raise ValueError(f"{path} is not a sweep file (missing {err})") from None
    want = {(v, float(g)) for v in S.SWEEP_VARIANTS for g in S.SWEEP_GAINS}
    if not want <= cells or len(sweep["rows"]) != len(want) + 1:
        raise ValueError(f"{path}: {len(sweep['rows'])} rows; the shipped sweep is off + {len(S.SWEEP_VARIANTS)} "
                         f"variants x {len(S.SWEEP_GAINS)} gains (missing {sorted(want - cells)})")
    if seeds != list(S.SWEEP_SEEDS) or duration < 10.0:
        raise ValueError(f"{path}: seeds {seeds}, {duration:g} s; the shipped sweep uses {list(S.SWEEP_SEEDS)} of >= 10 s")
    if sweep.get("trial_scheme") != "distinct":  # sweeps without the field predate it (draw)
        raise ValueError(f"{path}: trials of the draw scheme repeat one another; the shipped sweep runs "
                         "--trial-scheme distinct")
    return replace_files({S.SWEEP_FILE: path}, P.RESULTS_DIR)[0]


@_published
def ship_reference(folder) -> list[Path]:
    """A reference generated at the default gait size whose validation passed -> ``data/reference``."""
    folder = _source(folder, "reference folder")
    meta = _read_json(folder / META_NAME)
    files = {n: folder / n for n in (CSV_NAME, CYCLE_NAME, META_NAME)}
    missing = [n for n, p in files.items() if not p.is_file()]
    if missing:
        raise ValueError(f"{folder}: files missing: {missing}")
    if meta.get("gait_config", {}).get("n_cycles") != GaitConfig.n_cycles:
        raise ValueError(f"{folder / META_NAME}: {meta.get('gait_config', {}).get('n_cycles')} cycles; "
                         f"the shipped reference walks {GaitConfig.n_cycles}")
    return replace_files(files, P.REFERENCE_DIR)


@_published
def ship_experiment(folder, name: str) -> Path:
    """A folder of scenario results (``*.npz``, each self-consistent) with its JSON files, a
    loco-manipulation study (:func:`husls_lib.manipulation_study.check_study`), or push thresholds
    (``push_thresholds*.json``, complete, full size, rows recomputing: :func:`husls_lib.push.check_thresholds`) ->
    ``data/experiments/<name>`` (swapped in whole; an existing ``evaluation.json`` there is kept
    only if the source has none)."""
    folder = _source(folder, "results folder")
    if not name or "/" in name or name.startswith("."):
        raise ValueError(f"name {name!r} must be a plain folder name")
    npz = sorted(folder.glob("*.npz"))
    study = (folder / "trials.json").is_file()
    thresholds = sorted(folder.glob(Path(PU.THRESHOLDS_FILE).stem + "*.json"))  # one per push row
    if not npz and not study and not thresholds:
        raise ValueError(f"{folder} holds no scenario results (*.npz), no loco-manipulation study (trials.json) "
                         f"and no push thresholds ({PU.THRESHOLDS_FILE})")
    for f in npz:
        RC.load_results(f, cell=f.stem)
    if study:
        MS.check_study(folder)
    for t in thresholds:
        record = _read_json(t)
        try:
            PU.check_thresholds(record)
        except ValueError as err:
            raise ValueError(f"{t}: {err}") from None
        if len(record["seeds"]) < PUSH_SEEDS_MIN:
            raise ValueError(f"{t}: {len(record['seeds'])} seeds is a quick look; a shipped table has "
                             f">= {PUSH_SEEDS_MIN}")
    files = {f.name: f for f in [*npz, *sorted(folder.glob("*.json"))]}
    files.update({f: folder / f for f in (MS.STUDY_FILES if study else ())})
    dest = P.DATA_DIR / "experiments" / name
    for keep in ("evaluation.json", "README.md"):
        if keep not in files and (dest / keep).is_file():
            files[keep] = dest / keep
    with tempfile.TemporaryDirectory() as tmp:  # copies first: dest is swapped away below
        local = {}
        for n, f in files.items():
            local[n] = Path(tmp) / n
            shutil.copyfile(f, local[n])
        return swap_folder(local, dest)


PUSH_SEEDS_MIN = 20  # seeds of a shipped push table (the protocol's)
SEED_SETS_MIN = 3  # policy pairs a shipped seed-level table pools at least (the prediction interval needs k >= 3),
# and never fewer than the shipped table pools: a table only grows (issue 36 asks for >= 5)


@_published
def ship_seeds(results_dir, figures_dir) -> list[Path]:
    """``reproduce --policy-sets``' ``seed_level.json`` + ``seed_level.md`` -> ``data/study`` and
    ``figures/``. Refused unless the study ran at full size on >= ``SEED_SETS_MIN`` sets of distinct
    policies (and no fewer than the shipped table's), each set's result files under ``results_dir/<set>`` still have the digests it
    recorded and hold no two identical trials, and the claims recompute from its per-trial values."""
    results_dir, figures_dir = _source(results_dir, "results folder"), _source(figures_dir, "figures folder")
    src = figures_dir / R.SEED_LEVEL_JSON
    record = _read_json(src)
    try:
        sets, claims = record["sets"], record["claims"]
    except KeyError as err:
        raise ValueError(f"{src} is not a seed-level record (missing {err})") from None
    if not record.get("full_size"):
        raise ValueError(f"{src}: {record.get('seeds')} trials of {record.get('duration_s')} s is a quick look")
    digests = [tuple(sorted(v["checkpoint_sha256"] for v in s["policies"].values())) for s in sets.values()]
    shipped = P.RESULTS_DIR / R.SEED_LEVEL_JSON
    need = max(SEED_SETS_MIN, len(_read_json(shipped)["sets"]) if shipped.is_file() else 0)
    if len(sets) < need or len(set(digests)) != len(digests):
        raise ValueError(f"{src}: {len(sets)} policy sets ({len(set(digests))} distinct); a shipped table "
                         f"pools >= {need} independently trained pairs ({SEED_SETS_MIN}, and no fewer than "
                         f"{shipped} pools)")
    for name, s in sets.items():
        have = RE.input_digests(results_dir / name / f for f in s["inputs"] if (results_dir / name / f).is_file())
        if have != s["inputs"]:
            raise ValueError(f"{results_dir / name}: the result files differ from those {src} was computed from")
        for f in s["inputs"]:
            copies = RC.identical_trials(RC.load_results(results_dir / name / f))
            if copies:
                raise ValueError(f"{results_dir / name / f}: trials {copies} (by index) are identical copies; rerun "
                                 "with `--trial-scheme distinct`")
    again = R.claims_from_record(record)
    if strict_json(again) != claims:
        raise ValueError(f"{src}: its claims do not recompute from its per-trial values")
    if (figures_dir / "seed_level.md").read_text() != RE.format_seed_level(again):
        raise ValueError(f"{figures_dir / 'seed_level.md'} is not the table of {src}")
    return (replace_files({R.SEED_LEVEL_JSON: src}, P.RESULTS_DIR)
            + replace_files({"seed_level.md": figures_dir / "seed_level.md"}, P.FIGURES_DIR))


@_published
def ship_push(paths, name: str) -> Path:
    """Push tables (``push_table.json`` of ``python -m husls_lib.push --controllers``, one per folder or
    file) -> ``data/experiments/<name>/push_table_<k>.json``, each checked, swapped in whole."""
    if not name or "/" in name or name.startswith("."):
        raise ValueError(f"name {name!r} must be a plain folder name")
    files = {}
    for k, src in enumerate(paths):
        f = Path(src) / "push_table.json" if Path(src).is_dir() else Path(src)
        if not f.is_file():
            raise FileNotFoundError(f"{f} does not exist; run `python -m husls_lib.push --controllers ...`")
        PU.check_push_table(_read_json(f), f)
        files[f"push_table_{k}.json"] = f
    with tempfile.TemporaryDirectory() as tmp:
        local = {}
        for n, f in files.items():
            local[n] = Path(tmp) / n
            shutil.copyfile(f, local[n])
        return swap_folder(local, P.DATA_DIR / "experiments" / name)


SHIPPED_FIGURES = ("robot", "reference_cycle", "push_recovery", "push_thresholds")  # not made by reproduce
# (push_recovery: `python -m husls_lib.push --figure TABLES`, reproduce --push draws it too;
# push_thresholds: `python -m husls_lib.push --figure <push_thresholds*.json>`)


@_published
def ship_figure(stem, name: str) -> list[Path]:
    """``<stem>.png`` + ``<stem>.pdf`` -> ``figures/<name>.*`` (``name`` in :data:`SHIPPED_FIGURES`)."""
    if name not in SHIPPED_FIGURES:
        raise ValueError(f"figure {name!r}: allowed {list(SHIPPED_FIGURES)} (the results figures ship with "
                         "`ship results`)")
    stem = Path(stem)
    files = {f"{name}{ext}": stem.with_suffix(ext) for ext in (".png", ".pdf")}
    missing = [str(p) for p in files.values() if not p.is_file()]
    if missing:
        raise FileNotFoundError(f"figure files missing: {missing}")
    _source(stem.with_suffix(".png"), "figure")
    return replace_files(files, P.FIGURES_DIR)


# ------------------------------------------------------------------- shipped metadata --
def relativize(x, roots=None):
    """Strings with an absolute path under the repository (``roots``: default the checkout's root)
    made relative, recursively."""
    roots = (str(P.ROOT) + "/",) if roots is None else roots
    if isinstance(x, dict):
        return {k: relativize(v, roots) for k, v in x.items()}
    if isinstance(x, list):
        return [relativize(v, roots) for v in x]
    if isinstance(x, str):
        for r in roots:
            x = x.replace(r, "")
    return x


@_published
def refresh(folder) -> None:
    """Relative paths, checkpoint digests and relative orbax markers for a shipped run folder."""
    folder = Path(folder)
    meta = relativize(_read_json(folder / PF.META_NAME))
    digests = {}
    for step, ckpt in PF.complete_checkpoints(folder):
        PF.relative_commit_marker(ckpt)
        digests[str(step)] = PF.checkpoint_digest(ckpt)
    meta["checkpoint_sha256"] = digests
    meta["checkpoints"] = sorted(int(s) for s in digests)
    W.write_json(folder / PF.META_NAME, meta)
    f = folder / "evaluation.json"
    if f.is_file():
        W.write_json(f, relativize(_read_json(f)))


def main(argv=None) -> None:
    """The command line: ``python -m husls_lib.ship --help``."""
    parser = argparse.ArgumentParser(prog="python -m husls_lib.ship", description=CM.summary(__doc__),
                                     formatter_class=argparse.RawDescriptionHelpFormatter,
                                     epilog=CM.details(__doc__))
    sub = parser.add_subparsers(dest="kind", required=True)
    p = sub.add_parser("policy", help="a finished training run -> data/policies/NAME")
    p.add_argument("run", type=Path, help="the training run folder (runs/<name>)")
    p.add_argument("name", help="the shipped folder's name")
    p.add_argument("--experiment", action="store_true", help="to data/experiments/NAME instead")
    p.add_argument("--stopped", action="store_true", help="also a run that was stopped or interrupted")
    p = sub.add_parser("evaluation", help="a full evaluation -> the shipped policy folder it evaluated")
    p.add_argument("eval_dir", type=Path, help="the evaluation folder (runs/eval/<name>)")
    p.add_argument("policy_dir", type=Path, help="the shipped policy folder it evaluated")
    p.add_argument("--as", dest="name", default=None, help="file name (default evaluation.json)")
    p = sub.add_parser("bundle", help="a numpy bundle -> <policy_dir>/bundle")
    p.add_argument("bundle_dir", type=Path, help="the exported bundle (runs/bundles/<name>)")
    p.add_argument("policy_dir", type=Path, help="the shipped policy folder it was exported from")
    p = sub.add_parser("results", help="every study cell + figures + results.md -> data/study, figures")
    p.add_argument("results_dir", type=Path, help="reproduce's --out (runs/results)")
    p.add_argument("figures_dir", type=Path, help="reproduce's --figures (runs/figures)")
    p = sub.add_parser("seeds", help="reproduce --policy-sets' seed-level claims -> data/study, figures")
    p.add_argument("results_dir", type=Path, help="reproduce --policy-sets' --out (one folder per set)")
    p.add_argument("figures_dir", type=Path, help="its --figures (seed_level.json, seed_level.md)")
    p = sub.add_parser("sweep", help="the whole gain sweep -> data/study/gain_sweep.json")
    p.add_argument("path", type=Path, help="the sweep's gain_sweep.json")
    p = sub.add_parser("reference", help="a generated reference -> data/reference")
    p.add_argument("folder", type=Path, help="reference generate's --out (runs/reference)")
    p = sub.add_parser("figure", help=f"one of {list(SHIPPED_FIGURES)} -> figures/")
    p.add_argument("stem", type=Path, help="path without suffix (.png + .pdf)")
    p.add_argument("name", choices=SHIPPED_FIGURES, help="the shipped figure it replaces")
    p = sub.add_parser("experiment", help="a folder of scenario results, a manipulation study or push thresholds "
                       "(push --thresholds) -> data/experiments/NAME")
    p.add_argument("folder", type=Path, help="the folder of scenario results, study or push_thresholds*.json files")
    p.add_argument("name", help="the experiment's folder name")
    p = sub.add_parser("push", help="push tables (push --controllers) -> data/experiments/NAME")
    p.add_argument("paths", type=Path, nargs="+", help="folders with push_table.json (or the files)")
    p.add_argument("--name", required=True)
    p = sub.add_parser("refresh", help="fix a shipped run folder's metadata (relative paths, digests)")
    p.add_argument("folders", type=Path, nargs="+", help="shipped run folders")

    def act(a):
        if a.kind == "policy":
            done = [ship_policy(a.run, a.name, a.experiment, a.stopped)]
        elif a.kind == "evaluation":
            done = [ship_evaluation(a.eval_dir, a.policy_dir, a.name)]
        elif a.kind == "bundle":
            done = [ship_bundle(a.bundle_dir, a.policy_dir)]
        elif a.kind == "results":
            done = ship_results(a.results_dir, a.figures_dir)
        elif a.kind == "seeds":
            done = ship_seeds(a.results_dir, a.figures_dir)
        elif a.kind == "sweep":
            done = [ship_sweep(a.path)]
        elif a.kind == "reference":
            done = ship_reference(a.folder)
        elif a.kind == "figure":
            done = ship_figure(a.stem, a.name)
        elif a.kind == "experiment":
            done = [ship_experiment(a.folder, a.name)]
        elif a.kind == "push":
            done = [ship_push(a.paths, a.name)]
        else:
            for f in a.folders:
                refresh(f)
            done = a.folders
        for d in done:
            print("shipped ->", P.repo_relative(d))

    run_main(parser, act, argv)


if __name__ == "__main__":
    main()
