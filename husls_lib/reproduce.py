"""One command for the study: scenarios -> metrics -> figures + results table.

    python -m husls_lib.reproduce [--seeds 30] [--duration 10] [--reuse]
                                  [--out runs/results] [--figures runs/figures]

Runs every cell of :data:`husls_lib.scenarios.SCENARIO_TABLE` (the unladen baseline and the
2 x 2 factorial pose x balancer) with the shipped policies in ``data/policies/``, writes one
``<scenario>.npz`` per cell into ``--out``, every results figure (PNG + PDF) and the results
table ``results.md`` / ``results.csv`` (with the sha256 of every input file) into ``--figures``.
Both default to ``runs/``; a complete full-size run is published into ``data/study`` and
``figures/`` with ``python -m husls_lib.ship results runs/results runs/figures``. ``--reuse``
skips the simulation where a file exists, and refuses one that is not that cell's or whose trial
settings differ from this run's (naming the file and the field).

What is measured and tested is declared in :mod:`husls_lib.study` (metrics, contrasts, claims);
the statistics are :mod:`husls_lib.analysis`'s. This module runs the cells and writes.
"""
from __future__ import annotations

import contextlib
import dataclasses
import json
import os
import time
from pathlib import Path

import numpy as np

from husls_lib import commands as CM
from husls_lib import figures as F
from husls_lib import manipulation_study as MS
from husls_lib import paths as P
from husls_lib import policy_files as PF
from husls_lib import push as PU
from husls_lib import scenarios as S
from husls_lib import task as TK
from husls_lib import recording as RC
from husls_lib import replay as RL
from husls_lib import report as RE
from husls_lib import study as ST
from husls_lib import writes as W
from husls_lib.balancers import CONTROLLERS, ArmControlConfig
from husls_lib.constants import SL_MASS_MAX
from husls_lib.fast import pick
from husls_lib.provenance import git_revision, strict_json
from husls_lib.robot import build_robot

RESULTS_DIR = P.RESULTS_DIR      # shipped
FIGURES_DIR = P.FIGURES_DIR      # shipped
DEFAULT_OUT = P.RUNS_DIR / "results"
DEFAULT_FIGURES = P.RUNS_DIR / "figures"


# every figure of a full study (make_figures), PNG + PDF each: what `ship results` requires
FIGURE_NAMES = ("training_curves", "com_trajectories", "com_cos_distance_time", "stability_analysis",
                "grf_phase_plane", "sl_joint_angles", "torque_demand", "factorial", "mass_effect")


def mass_file(cell: str, mass: float) -> str:
    """File name of ``cell`` run at SL mass ``mass`` kg (the table's own mass: ``<cell>.npz``)."""
    return f"{cell}_{mass:g}kg.npz"


def controller_file(controller: str) -> str:
    """File name of the balanced neutral cell run with arm controller ``controller``."""
    return f"neutral_balanced_{controller}.npz"


