"""Push recovery: a pelvis impulse during walking, swept to failure (issue: balance where the
arms have authority).

A push is a constant horizontal force on the pelvis, ``impulse / duration`` N for ``duration``
s, in a world direction (+-x: the walking direction, +-y: sideways), starting at the first
control step after ``earliest`` s at which the gait is in the chosen contact phase (left or
right single support, double support). The trial then runs to its end; it *survives* if it does
not fall. A sweep runs every impulse level on the same seeds (so balancers pair); the **maximum
recoverable impulse** is the 50 % survival point of a logistic fit, with a bootstrap CI::

    python -m husls_lib.push --scenario neutral --direction y+ --phase left --impulses 0 30 60 90 --seeds 20
"""
from __future__ import annotations

import dataclasses
import json
import time
from pathlib import Path

import numpy as np

from husls_lib import analysis as A
from husls_lib import balance as B
from husls_lib import balancers as BL
from husls_lib import commands as CM
from husls_lib import constants as C
from husls_lib import curriculum as CU
from husls_lib import figures as F
from husls_lib import paths as P
from husls_lib import policy_files as PF
from husls_lib import report as RE
from husls_lib import scenarios as S
from husls_lib import task as TK
from husls_lib import writes as W
from husls_lib.provenance import git_revision, strict_json

PHASES: dict[str, int] = {"left": B.LEFT, "right": B.RIGHT, "double": B.DOUBLE}  # contact phase at the push


@dataclasses.dataclass(frozen=True)
class PushConfig:
    """One push. Units: N s, s."""
    impulse: float = 60.0        # N s (force x duration)
    direction: str = "y+"        # world direction, one of CU.PUSH_DIRECTIONS
    phase: str = "left"          # contact phase the push starts in, one of PHASES
    duration: float = 0.2        # s the force acts
    earliest: float = 3.0        # s into the trial before which no push starts

    def validated(self) -> "PushConfig":
        if not (np.isfinite(self.impulse) and 0 <= self.impulse <= 1000):
            raise ValueError(f"impulse {self.impulse!r} N s must be in 0..1000")
        if self.direction not in CU.PUSH_DIRECTIONS:
            raise ValueError(f"direction {self.direction!r}; allowed: {list(CU.PUSH_DIRECTIONS)}")
        if self.phase not in PHASES:
            raise ValueError(f"phase {self.phase!r}; allowed: {list(PHASES)}")
        if not (np.isfinite(self.duration) and C.CONTROL_DT <= self.duration <= 2.0):
            raise ValueError(f"duration {self.duration!r} s must be in {C.CONTROL_DT}..2")
        if not (np.isfinite(self.earliest) and self.earliest >= 0):
            raise ValueError(f"earliest {self.earliest!r} s must be >= 0")
        return self

    def force(self) -> np.ndarray:
        """(3,) N: the world force while the push acts."""
        dx, dy = CU.PUSH_DIRECTIONS[self.direction]
        return np.array([dx, dy, 0.0]) * self.impulse / self.duration


def run_push_trial(scenario: str, policy, seed: int, push: PushConfig, cfg: S.ScenarioConfig = S.ScenarioConfig(),
                   built=None, on_step=None, arm_hook=None) -> dict:
    """One pushed trial: {survived, fell, fall_step, push_step (-1: the phase never came),
    impulse_applied (N s)}. The pelvis force is set in ``data.xfrc_applied`` for the push's
    control steps (held over their physics substeps) and cleared after. ``on_step(trial, est,
    force)`` (optional) sees each control step with the (3,) N force it ran under (the viewer
    records a push trial so). ``arm_hook``: the arms' targets (:class:`husls_lib.scenarios.Trial`;
    None: the cell's own)."""
    push = push.validated()
    trial = S.Trial(scenario, policy, seed, cfg, built=built, arm_hook=arm_hook)
    pelvis = trial.robot.model.body(C.PELVIS_BODY).id
    n_steps = int(round(cfg.duration / C.CONTROL_DT))
    n_push = int(round(push.duration / C.CONTROL_DT))
    first = int(np.ceil(push.earliest / C.CONTROL_DT))
    start, phase, applied = -1, None, 0.0
    for i in range(n_steps):
        if start < 0 and i >= first and phase == PHASES[push.phase]:
            start = i
        on = start >= 0 and i < start + n_push
        force = push.force() if on else np.zeros(3)
        trial.data.xfrc_applied[pelvis, :3] = force
        est = trial.step()
        if est is None:
            break
        if on_step is not None:
            on_step(trial, est, force)
        applied += push.impulse / n_push if on else 0.0
        phase = est.phase
    trial.data.xfrc_applied[pelvis] = 0.0
    fell = trial.fall_step >= 0
    return {"survived": not fell, "fell": fell, "fall_step": trial.fall_step, "push_step": start,
            "impulse_applied": applied}


