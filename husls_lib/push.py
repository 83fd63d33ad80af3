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
from husls_lib import figures as F
from husls_lib import paths as P
from husls_lib import policy_files as PF
from husls_lib import scenarios as S
from husls_lib import writes as W
from husls_lib.provenance import git_revision, strict_json

# world push directions (x: the walking direction), spelt "y-" rather than "-y" so that a CLI value
# never reads as a flag
DIRECTIONS: dict[str, tuple[float, float]] = {"x+": (1.0, 0.0), "x-": (-1.0, 0.0), "y+": (0.0, 1.0), "y-": (0.0, -1.0)}
PHASES: dict[str, int] = {"left": B.LEFT, "right": B.RIGHT, "double": B.DOUBLE}  # contact phase at the push


@dataclasses.dataclass(frozen=True)
class PushConfig:
    """One push. Units: N s, s."""
    impulse: float = 60.0        # N s (force x duration)
    direction: str = "y+"        # world direction, one of DIRECTIONS
    phase: str = "left"          # contact phase the push starts in, one of PHASES
    duration: float = 0.2        # s the force acts
    earliest: float = 3.0        # s into the trial before which no push starts

    def validated(self) -> "PushConfig":
        if not (np.isfinite(self.impulse) and 0 <= self.impulse <= 1000):
            raise ValueError(f"impulse {self.impulse!r} N s must be in 0..1000")
        if self.direction not in DIRECTIONS:
            raise ValueError(f"direction {self.direction!r}; allowed: {list(DIRECTIONS)}")
        if self.phase not in PHASES:
            raise ValueError(f"phase {self.phase!r}; allowed: {list(PHASES)}")
        if not (np.isfinite(self.duration) and C.CONTROL_DT <= self.duration <= 2.0):
            raise ValueError(f"duration {self.duration!r} s must be in {C.CONTROL_DT}..2")
        if not (np.isfinite(self.earliest) and self.earliest >= 0):
            raise ValueError(f"earliest {self.earliest!r} s must be >= 0")
        return self

    def force(self) -> np.ndarray:
        """(3,) N: the world force while the push acts."""
        dx, dy = DIRECTIONS[self.direction]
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
                row.update(paired_difference(impulses, sv, sweeps[OFF, direction]["survived"], n_boot))
            rows.append(row)
    return {"rows": rows, "sweeps": sweeps}


def _i50(impulses, survived, n_boot) -> dict:
    try:
        return max_recoverable_impulse(impulses, survived, n_boot=n_boot)
    except ValueError as err:
        return {"i50": None, "note": str(err)}


def paired_difference(impulses, survived_a, survived_b, n_boot: int = 1000, level: float = 0.95, seed: int = 0) -> dict:
    """I50(a) - I50(b) in N s with a percentile-bootstrap CI over seeds resampled jointly
    (``survived_*`` (L, n) on the same seeds); resamples without a fit for either are skipped."""
    def i50(sv):
        lo, hi = separation(impulses, sv)
        return (lo + hi) / 2 if lo is not None else logistic_fit(impulses, sv)[0]

    try:
        diff = i50(survived_a) - i50(survived_b)
    except ValueError as err:
        return {"diff_n_s": None, "diff_note": str(err)}
    rng = np.random.default_rng(seed)
    boots = []
    n = survived_a.shape[1]
    for _ in range(n_boot):
        k = rng.integers(n, size=n)
        try:
            boots.append(i50(survived_a[:, k]) - i50(survived_b[:, k]))
        except ValueError:
            pass
    lo, hi = np.quantile(boots, [(1 - level) / 2, (1 + level) / 2]) if boots else (np.nan, np.nan)
    return {"diff_n_s": float(diff), "diff_ci_low": float(lo), "diff_ci_high": float(hi),
            "diff_boot_used": len(boots)}