@dataclasses.dataclass(frozen=True)
class ReproduceConfig:
    """Everything ``python -m husls_lib.reproduce`` takes (the CLI and the repeat line derive from it). Units: s, kg."""
    seeds: int = CM.option(pick(ST.DESIGN_TRIALS, 2), "trials per scenario (seeds 0..N-1; the design's, chosen by "
                           "power: study.DESIGN_TRIALS)", low=1, high=1000)
    duration: float = CM.option(pick(10.0, 4.0), "s per trial", low=0.02, high=3600.0)
    reuse: bool = CM.option(False, "reuse <out>/<scenario>.npz where present (refused if its settings differ)")
    out: str = CM.option(str(DEFAULT_OUT), "folder for the .npz results", path=True, always=True)
    figures: str = CM.option(str(DEFAULT_FIGURES), "folder for figures and results.md (publish a full study "
                             "into data/study and figures/ with `python -m husls_lib.ship results OUT "
                             "FIGURES`)", path=True)
    scenarios: tuple | None = CM.option(None, "subset of the scenario cells (None: all)")
    masses: tuple = CM.option(ST.MASS_LEVELS, "kg: SL masses at which the balancer contrast (study.MASS_CELLS) "
                              "runs too (none: skip)", type=float, nargs="*", low=0.0, high=SL_MASS_MAX)
    workers: int = CM.option(os.cpu_count() or 1, "trial processes (the numbers are the same for any count: each "
                             "trial depends on its seed alone)", low=1, high=256)
    trial_scheme: str = CM.option("distinct", "how a seed makes its start state (scenarios.TRIAL_SCHEMES): "
                                  "distinct, every trial new (the shipped study's); draw, the files made before "
                                  "2026-12-23", choices=list(TK.TRIAL_SCHEMES), always=True)
    push: bool = CM.option(False, "also the push-recovery comparison (push.PUSH_PROTOCOL: off / thesis / momentum "
                           "/ qp x push +y, -y, +y with torque limits; ~25 min on 2 cores) into <out>/push and "
                           "the push_recovery figure")
    push_seeds: int = CM.option(pick(20, 2), "trials per impulse level of the push comparison (>= 20: what "
                                "`ship push` takes)", low=1, high=1000)
    push_seconds: float = CM.option(6.0, "s per push trial", cli=False)
    alpha: float = CM.option(0.05, "significance level of the tests", cli=False)
    policy_sets: tuple | None = CM.option(None, "instead of data/policies: run the study on each of these folders "
                                          "(each holds baseline/ and curriculum/, an independently trained pair) "
                                          "and write the claims over them (seed_level.md)", path=True)
    controllers: tuple = CM.option(ST.STUDY_CONTROLLERS, "arm controllers run in the balanced neutral cell besides "
                                   "the thesis law, each against the balancer off (none: skip)", nargs="*",
                                   choices=[k for k in CONTROLLERS if k != "thesis"])
    no_replays: bool = CM.option(False, "skip the offline HTML replays (<out>/replays/<cell>.html of each cell's "
                                 "seed-0 trial, husls_lib.replay)")
    walkers: tuple | None = CM.option(None, "instead of the study: on each of these laden walkers (policy folders, "
                                      "e.g. the envelope seeds) the arm-controller table (--controllers, every arm "
                                      "target through the feasibility filter) and, with --push, the push thresholds, "
                                      "the walker as the unit (controllers_walkers.md, push_thresholds_policies.md)",
                                      path=True)
    manipulation: bool = CM.option(False, "also the loco-manipulation studies (each shipped data/experiments/"
                                   "manipulation_* from its recorded command, ~2 h on 2 cores) into "
                                   "<out>/manipulation/<name> (publish each with `ship experiment`)")

    def validated(self) -> "ReproduceConfig":
        """``ValueError`` naming every bad value; nothing runs."""
        CM.check_bounds(self)
        if not 0 < self.alpha < 1:
            raise ValueError(f"alpha {self.alpha!r} must be in (0, 1)")
        for n in self.scenarios or ():
            S.get_scenario(n)  # names the thesis's own cell names too
        if self.policy_sets:
            names = [Path(f).name for f in self.policy_sets]
            if len(set(names)) != len(names):
                raise ValueError(f"policy_sets {list(self.policy_sets)}: the folder names must differ (they name the sets)")
            if self.scenarios:
                raise ValueError("policy_sets runs every scenario cell; drop --scenarios")
        if self.walkers:
            names = [Path(f).name for f in self.walkers]
            if len(self.walkers) < 2 or len(set(names)) != len(names):
                raise ValueError(f"walkers {list(self.walkers)}: give >= 2 folders with different names (they name "
                                 "the walkers; the table pools over them)")
            if self.policy_sets or self.scenarios or self.manipulation:
                raise ValueError("walkers runs the arm-controller table (and --push) alone; drop --policy-sets, "
                                 "--scenarios and --manipulation")
            for f in self.walkers:
                if PF.policy_variant(f) != "sl":
                    raise ValueError(f"walker {str(f)!r} was trained on variant {PF.policy_variant(f)!r}; the "
                                     "arm-controller table needs a laden ('sl') policy")
        return self

    @property
    def full_size(self) -> bool:
        """True at the study's size (>= study.DESIGN_TRIALS trials of >= 10 s): what ``ship results`` takes."""
        return self.seeds >= ST.DESIGN_TRIALS and self.duration >= 10.0

    def command(self) -> str:
        return CM.command("python -m husls_lib.reproduce", self)