def push_sweep(scenario: str, policy, impulses, push: PushConfig, cfg: S.ScenarioConfig = S.ScenarioConfig(),
               progress: bool = True) -> dict:
    """Every impulse level on every seed of ``cfg``: {impulses (L,), survived (L, seeds) bool,
    push_step (L, seeds), seeds}. The same seeds at every level (pairs across balancers)."""
    impulses = [float(x) for x in impulses]
    if not impulses:
        raise ValueError("impulses: give at least one level")
    built = S.setup(scenario, cfg)
    survived = np.zeros((len(impulses), len(cfg.seeds)), bool)
    steps = np.full(survived.shape, -1)
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=survived.size, desc=f"{scenario} pushes {push.direction} in {push.phase}", unit="trial")
    for a, imp in enumerate(impulses):
        for b, seed in enumerate(cfg.seeds):
            r = run_push_trial(scenario, policy, seed, dataclasses.replace(push, impulse=imp), cfg, built=built)
            survived[a, b], steps[a, b] = r["survived"], r["push_step"]
            if bar is not None:
                bar.update()
    if bar is not None:
        bar.close()
    return {"impulses": np.asarray(impulses), "survived": survived, "push_step": steps, "seeds": np.asarray(cfg.seeds)}


OFF = "off"  # the unbalanced twin cell: the same servos, no controller (= every law at zero gain)


def controller_cell(controller: str, scenario_pose: str = "neutral") -> tuple[str, S.ScenarioConfig]:
    """(cell, ScenarioConfig fields) that run ``controller`` (a balancers.CONTROLLERS name, or
    ``off``) at a pose: ``off`` is the unbalanced cell, the others its balanced twin."""
    if controller != OFF and controller not in BL.CONTROLLERS:
        raise ValueError(f"unknown controller {controller!r}; allowed: {[OFF, *BL.CONTROLLERS]}")
    cell = {"neutral": "neutral", "static_reach": "static_reach"}[scenario_pose]
    return (cell, {}) if controller == OFF else (cell + "_balanced", {"controller": BL.ArmControlConfig(controller)})


def compare_controllers(policy, controllers, directions, impulses, push: PushConfig,
                        cfg: S.ScenarioConfig = S.ScenarioConfig(), progress: bool = True, n_boot: int = 1000) -> dict:
    """The push table: for every controller x direction, :func:`push_sweep` on the same seeds and
    phase, the maximum recoverable impulse with its CI, and (controllers other than ``off``) the
    paired difference to ``off`` with a bootstrap CI that resamples *seeds* jointly (pairs kept).
    Returns {rows: [...], sweeps: {(controller, direction): sweep}}."""
    rows, sweeps = [], {}
    for direction in directions:
        for name in controllers:
            cell, extra = controller_cell(name)
            sweeps[name, direction] = push_sweep(
                cell, policy, impulses, dataclasses.replace(push, direction=direction),
                dataclasses.replace(cfg, **extra), progress=progress)
        for name in controllers:
            sv = sweeps[name, direction]["survived"]
            row = {"controller": name, "direction": direction, "hardware_limits": cfg.hardware_limits,
                   "survived": sv.sum(axis=1).tolist(), "trials": sv.shape[1], **_i50(impulses, sv, n_boot)}
            if name != OFF and OFF in controllers:
                row.update(A.paired_difference(impulses, sv, sweeps[OFF, direction]["survived"], n_boot))
            rows.append(row)
    return {"rows": rows, "sweeps": sweeps}