def logistic_fit(impulses, survived) -> tuple[float, float]:
    """(I50 in N s, slope per N s) of P(survive | I) = 1 / (1 + exp(slope (I - I50))) by
    maximum likelihood on per-trial outcomes; ``impulses`` (L,), ``survived`` (L, n) bool.
    ``ValueError`` when the data hold no crossing (all survive or all fail at every level)."""
    from scipy import optimize

    x = np.repeat(np.asarray(impulses, float), np.asarray(survived).shape[1])
    y = np.asarray(survived, float).ravel()
    if y.min() == y.max():
        raise ValueError("every trial " + ("survived" if y.max() else "fell") + ": no 50 % point in this range")
    lo, hi = separation(impulses, survived)
    if lo is not None:
        raise ValueError(f"complete separation: every trial survived up to {lo:g} N s and fell from {hi:g} N s "
                         "(no maximum-likelihood fit; add levels in between)")
    scale = max(np.ptp(x), 1.0)

    def nll(p):
        i50, log_k = p
        z = np.exp(log_k) / scale * (x - i50)
        return float(np.sum(np.logaddexp(0.0, z) - (1 - y) * z))  # -log L, P(survive) = sigmoid(-z)

    best = optimize.minimize(nll, x0=[float(np.median(x)), np.log(4.0)], method="Nelder-Mead",
                             options={"xatol": 1e-6, "fatol": 1e-9, "maxiter": 4000})
    return float(best.x[0]), float(np.exp(best.x[1]) / scale)


def separation(impulses, survived) -> tuple:
    """(highest impulse with a survivor, lowest with a fall) if every survivor was pushed less
    than every trial that fell (complete separation: the logistic MLE does not exist), else
    (None, None)."""
    x = np.repeat(np.asarray(impulses, float), np.asarray(survived).shape[1])
    y = np.asarray(survived, bool).ravel()
    if y.all() or not y.any() or x[y].max() >= x[~y].min():
        return None, None
    return float(x[y].max()), float(x[~y].min())


def max_recoverable_impulse(impulses, survived, n_boot: int = 1000, level: float = 0.95, seed: int = 0) -> dict:
    """The 50 % survival impulse (N s) of :func:`logistic_fit` with a percentile-bootstrap CI
    (trials resampled within each level; resamples with no crossing are skipped and counted).
    Under complete separation (:func:`separation`) the 50 % point is only bracketed: ``i50`` is
    the bracket's middle, the CI the bracket itself, ``separated`` True."""
    survived = np.asarray(survived, bool)
    lo, hi = separation(impulses, survived)
    if lo is not None:
        return {"i50": (lo + hi) / 2, "slope": float("inf"), "ci_low": lo, "ci_high": hi, "boot_skipped": 0,
                "separated": True}
    i50, slope = logistic_fit(impulses, survived)
    rng = np.random.default_rng(seed)
    boots, skipped = [], 0
    for _ in range(n_boot):
        pick = survived[:, rng.integers(survived.shape[1], size=survived.shape[1])]
        try:
            boots.append(logistic_fit(impulses, pick)[0])
        except ValueError:
            skipped += 1
    lo, hi = (np.quantile(boots, [(1 - level) / 2, (1 + level) / 2]) if boots else (np.nan, np.nan))
    return {"i50": i50, "slope": slope, "ci_low": float(lo), "ci_high": float(hi), "boot_skipped": skipped,
            "separated": False}


# ------------------------------------------------------------- per-seed thresholds --
EQUIVALENCE_MARGIN = 5.0  # N s: "no controller moves the threshold by more than this" (TOST, push_thresholds)


@dataclasses.dataclass(frozen=True)
class ThresholdSearch:
    """A per-seed search for the impulse at which a trial stops surviving. Units: N s."""
    low: float = 20.0         # N s, the first bracket's lower end (a fall here: 0 N s is tried too)
    high: float = 160.0       # N s, the first bracket's upper end (a survivor here is censored: above)
    tolerance: float = 1.0    # N s, bisection stops once the bracket is this narrow

    def validated(self) -> "ThresholdSearch":
        if not (np.isfinite(self.low) and np.isfinite(self.high) and 0 < self.low < self.high <= 1000):
            raise ValueError(f"search bracket [{self.low!r}, {self.high!r}] N s must satisfy 0 < low < high <= 1000")
        if not (np.isfinite(self.tolerance) and 0 < self.tolerance < self.high - self.low):
            raise ValueError(f"tolerance {self.tolerance!r} N s must be in (0, high - low)")
        return self


def seed_threshold(survives, search: ThresholdSearch) -> dict:
    """The threshold of one seed by bisection, ``survives(impulse N s) -> bool`` one trial each:
    {low (survived), high (fell), threshold (their middle), censored (None, "above": survived
    ``search.high``, "below": fell at 0 N s), outcomes [[N s, survived], ...] in the order run}.
    Assumes survival falls with the impulse between the bracket's ends (each outcome is kept)."""
    outcomes = []

    def run(impulse):
        ok = bool(survives(float(impulse)))
        outcomes.append([float(impulse), ok])
        return ok

    lo, hi = float(search.low), float(search.high)
    if run(hi):
        return {"low": hi, "high": None, "threshold": None, "censored": "above", "outcomes": outcomes}
    if not run(lo):
        lo = 0.0
        if not run(lo):
            return {"low": None, "high": 0.0, "threshold": None, "censored": "below", "outcomes": outcomes}
    while hi - lo > search.tolerance:
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if run(mid) else (lo, mid)
    return {"low": lo, "high": hi, "threshold": (lo + hi) / 2, "censored": None, "outcomes": outcomes}