def reproduce_policy_sets(cfg: ReproduceConfig, sets: dict, progress: bool = True) -> dict:
    """The study on each policy set (``sets``: name -> a folder holding ``baseline/`` and
    ``curriculum/``, one independently trained pair), into ``<cfg.out>/<name>`` and
    ``<cfg.figures>/<name>``, then :func:`seed_level_claims` over the sets into
    ``<cfg.figures>/seed_level.md``. Returns {"sets": {name: reproduce's output}, "claims": rows}."""
    if not sets:
        raise ValueError("give at least one policy set")
    for name, folder in sets.items():
        for v in ("baseline", "curriculum"):
            if not (Path(folder) / v / "run.json").is_file():
                raise FileNotFoundError(f"policy set {name!r}: {Path(folder) / v} has no run.json")
    cfg = dataclasses.replace(cfg, controllers=(), policy_sets=None)  # the claims over policies: the table's cells
    runs = {n: reproduce(dataclasses.replace(cfg, out=str(Path(cfg.out) / n), figures=str(Path(cfg.figures) / n)),
                         policies_dir=folder, progress=progress) for n, folder in sets.items()}
    per = {n: ST.per_trial_metrics(r["results"]) for n, r in runs.items()}
    claims = ST.seed_level_claims(per, alpha=cfg.alpha)
    figures_dir = P.check_output(cfg.figures, flag="--figures")
    W.write_text(figures_dir / "seed_level.md", RE.format_seed_level(claims))
    W.write_json(figures_dir / SEED_LEVEL_JSON, seed_level_record(cfg, sets, runs, per, claims))
    return {"sets": runs, "claims": claims}


SEED_LEVEL_JSON = "seed_level.json"  # reproduce --policy-sets: what seed_level.md is computed from


def seed_level_record(cfg: ReproduceConfig, sets: dict, runs: dict, per: dict, claims: list) -> dict:
    """What ``seed_level.md`` is computed from, as strict JSON: per policy set its two policies
    (path, checkpoint sha256), the digests of its result files and its per-trial metrics
    ({metric: {cell: [value per trial]}}, None for NaN); the claims; the trial settings.
    :func:`claims_from_record` recomputes the claims from it."""
    def policy(folder):
        return {"path": P.repo_relative(Path(folder).resolve()),
                "checkpoint_sha256": PF.checkpoint_digest(PF.listed_checkpoint(folder)[0])}

    return strict_json({
        "sets": {n: {"policies": {v: policy(Path(sets[n]) / v) for v in ("baseline", "curriculum")},
                     "inputs": runs[n]["tables"]["inputs"],
                     "per_trial": {m: {c: np.asarray(v, float).tolist() for c, v in cells.items()}
                                   for m, cells in per[n].items()}} for n in runs},
        "claims": claims, "alpha": cfg.alpha, "seeds": cfg.seeds, "duration_s": cfg.duration,
        "full_size": cfg.full_size, "git_revision": git_revision()})


def claims_from_record(record: dict) -> list[dict]:
    """:func:`seed_level_claims` recomputed from a :func:`seed_level_record` (NaN where it has None)."""
    per = {n: {m: {c: np.asarray([np.nan if x is None else x for x in v], float) for c, v in cells.items()}
               for m, cells in s["per_trial"].items()} for n, s in record["sets"].items()}
    return ST.seed_level_claims(per, alpha=record["alpha"])


def torque_limits(variant: str = "sl") -> dict:
    """Actuator name -> real motor torque limit (N m), from the model's force ranges."""
    m = build_robot(variant).model
    return {m.actuator(i).name: float(m.actuator_forcerange[i, 1]) for i in range(m.nu)}