def _i50(impulses, survived, n_boot) -> dict:
    try:
        return A.max_recoverable_impulse(impulses, survived, n_boot=n_boot)
    except ValueError as err:
        return {"i50": None, "note": str(err)}


def threshold_table(policy, controllers, direction: str, push: PushConfig, search: A.ThresholdSearch,
                    cfg: S.ScenarioConfig, progress: bool = True) -> dict:
    """For every controller x seed of ``cfg``: :func:`seed_threshold` of ``push`` in ``direction``
    on the neutral cell (``off``) or its balanced twin. Returns {per_seed: {controller: [...]},
    rows: :func:`threshold_rows`}."""
    per_seed, bar = {}, None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=len(controllers) * len(cfg.seeds), desc=f"thresholds {direction}", unit="seed")
    for name in controllers:
        cell, extra = controller_cell(name)
        c = dataclasses.replace(cfg, **extra)
        built = S.setup(cell, c)
        per_seed[name] = []
        for seed in cfg.seeds:
            def survives(impulse, seed=seed):
                p = dataclasses.replace(push, direction=direction, impulse=impulse)
                return run_push_trial(cell, policy, seed, p, c, built=built)["survived"]
            per_seed[name].append(dict(A.seed_threshold(survives, search), seed=int(seed)))
            if bar is not None:
                bar.update()
    if bar is not None:
        bar.close()
    return {"per_seed": per_seed, "rows": A.threshold_rows(per_seed, controllers)}