def threshold_value(entry: dict) -> float:
    """A seed's threshold for order statistics: its middle, +inf censored above, 0 censored below."""
    return {"above": np.inf, "below": 0.0}.get(entry["censored"], entry["threshold"])


def threshold_rows(per_seed: dict, controllers, margin: float = EQUIVALENCE_MARGIN) -> list[dict]:
    """Per controller: the 50 % survival impulse (the median of the per-seed thresholds, with its
    exact order-statistic 95 % CI, censored seeds included at their bound) and, against ``off``,
    the paired per-seed differences on the seeds whose both brackets closed: Hodges-Lehmann effect
    with its exact CI, signed-rank p and the TOST equivalence test at +-``margin`` N s.
    ``per_seed``: {controller: [seed_threshold entries, one per seed]}. Verdicts: "equivalent to off"
    (TOST passes), "differs from off, inside the margin" (TOST passes and the 95 % CI excludes 0),
    "differs from off" (the CI excludes 0, TOST fails), "inconclusive" (neither)."""
    rows = []
    for name in controllers:
        t = np.array([threshold_value(e) for e in per_seed[name]])
        try:
            med, lo, hi = A.median_ci(t)
        except ValueError:  # a quick look: too few seeds for the CI
            med, lo, hi = float(np.median(t)), None, None
        row = {"controller": name, "i50": med, "ci_low": lo, "ci_high": hi, "trials": len(t),
               "censored_above": int(np.isinf(t).sum()),
               "censored_below": sum(e["censored"] == "below" for e in per_seed[name])}
        if name != OFF and OFF in per_seed:
            closed = [(a["threshold"], b["threshold"]) for a, b in zip(per_seed[name], per_seed[OFF])
                      if a["censored"] is None and b["censored"] is None]
            d = np.array([a - b for a, b in closed])
            try:
                eq = A.equivalence_paired(d, margin)
            except ValueError as err:  # fewer closed pairs than the exact CIs need
                row.update(diff_n=len(d), verdict=f"too few seeds ({err})")
                rows.append(row)
                continue
            row.update({f"diff_{k}": v for k, v in eq.items()})
            shown = eq["p"] < 0.05  # the 95 % CI excludes 0
            row["verdict"] = ("differs from off, inside the margin" if eq["equivalent"] and shown else
                              "equivalent to off" if eq["equivalent"] else
                              "differs from off" if shown else "inconclusive")
        rows.append(row)
    return rows