def make_figures(results: dict, out_dir, policies_dir=None, tables: dict | None = None) -> list[Path]:
    """Every results figure from ``results`` and the shipped training logs, saved under
    ``out_dir`` (PNG + PDF); returns the PNG paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    out_dir = Path(out_dir)
    policies_dir = Path(policies_dir or P.POLICIES_DIR)
    made = []

    def keep(fig, name):
        W.save_figure(fig, out_dir / name)
        plt.close(fig)
        made.append(out_dir / f"{name}.png")

    logs, bounds = {}, []
    for name in ("baseline", "curriculum"):
        if (policies_dir / name / "log.csv").is_file():
            logs[name] = PF.read_log(policies_dir / name)
            meta = json.loads((policies_dir / name / "run.json").read_text())
            bounds = meta.get("curriculum_boundaries", []) if name == "curriculum" else bounds
    if logs:
        keep(F.training_curves(logs, bounds, "Training curves (shipped logs)"), "training_curves")
    keep(F.com_trajectories(results), "com_trajectories")
    keep(F.com_cos_distance_time(results), "com_cos_distance_time")
    keep(F.stability_analysis(results), "stability_analysis")
    keep(F.grf_phase_plane(results), "grf_phase_plane")
    balanced = next((c for c in ("neutral_balanced", "static_reach_balanced") if c in results), None)
    if balanced:
        keep(F.sl_joint_angles(results[balanced]), "sl_joint_angles")
    if any(c != "baseline" for c in results):
        keep(F.torque_demand(results, torque_limits("sl")), "torque_demand")
    tables = tables or ST.results_tables(results)
    keep(F.factorial(tables["summaries"], ["dtw", "dtw_detrended", "gcsm", "grf_error"]), "factorial")
    if tables.get("mass"):
        keep(F.mass_effect(tables["mass"]), "mass_effect")
    return made


# ------------------------------------------------------------------------- the run --
def expected_settings(name: str, scfg) -> dict:
    """:func:`husls_lib.recording.trial_settings` that a run of scenario ``name`` with ``scfg`` would write."""
    sc = S.get_scenario(name)
    return {"duration_s": scfg.duration, "seeds": list(scfg.seeds), "sl_mass_kg": scfg.mass_of(sc),
            "accurate_contacts": scfg.accurate_contacts,
            "balancer": dataclasses.asdict(scfg.balance) if sc.balancer else None,
            "servo_gains": scfg.servo_gains if sc.variant == "sl" else None,
            "controller": scfg.controller.name if sc.balancer else None, "feasible_arms": scfg.feasible_arms,
            "trial_scheme": scfg.trial_scheme}


def _cell_result(name, path, stage, scfg, reuse, policies_dir, policies, progress, command, workers: int = 1,
                 policy=None) -> dict:
    """One cell's results: ``path`` reused (``reuse``, settings and policy checked) or run and written to ``stage``;
    by the policy folder ``policy`` (default: ``policies_dir/<the cell's policy>``)."""
    pol = Path(policy) if policy is not None else policies_dir / S.get_scenario(name).policy
    if reuse and path.is_file():
        try:
            res = RC.load_results(path, cell=name)  # that cell's, arrays agreeing with its metadata
        except ValueError as err:
            raise ValueError(f"--reuse: {err}") from None
        want, have = expected_settings(name, scfg), RC.trial_settings(res["meta"])
        diff = RC.settings_difference(want, have)
        if diff:
            raise ValueError(f"--reuse: {path} has " + ", ".join(f"{k}={have.get(k)!r}" for k in diff)
                             + ", this run needs " + ", ".join(f"{k}={want[k]!r}" for k in diff)
                             + "; rerun without --reuse or match --seeds/--duration")
        other = RC.policy_difference(res["meta"], pol)
        if other:
            raise ValueError(f"--reuse: {path} was made by another policy ({other}); rerun without --reuse")
        return res
    if not (pol / "run.json").is_file() or not PF.has_policy(pol):
        raise FileNotFoundError(f"policy {pol} not found: train it with `python -m husls_lib.train "
                                f"--variant {S.get_scenario(name).variant} --out {pol}`")
    t0 = time.time()
    if workers > 1:  # each worker process loads the policy folder itself
        res = S.run_scenario(name, pol, scfg, progress=progress, workers=workers)
    else:
        policies.setdefault(pol, PF.load_any(pol))
        res = S.run_scenario(name, policies[pol], scfg, progress=progress)
    RC.save_results(res, stage / path.name, policy=P.repo_relative(pol), policy_sha256=PF.policy_digest(pol),
                   wall_time_s=round(time.time() - t0, 1), command=command)
    return RC.load_results(stage / path.name)


def reproduce(cfg: ReproduceConfig = ReproduceConfig(), policies_dir=None, progress: bool = True) -> dict:
    """Scenarios (``cfg.scenarios``, or ``cfg.reuse`` saved ones) -> figures + table; returns
    {"tables", "figures", "results"}. Never into a shipped folder (publish with ``python -m
    husls_lib.ship results``); each folder is locked while written, and its files are replaced only
    when all are made."""
    cfg = cfg.validated()
    names = list(cfg.scenarios or S.SCENARIOS)
    results_dir = P.check_output(cfg.out, flag="--out")
    figures_dir = P.check_output(cfg.figures, flag="--figures")
    policies_dir = Path(policies_dir or P.POLICIES_DIR)
    with contextlib.ExitStack() as locks:
        for folder in dict.fromkeys([results_dir.resolve(), figures_dir.resolve()]):  # one lock per folder
            locks.enter_context(W.folder_lock(folder))
        return _reproduce(cfg, names, results_dir, figures_dir, policies_dir, progress)


def _reproduce(cfg: ReproduceConfig, names, results_dir: Path, figures_dir: Path, policies_dir: Path,
               progress: bool) -> dict:
    """:func:`reproduce` once both folders are locked."""
    scfg = S.ScenarioConfig(duration=cfg.duration, seeds=tuple(range(cfg.seeds)), trial_scheme=cfg.trial_scheme)
    # the line each result file records (the worker count changes no number, so it is left out)
    command = ReproduceConfig(seeds=cfg.seeds, duration=cfg.duration, masses=tuple(cfg.masses),
                              out=str(results_dir), trial_scheme=cfg.trial_scheme).command()
    results, policies, mass_results, controller_results, reuse = {}, {}, {}, {}, cfg.reuse
    masses = [m for m in cfg.masses if set(ST.MASS_CELLS) <= set(names) and "baseline" in names]
    controllers = list(cfg.controllers) if {"baseline", "neutral"} <= set(names) else []
    files = ([f"{n}.npz" for n in names] + [mass_file(c, m) for m in masses for c in ST.MASS_CELLS]
             + [controller_file(c) for c in controllers])
    with P.staged_writes(results_dir) as stage:  # result files replaced only once every cell has run
        for name in names:
            results[name] = _cell_result(name, results_dir / f"{name}.npz", stage, scfg, reuse, policies_dir,
                                         policies, progress, command, cfg.workers)
        for m in masses:
            for c in ST.MASS_CELLS:
                mass_results.setdefault(float(m), {})[c] = _cell_result(
                    c, results_dir / mass_file(c, m), stage, dataclasses.replace(scfg, sl_mass=float(m)), reuse,
                    policies_dir, policies, progress, command, cfg.workers)
        for c in controllers:
            controller_results[c] = _cell_result(
                "neutral_balanced", results_dir / controller_file(c), stage,
                dataclasses.replace(scfg, controller=ArmControlConfig(c)), reuse, policies_dir, policies, progress,
                command, cfg.workers)
    if not cfg.no_replays:
        write_replays(results, results_dir / "replays", progress)
    tables = ST.results_tables(results, alpha=cfg.alpha)
    if controller_results:
        tables["controllers"] = ST.controller_effects(results, controller_results)
    if mass_results:
        tables["mass"] = ST.mass_effects(results, mass_results)
    tables["inputs"] = RE.input_digests(results_dir / f for f in files)
    push_tables = run_push(cfg, results_dir / "push", policies_dir, reuse) if cfg.push else {}
    if push_tables:
        tables["push"] = RE.push_rows(push_tables)
    made_by = sorted({(r["meta"].get("command", "?"), r["meta"]["duration_s"], len(r["meta"]["seeds"]),
                       r["meta"].get("policy", "?")) for r in results.values()})
    note = ("Made from these result files (their own metadata): "
            + "; ".join(f"`{c}` ({n} trials of {d:g} s, policy `{p}`)" for c, d, n, p in made_by)
            + ". DTW sums depend on sampling rate (here 50 Hz) and duration, so compare relative "
            "changes. Trials that fell enter every metric with their recorded (pre-fall) part.")
    with P.staged_writes(figures_dir) as stage:  # table and figures replaced together at the end
        RE.write_table(tables, stage, note)
        figs = [figures_dir / p.name for p in make_figures(results, stage, policies_dir, tables)]
        if push_tables:
            import matplotlib.pyplot as plt

            plt.close(F.push_recovery(push_tables, stage / "push_recovery"))
            figs.append(figures_dir / "push_recovery.png")
    return {"tables": tables, "figures": figs, "results": results}


WALKERS_JSON = "controllers_walkers.json"  # reproduce --walkers: what controllers_walkers.md is computed from
WALKER_CELLS = ("neutral", "neutral_balanced")  # each walker's cells besides one per controller: off, the thesis law
POOLED_MIN = 3  # trained policies a shipped table pools, walkers or policy pairs (the prediction interval needs k >= 3)


def reproduce_walkers(cfg: ReproduceConfig, progress: bool = True) -> dict:
    """The arm-controller table over the laden walkers ``cfg.walkers`` (the walker as the unit): per walker W
    its neutral (balancer off), neutral_balanced (the thesis law) and one balanced neutral cell per
    ``cfg.controllers`` into ``<out>/<W>/``, every arm target through the feasibility filter; the baseline
    (``data/policies/baseline``, DTW's reference) once into ``<out>/baseline.npz``; then
    :func:`husls_lib.study.controller_effects_over_walkers` into ``<figures>/controllers_walkers.md`` and
    ``.json`` (per-trial values, falls, inputs, walkers). ``cfg.push``: each walker's push thresholds
    (:func:`husls_lib.push.threshold_commands`) into ``<out>/push/<W>/<row>``, the table over walkers into
    ``<figures>/push_thresholds_policies.md``. Returns {"rows", "per_walker", "push"}."""
    walkers = {Path(f).name: Path(f) for f in cfg.walkers}
    results_dir, figures_dir = P.check_output(cfg.out), P.check_output(cfg.figures, flag="--figures")
    scfg = S.ScenarioConfig(duration=cfg.duration, seeds=tuple(range(cfg.seeds)), trial_scheme=cfg.trial_scheme,
                            feasible_arms=True)
    command = ReproduceConfig(seeds=cfg.seeds, duration=cfg.duration, out=str(results_dir), walkers=cfg.walkers,
                              controllers=cfg.controllers, trial_scheme=cfg.trial_scheme).command()
    run = dict(reuse=cfg.reuse, policies_dir=P.POLICIES_DIR, policies={}, progress=progress, command=command,
               workers=cfg.workers)
    revision = git_revision()  # the code that runs, read before the first trial
    with contextlib.ExitStack() as locks:
        for folder in dict.fromkeys([results_dir.resolve(), figures_dir.resolve()]):
            locks.enter_context(W.folder_lock(folder))
        return _reproduce_walkers(cfg, walkers, results_dir, figures_dir, scfg, run, revision)


def _reproduce_walkers(cfg, walkers, results_dir, figures_dir, scfg, run, revision) -> dict:
    """:func:`reproduce_walkers` once both folders are locked."""
    with P.staged_writes(results_dir) as stage:
        base = _cell_result("baseline", results_dir / "baseline.npz", stage, scfg, **run)
    per, falls, files = {}, {}, [results_dir / "baseline.npz"]
    for w, folder in walkers.items():
        out = results_dir / w
        cells = {"baseline": base}
        with P.staged_writes(out) as stage:
            for c in WALKER_CELLS:
                cells[c] = _cell_result(c, out / f"{c}.npz", stage, scfg, policy=folder, **run)
            for c in cfg.controllers:
                cells[c] = _cell_result("neutral_balanced", out / controller_file(c), stage,
                                        dataclasses.replace(scfg, controller=ArmControlConfig(c)), policy=folder, **run)
        per[w] = ST.controller_metrics(cells, cfg.controllers)
        falls[w] = {c: int(np.sum(r["fell"])) for c, r in cells.items() if c != "baseline"}
        files += [out / f for f in [f"{c}.npz" for c in WALKER_CELLS] + [controller_file(c) for c in cfg.controllers]]
    inputs = {f.relative_to(results_dir).as_posix(): RE.input_digests([f])[f.name] for f in files}
    rows = ST.controller_effects_over_walkers(per, level=1 - cfg.alpha)
    record = strict_json({"walkers": {w: {"path": P.repo_relative(f.resolve()), "checkpoint_sha256":
                                          PF.checkpoint_digest(PF.listed_checkpoint(f)[0])} for w, f in walkers.items()},
                          "per_walker": per, "falls": falls, "rows": rows, "inputs": inputs, "seeds": cfg.seeds,
                          "duration_s": cfg.duration, "feasible_arms": True, "alpha": cfg.alpha,
                          "command": run["command"], "git_revision": revision})
    W.write_json(figures_dir / WALKERS_JSON, record)
    W.write_text(figures_dir / "controllers_walkers.md", RE.controller_walkers_markdown(rows) + "\n")
    push = {}
    if cfg.push:
        for w, folder in walkers.items():
            for row, pc in PU.threshold_commands(results_dir / "push" / w, cfg.push_seeds, cfg.push_seconds,
                                                 folder).items():
                path = Path(pc.out) / PU.THRESHOLDS_FILE
                if not (cfg.reuse and path.is_file() and W.read_json(path).get("command") == pc.command()):
                    print(f"push thresholds {w} {row}: {pc.command()}", flush=True)
                    PU.run_command(pc)
                push[(w, row)] = path
        PU.draw_figure(list(push.values()), figures_dir)
    return {"rows": rows, "per_walker": per, "push": push}


def walkers_files(folder) -> dict:
    """``ship experiment``'s check of a ``reproduce --walkers`` table in ``folder``: {} without
    :data:`WALKERS_JSON`; else its JSON and Markdown (name -> path), refused below the study's size
    (>= study.DESIGN_TRIALS trials of >= 10 s, >= :data:`POOLED_MIN` walkers) or unless the rows and the
    table recompute from its per-trial values."""
    src = Path(folder) / WALKERS_JSON
    if not src.is_file():
        return {}
    record = W.read_json(src)
    try:
        per, rows, seeds, duration = record["per_walker"], record["rows"], record["seeds"], record["duration_s"]
    except KeyError as err:
        raise ValueError(f"{src} is not a table over walkers (missing {err})") from None
    if seeds < ST.DESIGN_TRIALS or duration < 10.0 or len(per) < POOLED_MIN:
        raise ValueError(f"{src}: {seeds} trials of {duration:g} s on {len(per)} walkers is a quick look; a shipped "
                         f"table has >= {ST.DESIGN_TRIALS} of >= 10 s on >= {POOLED_MIN} walkers")
    again = ST.controller_effects_over_walkers(per, level=1 - record["alpha"])
    table = Path(folder) / "controllers_walkers.md"
    if strict_json(again) != rows or table.read_text() != RE.controller_walkers_markdown(again) + "\n":
        raise ValueError(f"{src}: its rows or {table.name} do not recompute from its per-trial values")
    return {src.name: src, table.name: table}


def write_replays(results: dict, folder: Path, progress: bool = True) -> list[Path]:
    """``<folder>/<cell>.html``: the offline replay (:mod:`husls_lib.replay`) of each cell's
    seed-0 trial (cells without seed 0 are skipped)."""
    out = []
    for name, res in results.items():
        if 0 in res["meta"]["seeds"]:
            out.append(RL.write_replay(res, folder / f"{name}.html", RL.ReplayConfig(trial=res["meta"]["seeds"].index(0))))
            if progress:
                print(f"replay of {name} (seed 0) -> {out[-1]}", flush=True)
    return out


def run_push(cfg: ReproduceConfig, out: Path, policies_dir: Path, reuse: bool) -> dict:
    """The push comparison (:data:`husls_lib.push.PUSH_PROTOCOL`) into ``out/<row>/push_table.json``;
    with ``reuse`` a row whose file records the same command is read instead of run."""
    tables = {}
    for name, cmd in PU.protocol_commands(out, cfg.push_seeds, cfg.push_seconds, policies_dir / "curriculum").items():
        path = Path(cmd.out) / "push_table.json"
        if reuse and path.is_file() and json.loads(path.read_text()).get("command") == cmd.command():
            tables[name] = json.loads(path.read_text())
            continue
        print(f"push row {name}: {cmd.command()}", flush=True)
        tables[name] = PU.run_command(cmd)
    return tables


# ---------------------------------------------------------------------- what ships --
def results_publication(results_dir, figures_dir) -> tuple[W.Publication, W.Publication]:
    """``ship results``: every study cell's ``<cell>.npz`` (self-consistent, made by the shipped
    policy, one full-size trial setting, no two identical trials) -> ``data/study``; ``results.md``/
    ``.csv`` (whose recorded input digests match those files) and the figures -> ``figures/``.
    Refused when the new table drops a section or an input file of the shipped one."""
    results_dir = W.finished_source(results_dir, "results folder")
    figures_dir = W.finished_source(figures_dir, "figures folder")
    cell_of = {f"{c}.npz": c for c in S.SCENARIOS}  # file -> the cell it must hold (mass runs too)
    cell_of.update({mass_file(c, m): c for m in ST.MASS_LEVELS for c in ST.MASS_CELLS})
    missing = [n for n in cell_of if not (results_dir / n).is_file()]
    if missing:
        raise ValueError(f"{results_dir}: study cells missing: {missing}; run `python -m husls_lib.reproduce`")
    cell_of.update({controller_file(c): "neutral_balanced" for c in CONTROLLERS
                    if (results_dir / controller_file(c)).is_file()})
    npz, settings = {name: results_dir / name for name in cell_of}, set()
    for name, path in npz.items():
        res = RC.load_results(path, cell=cell_of[name])
        settings.add((res["meta"]["duration_s"], tuple(res["meta"]["seeds"])))
        other = RC.policy_difference(res["meta"], P.POLICIES_DIR / S.get_scenario(cell_of[name]).policy)
        if other:
            raise ValueError(f"{path} was not made by the shipped policy ({other})")
        _refuse_copies(path, res)
    if len(settings) != 1:
        raise ValueError(f"{results_dir}: the cells were run with different trial settings {sorted(settings)}")
    (duration, seeds), = settings
    if not ReproduceConfig(seeds=len(seeds), duration=duration).full_size:
        raise ValueError(f"{results_dir}: {len(seeds)} trials of {duration:g} s is a quick look, below the study's size")
    table = figures_dir / "results.md"
    recorded, digests = RE.recorded_digests(table), RE.input_digests(npz.values())
    if recorded != digests:
        raise ValueError(f"{table} was made from other result files than {results_dir} "
                         f"(recorded {recorded}, found {digests})")
    dropped = RE.dropped_content(P.FIGURES_DIR / "results.md", table)
    if dropped:
        raise ValueError(f"{table} drops what the shipped table holds: {dropped}; rerun "
                         "`python -m husls_lib.reproduce` with the options that made it (its input files and sections)")
    stems = FIGURE_NAMES + (("push_recovery",) if (figures_dir / "push_recovery.png").is_file() else ())  # --push
    figs = {f"{n}.{ext}": figures_dir / f"{n}.{ext}" for n in stems for ext in ("png", "pdf")}
    figs.update({n: figures_dir / n for n in ("results.md", "results.csv")})
    missing = [n for n, p in figs.items() if not p.is_file()]
    if missing:
        raise ValueError(f"{figures_dir}: files missing: {missing}")
    return W.Publication(P.RESULTS_DIR, npz), W.Publication(P.FIGURES_DIR, figs)


def _refuse_copies(path, res: dict) -> None:
    copies = RC.identical_trials(res)
    if copies:
        raise ValueError(f"{path}: trials {copies} (by index) are identical copies; rerun with `--trial-scheme distinct`")


# a seed-level table pools >= POOLED_MIN policy pairs and no fewer than the shipped one: it only grows (issue 36: >= 5)


def seeds_publication(results_dir, figures_dir) -> tuple[W.Publication, W.Publication]:
    """``ship seeds``: ``reproduce --policy-sets``' ``seed_level.json`` + ``seed_level.md`` ->
    ``data/study`` and ``figures/``. Refused unless it ran at full size on >= :data:`POOLED_MIN`
    sets of distinct policies (and no fewer than the shipped table's), each set's result files under
    ``results_dir/<set>`` still have the recorded digests and hold no two identical trials, and the
    claims and the table recompute from its per-trial values."""
    results_dir = W.finished_source(results_dir, "results folder")
    src = W.finished_source(figures_dir, "figures folder") / SEED_LEVEL_JSON
    record = W.read_json(src)
    try:
        sets, claims = record["sets"], record["claims"]
    except KeyError as err:
        raise ValueError(f"{src} is not a seed-level record (missing {err})") from None
    if not record.get("full_size"):
        raise ValueError(f"{src}: {record.get('seeds')} trials of {record.get('duration_s')} s is a quick look")
    digests = [tuple(sorted(v["checkpoint_sha256"] for v in s["policies"].values())) for s in sets.values()]
    shipped = P.RESULTS_DIR / SEED_LEVEL_JSON
    need = max(POOLED_MIN, len(W.read_json(shipped)["sets"]) if shipped.is_file() else 0)
    if len(sets) < need or len(set(digests)) != len(digests):
        raise ValueError(f"{src}: {len(sets)} policy sets ({len(set(digests))} distinct); a shipped table "
                         f"pools >= {need} independently trained pairs ({POOLED_MIN}, and no fewer than "
                         f"{shipped} pools)")
    for name, s in sets.items():
        folder = results_dir / name
        if RE.input_digests(folder / f for f in s["inputs"] if (folder / f).is_file()) != s["inputs"]:
            raise ValueError(f"{folder}: the result files differ from those {src} was computed from")
        for f in s["inputs"]:
            _refuse_copies(folder / f, RC.load_results(folder / f))
    again = claims_from_record(record)
    if strict_json(again) != claims:
        raise ValueError(f"{src}: its claims do not recompute from its per-trial values")
    table = Path(figures_dir) / "seed_level.md"
    if table.read_text() != RE.format_seed_level(again):
        raise ValueError(f"{table} is not the table of {src}")
    return W.Publication(P.RESULTS_DIR, {SEED_LEVEL_JSON: src}), W.Publication(P.FIGURES_DIR, {"seed_level.md": table})


def main() -> None:
    """The command line: ``python -m husls_lib.reproduce --help``."""
    CM.run_cli("python -m husls_lib.reproduce", ReproduceConfig, run_command, CM.summary(__doc__))


def run_command(cmd: ReproduceConfig) -> dict:
    """Run a :class:`ReproduceConfig`: :func:`reproduce`, then print the table and the figures."""
    cmd = cmd.validated()
    if cmd.policy_sets:
        out = reproduce_policy_sets(cmd, {Path(f).name: Path(f) for f in cmd.policy_sets})
        print(RE.format_seed_level(out["claims"]))
        return out
    if cmd.walkers:
        out = reproduce_walkers(cmd)
        print(RE.controller_walkers_markdown(out["rows"]))
        return out
    out = reproduce(cmd)
    print(RE.format_markdown(out["tables"]))
    print("figures:", ", ".join(str(p) for p in out["figures"]))
    if cmd.manipulation:  # each shipped study from its own recorded command
        out["manipulation"] = {name: MS.run_command(c) for name, c in MS.shipped_commands(
            Path(cmd.out) / "manipulation").items()}
    return out


if __name__ == "__main__":
    main()