@dataclasses.dataclass(frozen=True)
class PushCommand:
    """Everything ``python -m husls_lib.push`` takes (the CLI and its repeat line derive from it)."""
    scenario: str = CM.option("neutral", "the cell pushed", choices=list(S.SCENARIOS))
    policy: str | None = CM.option(None, "policy folder (None: the cell's shipped one)", path=True)
    direction: str = CM.option("y+", "world push direction", choices=list(CU.PUSH_DIRECTIONS))
    phase: str = CM.option("left", "contact phase at the push", choices=list(PHASES))
    impulses: tuple = CM.option((0.0, 30.0, 60.0, 90.0), "N s levels", type=float, low=0.0, high=1000.0)
    duration: float = CM.option(0.2, "s the force acts", low=C.CONTROL_DT, high=2.0)
    seeds: int = CM.option(20, "trials per level (seeds 0..N-1)", low=1, high=1000)
    trial_seconds: float = CM.option(6.0, "s per trial")
    out: str = CM.option(str(P.RUNS_DIR / "push"), "output folder (push_sweep.json; with --controllers "
                         "push_table.json)", path=True, always=True)
    controllers: tuple | None = CM.option(None, "compare these arm controllers (off and balancers.CONTROLLERS "
                                          "names) on the neutral cell, paired on the same seeds, instead of "
                                          "sweeping --scenario")
    directions: tuple | None = CM.option(None, "with --controllers: the push directions (default: --direction)",
                                         choices=list(CU.PUSH_DIRECTIONS))
    hardware_limits: bool = CM.option(False, "clip every actuator torque to its limit (Gen3 32 / 13 N m, H1's motors)")
    thresholds: bool = CM.option(False, "with --controllers: each seed's threshold impulse by bisection (analysis.ThresholdSearch) "
                                 "instead of the --impulses grid, into push_thresholds.json")
    search_low: float = CM.option(A.ThresholdSearch.low, "N s: --thresholds' first bracket, lower end")
    search_high: float = CM.option(A.ThresholdSearch.high, "N s: --thresholds' first bracket, upper end")
    tolerance: float = CM.option(A.ThresholdSearch.tolerance, "N s: --thresholds' bisection stops at this bracket width")
    trial_scheme: str = CM.option("distinct", "how a seed makes its start state (scenarios.TRIAL_SCHEMES): distinct, "
                                  "every trial new; draw, the tables made before 2026-12-23",
                                  choices=list(TK.TRIAL_SCHEMES), always=True)
    figure: tuple | None = CM.option(None, "draw the push_recovery figure of these push_table.json files into "
                                     "--out (runs no trial; publish with `python -m husls_lib.ship figure "
                                     "OUT/push_recovery push_recovery`)", path=True)

    def push(self) -> PushConfig:
        return PushConfig(direction=self.direction, phase=self.phase, duration=self.duration).validated()

    def scenario_config(self) -> S.ScenarioConfig:
        return S.ScenarioConfig(duration=self.trial_seconds, seeds=tuple(range(self.seeds)),
                                hardware_limits=self.hardware_limits, trial_scheme=self.trial_scheme).validated()

    def search(self) -> A.ThresholdSearch:
        return A.ThresholdSearch(self.search_low, self.search_high, self.tolerance).validated()

    def policy_dir(self) -> Path:
        return Path(self.policy) if self.policy else P.POLICIES_DIR / S.get_scenario(self.scenario).policy

    def validated(self) -> "PushCommand":
        """``ValueError`` naming the bad value; nothing runs."""
        CM.check_bounds(self)
        push = self.push()
        if not self.impulses:
            raise ValueError("impulses: give at least one level")
        self.scenario_config()
        if self.trial_seconds <= push.earliest + push.duration:
            raise ValueError(f"trial_seconds {self.trial_seconds:g} must exceed the push's start {push.earliest:g} s "
                             f"+ {push.duration:g} s")
        for c in self.controllers or ():
            controller_cell(c)
        if self.figure and self.controllers:
            raise ValueError("figure draws existing push tables; it runs no --controllers comparison")
        if self.thresholds:
            if not self.controllers:
                raise ValueError("thresholds needs controllers (it compares them, seed by seed)")
            self.search()
        if self.directions and not self.controllers:
            raise ValueError("directions needs controllers (a single sweep pushes in --direction)")
        return self

    def command(self) -> str:
        return CM.command("python -m husls_lib.push", self)


def main() -> None:
    """The command line: ``python -m husls_lib.push --help``."""
    CM.run_cli("python -m husls_lib.push", PushCommand, run_command, CM.summary(__doc__))


def run_command(cmd: PushCommand) -> dict:
    """Run a :class:`PushCommand`: a sweep (push_sweep.json) or the controllers' table (push_table.json)."""
    cmd = cmd.validated()
    if cmd.figure:
        return draw_figure(cmd.figure, cmd.out)
    sc, push, cfg, pol_dir = S.get_scenario(cmd.scenario), cmd.push(), cmd.scenario_config(), cmd.policy_dir()
    if PF.policy_variant(pol_dir) != sc.variant:
        raise ValueError(f"{pol_dir} is not a {sc.variant!r} policy")
    out = P.check_output(cmd.out)
    t0 = time.time()
    with W.folder_lock(out):
        if cmd.thresholds:
            return _write_thresholds(cmd, PF.load_any(pol_dir), pol_dir, push, cfg, out, t0)
        if cmd.controllers:
            return _write_table(cmd, PF.load_any(pol_dir), pol_dir, push, cfg, out, t0)
        res = push_sweep(cmd.scenario, PF.load_any(pol_dir), cmd.impulses, push, cfg)
        try:
            fit = A.max_recoverable_impulse(res["impulses"], res["survived"])
        except ValueError as err:
            fit = {"i50": None, "note": str(err)}
        rows = [{"impulse_n_s": float(i), "survived": int(s.sum()), "trials": len(s)}
                for i, s in zip(res["impulses"], res["survived"])]
        record = {"scenario": cmd.scenario, "policy": P.repo_relative(pol_dir), "push": dataclasses.asdict(push),
                  "levels": rows, "max_recoverable_impulse": fit, "seeds": list(cfg.seeds),
                  "trial_seconds": cfg.duration, "push_step": res["push_step"].tolist(), "command": cmd.command(),
                  "git_revision": git_revision(), "wall_time_s": round(time.time() - t0, 1)}
        W.write_json(out / "push_sweep.json", strict_json(record))
    for r in rows:
        print(f"{r['impulse_n_s']:7.1f} N s: {r['survived']}/{r['trials']} survived")
    print("maximum recoverable impulse:", fit, "->", out / "push_sweep.json")
    return record