def threshold_table(policy, controllers, direction: str, push: PushConfig, search: ThresholdSearch,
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
            per_seed[name].append(dict(seed_threshold(survives, search), seed=int(seed)))
            if bar is not None:
                bar.update()
    if bar is not None:
        bar.close()
    return {"per_seed": per_seed, "rows": threshold_rows(per_seed, controllers)}


@dataclasses.dataclass(frozen=True)
class PushCommand:
    """Everything ``python -m husls_lib.push`` takes (the CLI and its repeat line derive from it)."""
    scenario: str = CM.option("neutral", "the cell pushed", choices=list(S.SCENARIOS))
    policy: str | None = CM.option(None, "policy folder (None: the cell's shipped one)", path=True)
    direction: str = CM.option("y+", "world push direction", choices=list(DIRECTIONS))
    phase: str = CM.option("left", "contact phase at the push", choices=list(PHASES))
    impulses: tuple = CM.option((0.0, 30.0, 60.0, 90.0), "N s levels", type=float)
    duration: float = CM.option(0.2, "s the force acts")
    seeds: int = CM.option(20, "trials per level (seeds 0..N-1)", low=1, high=1000)
    trial_seconds: float = CM.option(6.0, "s per trial")
    out: str = CM.option(str(P.RUNS_DIR / "push"), "output folder (push_sweep.json; with --controllers "
                         "push_table.json)", path=True, always=True)
    controllers: tuple | None = CM.option(None, "compare these arm controllers (off and balancers.CONTROLLERS "
                                          "names) on the neutral cell, paired on the same seeds, instead of "
                                          "sweeping --scenario")
    directions: tuple | None = CM.option(None, "with --controllers: the push directions (default: --direction)",
                                         choices=list(DIRECTIONS))
    hardware_limits: bool = CM.option(False, "clip every actuator torque to its limit (Gen3 32 / 13 N m, H1's motors)")
    thresholds: bool = CM.option(False, "with --controllers: each seed's threshold impulse by bisection (push.ThresholdSearch) "
                                 "instead of the --impulses grid, into push_thresholds.json")
    search_low: float = CM.option(ThresholdSearch.low, "N s: --thresholds' first bracket, lower end")
    search_high: float = CM.option(ThresholdSearch.high, "N s: --thresholds' first bracket, upper end")
    tolerance: float = CM.option(ThresholdSearch.tolerance, "N s: --thresholds' bisection stops at this bracket width")
    trial_scheme: str = CM.option("distinct", "how a seed makes its start state (scenarios.TRIAL_SCHEMES): distinct, "
                                  "every trial new; draw, the tables made before 2026-12-23",
                                  choices=list(S.TRIAL_SCHEMES), always=True)
    figure: tuple | None = CM.option(None, "draw the push_recovery figure of these push_table.json files into "
                                     "--out (runs no trial; publish with `python -m husls_lib.ship figure "
                                     "OUT/push_recovery push_recovery`)", path=True)

    def push(self) -> PushConfig:
        return PushConfig(direction=self.direction, phase=self.phase, duration=self.duration).validated()

    def scenario_config(self) -> S.ScenarioConfig:
        return S.ScenarioConfig(duration=self.trial_seconds, seeds=tuple(range(self.seeds)),
                                hardware_limits=self.hardware_limits, trial_scheme=self.trial_scheme).validated()

    def search(self) -> ThresholdSearch:
        return ThresholdSearch(self.search_low, self.search_high, self.tolerance).validated()

    def policy_dir(self) -> Path:
        return Path(self.policy) if self.policy else P.POLICIES_DIR / S.get_scenario(self.scenario).policy

    def validated(self) -> "PushCommand":
        """``ValueError`` naming the bad value; nothing runs."""
        S.get_scenario(self.scenario)
        push = self.push()
        for imp in self.impulses:
            dataclasses.replace(push, impulse=imp).validated()
        if not self.impulses:
            raise ValueError("impulses: give at least one level")
        if int(self.seeds) != self.seeds or self.seeds < 1:
            raise ValueError(f"seeds {self.seeds} must be an integer >= 1")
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
            fit = max_recoverable_impulse(res["impulses"], res["survived"])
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
    print(format_push_table(res["rows"]))
    print("->", out / "push_table.json")
    return record


THRESHOLDS_FILE = "push_thresholds.json"


def _write_thresholds(cmd: PushCommand, policy, pol_dir, push: PushConfig, cfg: S.ScenarioConfig, out: Path,
                      t0: float) -> dict:
    """The ``--thresholds`` mode: :func:`threshold_table` per direction -> ``push_thresholds.json``."""
    record = {"directions": {}, "push": dataclasses.asdict(push), "search": dataclasses.asdict(cmd.search()),
              "controllers": list(cmd.controllers), "seeds": list(cfg.seeds), "trial_seconds": cfg.duration,
              "trial_scheme": cfg.trial_scheme, "hardware_limits": cfg.hardware_limits,
              "equivalence_margin_n_s": EQUIVALENCE_MARGIN, "policy": P.repo_relative(pol_dir),
              "command": cmd.command(), "git_revision": git_revision()}
    for direction in cmd.directions or (cmd.direction,):
        record["directions"][direction] = threshold_table(policy, cmd.controllers, direction, push, cmd.search(), cfg)
    record["wall_time_s"] = round(time.time() - t0, 1)
    W.write_json(out / THRESHOLDS_FILE, strict_json(record))
    print(threshold_markdown({out.name: json.loads((out / THRESHOLDS_FILE).read_text())}))  # as the docs show it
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
        again = strict_json(threshold_rows(per, controllers, record.get("equivalence_margin_n_s", EQUIVALENCE_MARGIN)))
        if again != table["rows"]:
            raise ValueError(f"push thresholds {d}: the rows do not recompute from the per-seed outcomes")


def threshold_markdown(records: dict) -> str:
    """The docs' table of push_thresholds.json ``records`` ({row name: record}): one line per row x
    direction x controller (I50 N s with its CI, censored seeds, the paired difference to off, p, TOST p
    and verdict), every number formatted here from the record."""
    def f(v):
        return "—" if v is None else f"{v:.1f}"  # None: an open end (more than half the seeds censored)

    def signed(v):
        return "—" if v is None else f"{v:+.1f}".replace("-", "−")

    lines = ["| push | controller | I50 (N s) [95 % CI] | censored below / above | vs off (N s) [95 % CI] | p | "
             "p TOST (±{:g} N s) | verdict |".format(EQUIVALENCE_MARGIN), "|---|---|---|---|---|---|---|---|"]
    for name, rec in records.items():
        for d, table in rec["directions"].items():
            label = d + (", hardware limits" if rec.get("hardware_limits") else "")
            for r in table["rows"]:
                vs = (f"{signed(r['diff_effect'])} [{signed(r['diff_low'])}, {signed(r['diff_high'])}] ({r['diff_n']} seeds)"
                      if "diff_effect" in r else "")
                p = f"{r['diff_p']:.2g}" if "diff_p" in r else ""
                pt = f"{r['diff_p_tost']:.2g}" if "diff_p_tost" in r else ""
                lines.append(f"| {label} | {r['controller']} | {f(r['i50'])} [{f(r['ci_low'])}, {f(r['ci_high'])}] | "
                             f"{r['censored_below']} / {r['censored_above']} | {vs} | {p} | {pt} | {r.get('verdict', '')} |")
    return "\n".join(lines)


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


def draw_figure(table_paths, out) -> dict:
    """The push_recovery figure (:func:`husls_lib.figures.push_recovery`) of ``push_table.json``
    files, one panel each, into ``out/push_recovery.png/.pdf``; of ``push_thresholds.json`` files,
    the push_thresholds figure (:func:`husls_lib.figures.push_thresholds`) into ``out/push_thresholds.*``."""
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
            thresholds[f"{'/'.join(rec['directions'])}{' limits' if rec.get('hardware_limits') else ''}"] = rec
            continue
        if "rows" not in rec:
            raise ValueError(f"{t} is not a push_table.json (no rows) or a push_thresholds.json (no directions)")
        limits = " limits" if rec.get("hardware_limits") else ""
        tables[f"{'/'.join(dict.fromkeys(r['direction'] for r in rec['rows']))}{limits}"] = rec
    if tables and thresholds:
        raise ValueError("figure: give push_table.json files or push_thresholds.json files, not both")
    out = P.check_output(out)
    if thresholds:
        paths = W.save_figure(F.push_thresholds(thresholds), out / "push_thresholds")
        plt.close("all")
        print("figure ->", ", ".join(map(str, paths)))
        return {"figure": paths, "tables": thresholds}
    paths = W.save_figure(F.push_recovery(tables), out / "push_recovery")
    plt.close("all")
    print("figure ->", ", ".join(map(str, paths)))
    return {"figure": paths, "tables": tables}


def push_rows(tables: dict) -> list[dict]:
    """One row per protocol row x controller: I50 (N s) with its CI and the paired difference to off."""
    keys = ("controller", "direction", "hardware_limits", "i50", "ci_low", "ci_high", "separated", "diff_n_s",
            "diff_ci_low", "diff_ci_high", "trials")
    return [dict({k: r.get(k) for k in keys}, protocol=name) for name, rec in tables.items() for r in rec["rows"]]


def format_push_table(rows: list[dict]) -> str:
    """The printed push table: one row per controller x direction."""
    def num(v):
        return "  n/a" if v is None else f"{v:5.1f}"

    lines = [f"{'controller':<12} {'dir':>3} {'limits':>6}  {'I50 N s [95% CI]':<24} {'vs off N s [95% CI]':<24} survived/level"]
    for r in rows:
        i50 = f"{num(r.get('i50'))} [{num(r.get('ci_low'))}, {num(r.get('ci_high'))}]"
        diff = (f"{num(r.get('diff_n_s'))} [{num(r.get('diff_ci_low'))}, {num(r.get('diff_ci_high'))}]"
                if "diff_n_s" in r else "")
        lines.append(f"{r['controller']:<12} {r['direction']:>3} {'on' if r['hardware_limits'] else 'off':>6}  "
                     f"{i50:<24} {diff:<24} {'/'.join(map(str, r['survived']))} of {r['trials']}")
    return "\n".join(lines)


if __name__ == "__main__":
    main()