def _write_table(cmd: PushCommand, policy, pol_dir, push: PushConfig, cfg: S.ScenarioConfig, out: Path,
                 t0: float) -> dict:
    """The ``--controllers`` mode: :func:`compare_controllers` -> ``push_table.json`` and a printed table."""
    directions = cmd.directions or (cmd.direction,)
    res = compare_controllers(policy, cmd.controllers, directions, cmd.impulses, push, cfg)
    record = {"rows": res["rows"], "impulses": [float(i) for i in cmd.impulses], "push": dataclasses.asdict(push),
              "seeds": list(cfg.seeds), "trial_seconds": cfg.duration, "policy": P.repo_relative(pol_dir),
              "hardware_limits": cfg.hardware_limits, "command": cmd.command(), "git_revision": git_revision(),
              "wall_time_s": round(time.time() - t0, 1)}
    W.write_json(out / "push_table.json", strict_json(record))
    print(RE.format_push_table(res["rows"]))
    print("->", out / "push_table.json")
    return record


THRESHOLDS_FILE = "push_thresholds.json"


def _write_thresholds(cmd: PushCommand, policy, pol_dir, push: PushConfig, cfg: S.ScenarioConfig, out: Path,
                      t0: float) -> dict:
    """The ``--thresholds`` mode: :func:`threshold_table` per direction -> ``push_thresholds.json``."""
    record = {"directions": {}, "push": dataclasses.asdict(push), "search": dataclasses.asdict(cmd.search()),
              "controllers": list(cmd.controllers), "seeds": list(cfg.seeds), "trial_seconds": cfg.duration,
              "trial_scheme": cfg.trial_scheme, "hardware_limits": cfg.hardware_limits,
              "equivalence_margin_n_s": A.EQUIVALENCE_MARGIN, "policy": P.repo_relative(pol_dir),
              "command": cmd.command(), "git_revision": git_revision()}
    for direction in cmd.directions or (cmd.direction,):
        record["directions"][direction] = threshold_table(policy, cmd.controllers, direction, push, cmd.search(), cfg)
    record["wall_time_s"] = round(time.time() - t0, 1)
    W.write_json(out / THRESHOLDS_FILE, strict_json(record))
    print(RE.threshold_markdown({out.name: json.loads((out / THRESHOLDS_FILE).read_text())}))  # as the docs show it
    print("->", out / THRESHOLDS_FILE)
    return record


def check_thresholds(record: dict) -> None:
    """``ValueError`` unless a push_thresholds.json record is complete and its rows recompute from
    its per-seed outcomes (what ``ship experiment`` publishes)."""
    try:
        dirs, controllers, seeds = record["directions"], record["controllers"], record["seeds"]
    except (KeyError, TypeError) as err:
        raise ValueError(f"not a push thresholds record (missing {err})") from None
    for d, table in dirs.items():
        per = table["per_seed"]
        if set(per) != set(controllers) or any(len(v) != len(seeds) for v in per.values()):
            raise ValueError(f"push thresholds {d}: per-seed entries for {sorted(per)} x "
                             f"{sorted({len(v) for v in per.values()})} seeds, the record lists {controllers} x {len(seeds)}")
        again = strict_json(A.threshold_rows(per, controllers, record.get("equivalence_margin_n_s", A.EQUIVALENCE_MARGIN)))
        if again != table["rows"]:
            raise ValueError(f"push thresholds {d}: the rows do not recompute from the per-seed outcomes")


def threshold_commands(out, seeds: int = 20, trial_seconds: float = 6.0, policy=None) -> dict:
    """The ``--thresholds`` :class:`PushCommand` of each :data:`PUSH_PROTOCOL` row (its directions and
    torque limits; the search replaces its impulse grid), writing into ``out/<name>``."""
    return {name: PushCommand(policy=None if policy is None else str(policy), seeds=seeds, trial_seconds=trial_seconds,
                              out=str(Path(out) / name), controllers=PUSH_CONTROLLERS, directions=dirs,
                              hardware_limits=limits, thresholds=True)
            for name, (dirs, limits, _) in PUSH_PROTOCOL.items()}


# The push study of ``reproduce --push``: name -> (directions, torque limits on, impulse levels N s).
# The levels bracket each row's survival drop for the shipped curriculum policy (chosen from coarse
# sweeps: data/experiments/push_tables_curriculum); every row compares PUSH_CONTROLLERS paired.
PUSH_CONTROLLERS: tuple[str, ...] = ("off", "thesis", "momentum", "qp")
PUSH_PROTOCOL: dict[str, tuple] = {
    "y+": (("y+",), False, (40.0, 55.0, 65.0, 75.0, 90.0)),
    "y-": (("y-",), False, (55.0, 75.0, 95.0, 115.0, 135.0)),
    "y+_limits": (("y+",), True, (55.0, 60.0, 65.0, 70.0, 75.0)),
}


def protocol_commands(out, seeds: int = 20, trial_seconds: float = 6.0, policy=None) -> dict:
    """The :class:`PushCommand` of each :data:`PUSH_PROTOCOL` row, writing into ``out/<name>``."""
    return {name: PushCommand(policy=None if policy is None else str(policy), impulses=imp, seeds=seeds,
                              trial_seconds=trial_seconds, out=str(Path(out) / name), controllers=PUSH_CONTROLLERS,
                              directions=dirs, hardware_limits=limits)
            for name, (dirs, limits, imp) in PUSH_PROTOCOL.items()}


def threshold_label(record: dict) -> str:
    """A push_thresholds.json record's row name: its directions, and " limits" with hardware limits."""
    return f"{'/'.join(record['directions'])}{' limits' if record.get('hardware_limits') else ''}"


def draw_figure(table_paths, out) -> dict:
    """The push_recovery figure (:func:`husls_lib.figures.push_recovery`) of ``push_table.json``
    files, one panel each, into ``out/push_recovery.png/.pdf``; of ``push_thresholds.json`` files,
    the push_thresholds figure (:func:`husls_lib.figures.push_thresholds`) into ``out/push_thresholds.*``
    and, when they come from two or more policies, the table over them (the policy as the unit,
    :func:`husls_lib.report.threshold_policy_markdown`) into ``out/push_thresholds_policies.md``."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    tables, thresholds = {}, {}
    for t in table_paths:
        t = Path(t)
        if not t.is_file():
            raise FileNotFoundError(f"push table {str(t)!r} does not exist")
        rec = json.loads(t.read_text())
        if "directions" in rec:  # a push_thresholds.json
            check_thresholds(rec)
            thresholds.setdefault(rec["policy"], {})[threshold_label(rec)] = rec
            continue
        if "rows" not in rec:
            raise ValueError(f"{t} is not a push_table.json (no rows) or a push_thresholds.json (no directions)")
        limits = " limits" if rec.get("hardware_limits") else ""
        tables[f"{'/'.join(dict.fromkeys(r['direction'] for r in rec['rows']))}{limits}"] = rec
    if tables and thresholds:
        raise ValueError("figure: give push_table.json files or push_thresholds.json files, not both")
    out = P.check_output(out)
    if len(thresholds) > 1:  # several policies: the table with the policy as the unit
        if len({tuple(v) for v in thresholds.values()}) != 1:
            raise ValueError(f"figure: the policies' push rows differ: { {p: list(v) for p, v in thresholds.items()} }")
        table = RE.threshold_policy_markdown(thresholds)
        W.write_text(out / "push_thresholds_policies.md", table + "\n")
        print(table, "\n->", out / "push_thresholds_policies.md")
    if thresholds:
        one = len(thresholds) == 1
        panels = {(k if one else f"{Path(p).name} {k}"): r for p, rows in thresholds.items() for k, r in rows.items()}
        paths = W.save_figure(F.push_thresholds(panels), out / "push_thresholds")
        plt.close("all")
        print("figure ->", ", ".join(map(str, paths)))
        return {"figure": paths, "tables": panels}
    paths = W.save_figure(F.push_recovery(tables), out / "push_recovery")
    plt.close("all")
    print("figure ->", ", ".join(map(str, paths)))
    return {"figure": paths, "tables": tables}


if __name__ == "__main__":
    main()


PUSH_MIN_TRIALS, PUSH_MIN_LEVELS = 20, 4  # the push protocol's size (per impulse level; levels)


def check_push_table(table: dict, path) -> None:
    """``ValueError`` naming ``path`` unless ``table`` (``push_table.json``) is a paired comparison at
    the protocol's size: the balancer off among its controllers, >= 20 trials per level, >= 4 levels,
    every controller in every direction."""
    try:
        rows, levels = table["rows"], table["impulses"]
        ctl = {r["controller"] for r in rows}
        dirs = {r["direction"] for r in rows}
        trials = min(r["trials"] for r in rows)
    except (KeyError, TypeError, ValueError) as err:
        raise ValueError(f"{path} is not a push table (missing {err})") from None
    if "off" not in ctl or len(ctl) < 2:
        raise ValueError(f"{path}: controllers {sorted(ctl)}; a shipped table pairs 'off' with at least one other")
    if trials < PUSH_MIN_TRIALS or len(levels) < PUSH_MIN_LEVELS:
        raise ValueError(f"{path}: {trials} trials per level at {len(levels)} levels is a quick look; the protocol "
                         f"has >= {PUSH_MIN_TRIALS} at >= {PUSH_MIN_LEVELS}")
    if len(rows) != len(ctl) * len(dirs):
        raise ValueError(f"{path}: {len(rows)} rows for {len(ctl)} controllers x {len(dirs)} directions")


PUSH_SEEDS_MIN = 20  # seeds of a shipped push-thresholds record (the protocol's)


def threshold_files(folder) -> dict:
    """``folder``'s ``push_thresholds*.json`` (one per push row), each complete, full size and
    recomputing (:func:`check_thresholds`): name -> path, for ``ship experiment``."""
    out = {}
    for t in sorted(Path(folder).glob(Path(THRESHOLDS_FILE).stem + "*.json")):
        record = W.read_json(t)
        try:
            check_thresholds(record)
        except ValueError as err:
            raise ValueError(f"{t}: {err}") from None
        if len(record["seeds"]) < PUSH_SEEDS_MIN:
            raise ValueError(f"{t}: {len(record['seeds'])} seeds is a quick look; a shipped table has >= {PUSH_SEEDS_MIN}")
        out[t.name] = t
    return out


def push_publication(paths, name: str) -> W.Publication:
    """``ship push``: push tables (``push_table.json`` of ``push --controllers``, one per folder or
    file), each checked (:func:`check_push_table`) -> ``data/experiments/<name>/push_table_<k>.json``."""
    dest, files = P.DATA_DIR / "experiments" / W.plain_name(name), {}
    for k, src in enumerate(paths):
        f = Path(src) / "push_table.json" if Path(src).is_dir() else Path(src)
        if not f.is_file():
            raise FileNotFoundError(f"{f} does not exist; run `python -m husls_lib.push --controllers ...`")
        check_push_table(W.read_json(W.finished_source(f, "push table")), f)
        files[f"push_table_{k}.json"] = f
    return W.Publication(dest, files, whole=True)
