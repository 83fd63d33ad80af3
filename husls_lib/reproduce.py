"""One command for the study: scenarios -> metrics -> figures + results table.

    python -m husls_lib.reproduce [--seeds 30] [--duration 10] [--reuse]
                                  [--out runs/results] [--figures runs/figures]

Runs every cell of :data:`husls_lib.scenarios.SCENARIO_TABLE` (the unladen baseline and the
2 x 2 factorial pose x balancer) with the shipped policies in ``data/policies/``, writes one
``<scenario>.npz`` per cell into ``--out``, every results figure (PNG + PDF) and the results
table ``results.md`` / ``results.csv`` (with the sha256 of every input file) into ``--figures``.
Both default to ``runs/``; a complete full-size run is published into ``data/results`` and
``figures/`` with ``python -m husls_lib.ship results runs/results runs/figures``. ``--reuse``
skips the simulation where a file exists, and refuses one that is not that cell's or whose trial
settings differ from this run's (naming the file and the field).

The metrics are declared before the run (:data:`DECLARED_METRICS`); every test across cells
is on per-trial values: a paired Wilcoxon signed-rank test (cells share each seed's start
phase), Mann-Whitney U where the seeds differ.
"""
from __future__ import annotations

import csv
import dataclasses
import json
import os
import time
from pathlib import Path

import numpy as np

from husls_lib import constants as C
from husls_lib import commands as CM
from husls_lib import metrics as M
from husls_lib import paths as P
from husls_lib import writes as W
from husls_lib.fast import pick

RESULTS_DIR = P.RESULTS_DIR      # shipped
FIGURES_DIR = P.FIGURES_DIR      # shipped
DEFAULT_OUT = P.RUNS_DIR / "results"
DEFAULT_FIGURES = P.RUNS_DIR / "figures"

# The thesis's reported numbers (Results chapter), quoted exactly, by the thesis's scenario
# names. DTW is a sum over aligned samples: its absolute value depends on the sampling rate and
# duration, so compare the relative change.
THESIS = {
    "dtw": {"static": 123.71, "dynamic": 65.54},                      # CoM path vs baseline
    "grf_error": {"baseline": 8.37, "static": 5.59, "dynamic": 1.95},  # deg
}

# every figure of a full study (make_figures), PNG + PDF each: what `ship results` requires
FIGURE_NAMES = ("training_curves", "com_trajectories", "com_cos_distance_time", "stability_analysis",
                "grf_phase_plane", "sl_joint_angles", "torque_demand", "factorial", "mass_effect")

# metric -> (description with unit, the function giving its per-trial values)
DECLARED_METRICS: dict[str, str] = {
    "dtw": "DTW of the absolute 3-D CoM path to the same seed's baseline path (sum, m)",
    "dtw_detrended": "DTW of the linearly detrended CoM path to the detrended baseline path (sum, m)",
    "dtw_height_removed": "DTW of the CoM path to the baseline path after removing their mean height "
                          "offset (sum, m)",
    "com_height_offset": "mean CoM height minus the same seed's baseline trial's (m): the laden CoM sits higher",
    "lateral_drift": "lateral CoM drift over the trial, world y end minus start (m)",
    "gcsm": "median over the trial's gait cycles of the GCSM, Eq. (gcsm) (m)",
    "grf_error": "GRF phase-plane orientation error to 135 deg, contact samples of the trial (deg)",
    "grf_right_share": "right foot's share of the vertical load, contact samples (0.5: even)",
    "grf_variance_asymmetry": "(var F_R - var F_L) / (var F_R + var F_L) of the vertical GRFs, contact "
                              "samples (0: both feet vary alike); the orientation error tracks it",
}


# Trials per cell, chosen by power before the 30-trial run (2026-12-16) from the 10-trial pilot
# (the shipped study of that day, servos alike in every cell): the s.d. of the paired differences
# and the smallest effects of SMALLEST_EFFECTS give, for 80 % power at alpha / m (Bonferroni, the
# bound Holm's first step uses; m = 14 tests), DTW -47 %: 1 pair; GCSM 2 mm: 29; GRF 1 deg: 166
# (93 at alpha = 0.05) -- above the <= 10 min budget of `reproduce` on 2 cores, so the GRF claims
# are powered for their direction only. `results.md` recomputes the table from each run's data.
DESIGN_TRIALS = 30
POWER = 0.8
# Payload mass as a factor of the balancer contrast: the balanced and unbalanced neutral cells are
# also run at these SL masses (kg; the curriculum's range is 19-30 kg, the table's cells use 25)
MASS_LEVELS: tuple = (19.0, 30.0)
MASS_CELLS = ("neutral", "neutral_balanced")
MASS_METRICS = ("gcsm", "grf_error", "dtw")


def mass_file(cell: str, mass: float) -> str:
    """File name of ``cell`` run at SL mass ``mass`` kg (the table's own mass: ``<cell>.npz``)."""
    return f"{cell}_{mass:g}kg.npz"


def mass_effects(results: dict, mass_results: dict, dt: float = C.CONTROL_DT, level: float = 0.95) -> list[dict]:
    """The balancer's effect (neutral_balanced - neutral, Hodges-Lehmann [CI], Wilcoxon) on
    :data:`MASS_METRICS` per SL mass: the table's cells at their mass and ``mass_results``
    ({mass: {cell: result}}) at the others. DTW is against the same seed's baseline. Exploratory:
    outside the claims' Holm family."""
    base = results["baseline"]
    levels = {float(results["neutral"]["meta"]["sl_mass_kg"]): results, **mass_results}
    rows = []
    for mass in sorted(levels):
        cells = levels[mass]
        if not set(MASS_CELLS) <= set(cells):
            continue
        off, on = cells["neutral"], cells["neutral_balanced"]
        for metric in MASS_METRICS:
            a, b = _metric_pair(metric, on, off, base, dt)
            rows.append({"mass_kg": mass, "metric": metric, **compare(a, b, on.get("seeds"), off.get("seeds"), level)})
    return rows


def controller_file(controller: str) -> str:
    """File name of the balanced neutral cell run with arm controller ``controller``."""
    return f"neutral_balanced_{controller}.npz"


def _metric_pair(metric: str, on: dict, off: dict, base: dict, dt: float) -> tuple:
    """Per-trial values (on, off) of one of :data:`MASS_METRICS`; DTW against the same seed's baseline."""
    if metric == "gcsm":
        return M.scenario_gcsm_per_trial(on, dt), M.scenario_gcsm_per_trial(off, dt)
    if metric == "grf_error":
        return per_trial_grf_error(on), per_trial_grf_error(off)
    return M.scenario_dtw(on, base), M.scenario_dtw(off, base)


def controller_effects(results: dict, controller_results: dict, dt: float = C.CONTROL_DT,
                       level: float = 0.95) -> list[dict]:
    """Each arm controller's effect in unperturbed walking: its balanced neutral cell minus the
    balancer off (``neutral``), same seeds, Hodges-Lehmann [CI] and Wilcoxon, on :data:`MASS_METRICS`.
    ``controller_results``: {controller: result}; the table's own ``neutral_balanced`` is the
    thesis law. Exploratory: outside the claims' Holm family."""
    base, off = results["baseline"], results["neutral"]
    cells = {"thesis": results["neutral_balanced"], **controller_results} if "neutral_balanced" in results \
        else dict(controller_results)
    return [{"controller": name, "metric": metric,
             **compare(*_metric_pair(metric, on, off, base, dt), on.get("seeds"), off.get("seeds"), level)}
            for name, on in cells.items() for metric in MASS_METRICS]


@dataclasses.dataclass(frozen=True)
class ReproduceConfig:
    """Sizes of the reproduction run. Units: s."""

    seeds: int = DESIGN_TRIALS   # trials per scenario (seeds 0..seeds-1), chosen by power
    masses: tuple = MASS_LEVELS  # kg, payload masses besides the table's 25 kg at which the balancer
                                 # contrast (MASS_CELLS) is run too; () skips them
    duration: float = 10.0       # s per trial
    alpha: float = 0.05          # significance level of the tests
    workers: int = 1             # trial processes; any count gives the same numbers (each trial
                                 # depends on its seed alone, tests/test_scenarios.py)
    push: bool = False           # also the push-recovery comparison (push.PUSH_PROTOCOL)
    push_seeds: int = 20         # trials per impulse level there (>= 20: what `ship push` takes)
    push_seconds: float = 6.0    # s per push trial
    controllers: tuple = ()      # arm controllers (balancers.CONTROLLERS) run in the balanced neutral
                                 # cell besides the thesis law, each against the balancer off

    def validated(self) -> "ReproduceConfig":
        if int(self.seeds) != self.seeds or not 1 <= self.seeds <= 1000:
            raise ValueError(f"seeds {self.seeds!r} must be an integer in 1..1000")
        if not (np.isfinite(self.duration) and 0 < self.duration <= 3600):
            raise ValueError(f"duration {self.duration!r} s must be finite, in (0, 3600]")
        if not 0 < self.alpha < 1:
            raise ValueError(f"alpha {self.alpha!r} must be in (0, 1)")
        from husls_lib.balancers import CONTROLLERS

        for c in self.controllers:
            if c not in CONTROLLERS or c == "thesis":
                raise ValueError(f"controllers: {c!r}; allowed: {[k for k in CONTROLLERS if k != 'thesis']} "
                                 "(the thesis law is the table's own neutral_balanced)")
        if int(self.push_seeds) != self.push_seeds or not 1 <= self.push_seeds <= 1000:
            raise ValueError(f"push_seeds {self.push_seeds!r} must be an integer in 1..1000")
        if int(self.workers) != self.workers or not 1 <= self.workers <= 256:
            raise ValueError(f"workers {self.workers!r} must be an integer in 1..256")
        from husls_lib.constants import SL_MASS_MAX

        for m in self.masses:
            if not (isinstance(m, (int, float)) and np.isfinite(m) and 0 <= m <= SL_MASS_MAX):
                raise ValueError(f"masses: {m!r} kg must be in 0..{SL_MASS_MAX}")
        return self

    @property
    def full_size(self) -> bool:
        """True at the study's size (>= DESIGN_TRIALS trials of >= 10 s): what ``ship results`` takes."""
        return self.seeds >= DESIGN_TRIALS and self.duration >= 10.0


# --------------------------------------------------------------------- per trial --
def per_trial_grf_error(result: dict) -> np.ndarray:
    """GRF-PCA orientation error (deg) of each trial on its contact samples (NaN where a
    trial has too few)."""
    out = []
    for s in range(len(result["valid"])):
        try:
            out.append(M.scenario_grf_pca(result, s).orientation_error_deg)
        except ValueError:
            out.append(np.nan)
    return np.asarray(out)


def per_trial_metrics(results: dict, dt: float = C.CONTROL_DT) -> dict:
    """{metric: {cell: (trials,) values}} for :data:`DECLARED_METRICS` (DTW needs the baseline)."""
    if "baseline" not in results:
        raise ValueError(f"results lack the baseline scenario; have {sorted(results)}")
    base = results["baseline"]
    out = {k: {} for k in DECLARED_METRICS}
    for name, res in results.items():
        if name != "baseline":
            out["dtw"][name] = M.scenario_dtw(res, base)
            out["dtw_detrended"][name] = M.scenario_dtw_detrended(res, base)
            out["dtw_height_removed"][name] = M.scenario_dtw_height_removed(res, base)
            out["com_height_offset"][name] = M.scenario_height_offset(res, base)
        out["lateral_drift"][name] = M.scenario_lateral_drift(res)
        out["gcsm"][name] = M.scenario_gcsm_per_trial(res, dt)
        out["grf_error"][name] = per_trial_grf_error(res)
        out["grf_right_share"][name], out["grf_variance_asymmetry"][name] = M.scenario_grf_asymmetry(res)
    return out


def _summary(x) -> dict:
    x = np.asarray(x, float)
    if not np.isfinite(x).any():
        return {"n": 0, "median": np.nan, "ci_low": np.nan, "ci_high": np.nan}
    s = M.bootstrap_median_ci(x)
    return {"n": s.n, "median": s.median, "ci_low": s.ci_low, "ci_high": s.ci_high}


def cell_summaries(per_trial: dict) -> dict:
    """{metric: {cell: {n, median, ci_low, ci_high}}}: median of per-trial values, 95 %
    percentile-bootstrap CI."""
    return {m: {c: _summary(v) for c, v in cells.items()} for m, cells in per_trial.items()}


def compare(a, b, seeds_a=None, seeds_b=None, level: float = 0.95) -> dict:
    """Effect first, then the test, of per-trial values ``a`` against ``b``: paired (same seeds,
    i.e. start phases) the Hodges-Lehmann estimate of a - b with its exact signed-rank CI and the
    Wilcoxon signed-rank test; unpaired the difference of medians and Mann-Whitney U. Returns
    {test, n, median_a, median_b, median_diff, effect, effect_low, effect_high, p}."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    paired = (seeds_a is None or seeds_b is None or np.array_equal(seeds_a, seeds_b)) and a.shape == b.shape
    out = {"median_a": float(np.nanmedian(a)) if np.isfinite(a).any() else np.nan,
           "median_b": float(np.nanmedian(b)) if np.isfinite(b).any() else np.nan,
           "effect": np.nan, "effect_low": np.nan, "effect_high": np.nan}
    try:
        if paired:
            _, p, n = M.wilcoxon_paired(a, b)
            ok = np.isfinite(a) & np.isfinite(b)
            out.update(test="Wilcoxon (paired)", n=n, p=p, median_diff=float(np.median(a[ok] - b[ok])))
            try:
                est, lo, hi, _ = M.hodges_lehmann_paired(a, b, level)
                out.update(effect=est, effect_low=lo, effect_high=hi)
            except ValueError:  # too few pairs for a CI of this level
                pass
        else:
            fa, fb = a[np.isfinite(a)], b[np.isfinite(b)]
            _, p = M.mann_whitney(fa, fb)
            out.update(test="Mann-Whitney", n=min(len(fa), len(fb)), p=p,
                       median_diff=out["median_a"] - out["median_b"], effect=out["median_a"] - out["median_b"])
    except ValueError:
        out.update(test="too few trials", n=0, p=np.nan, median_diff=np.nan)
    return out


# ---------------------------------------------------------------- the thesis claims --
# claim -> (metric, cell expected lower, cell expected higher, the thesis's words)
CLAIMS: dict[str, tuple[str, str, str, str]] = {
    "dtw": ("dtw", "neutral_balanced", "static_reach",
            "dynamic balancing preserves the baseline CoM pattern better than the static payload "
            "(DTW 65.54 vs 123.71, -47 %)"),
    "gcsm": ("gcsm", "neutral_balanced", "static_reach",
             "dynamic balancing has the lowest GCSM (vs static payload)"),
    "gcsm_baseline": ("gcsm", "neutral_balanced", "baseline",
                      "dynamic balancing has the lowest GCSM (vs baseline)"),
    "grf_static": ("grf_error", "static_reach", "baseline",
                   "the static payload lowers the GRF orientation error (5.59 vs 8.37 deg)"),
    "grf_dynamic": ("grf_error", "neutral_balanced", "static_reach",
                    "dynamic balancing lowers it further (1.95 vs 5.59 deg)"),
}
# The smallest effect each claim needs (low - high, in the metric's unit), stated before the run:
# DTW the thesis's own -47 % of the higher cell's median; GCSM 2 mm; GRF orientation error 1 deg.
# A claim whose CI excludes it (and is not significant) is "not detected"; one whose CI holds both
# it and 0 is "inconclusive".
SMALLEST_EFFECTS: dict[str, tuple[str, float]] = {  # claim -> ("relative" | "absolute", value)
    "dtw": ("relative", -0.47), "gcsm": ("absolute", -0.002), "gcsm_baseline": ("absolute", -0.002),
    "grf_static": ("absolute", -1.0), "grf_dynamic": ("absolute", -1.0),
}
# the factorial's contrasts: name -> (cell a, cell b); a claim between the two thesis cells
# is split into the pose effect (balancer off) and the balancer effect (neutral pose)
CONTRASTS: dict[str, tuple[str, str]] = {
    "thesis: dynamic vs static": ("neutral_balanced", "static_reach"),
    "pose (balancer off): neutral vs reach": ("neutral", "static_reach"),
    "balancer at neutral: on vs off": ("neutral_balanced", "neutral"),
    "balancer at reach: on vs off": ("static_reach_balanced", "static_reach"),
}
# the 2 x 2 factorial's per-seed contrasts (cells: n = neutral, nb = neutral_balanced,
# r = static_reach, rb = static_reach_balanced), each tested against 0 (signed rank)
FACTORIAL: dict[str, dict[str, float]] = {
    "pose main effect (neutral - reach)": {"neutral": 0.5, "neutral_balanced": 0.5,
                                           "static_reach": -0.5, "static_reach_balanced": -0.5},
    "balancer main effect (on - off)": {"neutral_balanced": 0.5, "static_reach_balanced": 0.5,
                                        "neutral": -0.5, "static_reach": -0.5},
    "interaction (balancer at neutral - at reach)": {"neutral_balanced": 1.0, "neutral": -1.0,
                                                     "static_reach_balanced": -1.0, "static_reach": 1.0},
}
FACTORIAL_METRICS = ("dtw", "gcsm", "grf_error")  # the metrics of the claims between the thesis cells
VERDICTS = ("reproduced", "reproduced but explained by the pose", "reproduced but explained by the payload",
            "reproduced; neither factor alone is significant", "contradicted", "not detected", "inconclusive",
            "not run")


def trials_by_power(per_trial: dict, family: int, alpha: float = 0.05, power: float = POWER) -> list[dict]:
    """Per claim: the s.d. of its paired differences in this run, its smallest effect, and the
    pairs a paired test needs for ``power`` at ``alpha`` and at ``alpha / family``
    (:func:`husls_lib.metrics.paired_sample_size`), beside the pairs this run has."""
    out = []
    for claim, (metric, low, high, _) in CLAIMS.items():
        v = per_trial.get(metric, {})
        if low not in v or high not in v:
            continue
        d = np.asarray(v[low], float) - np.asarray(v[high], float)
        d = d[np.isfinite(d)]
        sd, eff = float(np.std(d, ddof=1)) if len(d) > 1 else np.nan, smallest_effect(claim, per_trial)
        need = [M.paired_sample_size(sd, eff, a, power) if np.isfinite(sd) else None for a in (alpha, alpha / family)]
        out.append({"claim": claim, "metric": metric, "sd_diff": sd, "smallest_effect": eff, "n": len(d),
                    "n_needed": need[0], "n_needed_family": need[1]})
    return out


def factorial_tests(per_trial: dict, level: float = 0.95) -> list[dict]:
    """The factorial's main effects and interaction per metric of :data:`FACTORIAL_METRICS`:
    the per-seed contrast (weights of :data:`FACTORIAL`) against 0, as :func:`compare`."""
    out = []
    for metric in FACTORIAL_METRICS:
        cells = per_trial.get(metric, {})
        for name, w in FACTORIAL.items():
            if not set(w) <= set(cells):
                continue
            x = sum(wt * np.asarray(cells[c], float) for c, wt in w.items())
            out.append({"metric": metric, "contrast": name, **compare(x, np.zeros_like(x), level=level)})
    return out


def smallest_effect(claim: str, per_trial: dict) -> float:
    """The claim's smallest effect (low - high) in the metric's unit (:data:`SMALLEST_EFFECTS`)."""
    kind, value = SMALLEST_EFFECTS[claim]
    if kind == "absolute":
        return value
    metric, _, high, _ = CLAIMS[claim]
    return value * float(np.nanmedian(per_trial[metric][high]))


def classify(effect: float, low: float, high: float, p_adjusted: float, smallest: float,
             alpha: float = 0.05) -> str:
    """A claim's verdict from its effect (low cell - high cell, the claim predicts < 0), the
    effect's CI, its multiplicity-adjusted p and the smallest effect the claim needs (< 0):
    significant and negative "reproduced"; significant and positive "contradicted"; otherwise
    "not detected" when the CI excludes the smallest effect (lies above it), else "inconclusive"
    (the CI holds both it and 0)."""
    if np.isfinite(p_adjusted) and p_adjusted < alpha and np.isfinite(effect) and effect != 0:
        return "reproduced" if effect < 0 else "contradicted"
    if np.isfinite(low) and low > smallest:
        return "not detected"
    return "inconclusive"


def qualify(word: str, claim: str, balancer, pose, payload, alpha: float = 0.05) -> tuple[str, dict]:
    """A :func:`classify` verdict refined as :func:`verdicts` says: a claim reproduced between the
    thesis cells is carried by the ``balancer`` main effect ("reproduced"), only the ``pose``
    ("explained by the pose") or neither; one against the baseline is "explained by the payload"
    when the unbalanced laden cell is as low (``payload``, static_reach - baseline). Each test is
    a dict with ``effect`` and ``p_holm`` (or None); returns (verdict, {name: test used})."""
    _, low, high, _ = CLAIMS[claim]
    sig = lambda t: t is not None and t["p_holm"] < alpha and t["effect"] < 0  # noqa: E731
    used = {}
    if word == "reproduced" and {low, high} == {"neutral_balanced", "static_reach"} and \
            balancer is not None and pose is not None:
        used = {"pose main effect": pose, "balancer main effect": balancer}
        word = ("reproduced" if sig(balancer) else "reproduced but explained by the pose" if sig(pose)
                else "reproduced; neither factor alone is significant")
    if word == "reproduced" and payload is not None:
        used["static_reach < baseline (payload alone)"] = payload
        if sig(payload):
            word = "reproduced but explained by the payload"
    return word, used


def verdicts(per_trial: dict, seeds: dict, alpha: float = 0.05, level: float = 0.95) -> tuple[list, list, int]:
    """(verdict per thesis claim, factorial tests, size of the test family). The claim tests and the factorial's main
    effects and interaction form one family, Holm-corrected (``p_holm``); each claim's verdict
    comes from :func:`classify`, refined for a reproduced claim between the two thesis cells by
    the factorial (the balancer main effect carries it: "reproduced"; only the pose: "explained
    by the pose"; neither: "neither factor alone") and, for a claim against the baseline, by the
    unbalanced laden cell (as low as well: "explained by the payload")."""
    mains = {}
    for claim, (metric, low, high, _) in CLAIMS.items():
        v = per_trial.get(metric, {})
        if low in v and high in v:
            mains[claim] = compare(v[low], v[high], seeds.get(low), seeds.get(high), level)
    payload = {}  # claims against the baseline: the static (unbalanced laden) cell against it
    for claim, (metric, low, high, _) in CLAIMS.items():
        v = per_trial.get(metric, {})
        if claim in mains and high == "baseline" and low != "static_reach" and "static_reach" in v:
            payload[claim] = compare(v["static_reach"], v["baseline"], seeds.get("static_reach"), seeds.get("baseline"), level)
    fact = factorial_tests(per_trial, level)
    family = [*mains.values(), *payload.values(), *fact]
    for t, p in zip(family, M.holm([t["p"] for t in family])):
        t["p_holm"] = float(p)
    out = []
    for claim, (metric, low, high, words) in CLAIMS.items():
        if claim not in mains:
            out.append({"claim": claim, "thesis": words, "verdict": "not run", "tests": {}})
            continue
        m = mains[claim]
        small = smallest_effect(claim, per_trial)
        word = classify(m["effect"], m["effect_low"], m["effect_high"], m["p_holm"], small, alpha)
        f = {t["contrast"]: t for t in fact if t["metric"] == metric}
        word, why = qualify(word, claim, f.get("balancer main effect (on - off)"),
                            f.get("pose main effect (neutral - reach)"), payload.get(claim), alpha)
        tests = {f"{low} < {high}": m, **why}
        out.append({"claim": claim, "thesis": words, "verdict": word, "tests": tests, "smallest_effect": small,
                    "effect": m["effect"], "effect_low": m["effect_low"], "effect_high": m["effect_high"],
                    "p": m["p"], "p_holm": m["p_holm"]})
    return out, fact, len(family)


def verdict(per_trial: dict, claim: str, seeds: dict, alpha: float = 0.05) -> dict:
    """The verdict on one thesis claim (:data:`CLAIMS`; the whole family's Holm correction
    applies, :func:`verdicts`)."""
    return next(v for v in verdicts(per_trial, seeds, alpha)[0] if v["claim"] == claim)


# ------------------------------------------------------------------------ tables --
def _set_differences(sets: dict, metric: str, weights: dict) -> dict:
    """Per policy set, the per-trial contrast sum_c w_c x_c (trials paired by seed; NaN trials
    dropped) of ``metric``; sets lacking a cell are left out."""
    out = {}
    for n, pt in sets.items():
        cells = pt.get(metric, {})
        if set(weights) <= set(cells):
            d = sum(w * np.asarray(cells[c], float) for c, w in weights.items())
            if np.isfinite(d).sum() >= 1:
                out[n] = d[np.isfinite(d)]
    return out


def _pooled_test(diffs: dict, level: float, n_boot: int) -> dict:
    """The hierarchical-bootstrap pooled effect of per-set differences, with the per-set effects,
    agreement and IQM (husls_lib.seed_stats)."""
    from husls_lib import seed_stats as SS

    boot = SS.hierarchical_bootstrap(list(diffs.values()), level=level, n_boot=n_boot)
    eff = SS.policy_effects(list(diffs.values()))
    return {**{k: boot[k] for k in ("effect", "p", "policies", "trials")}, "effect_low": boot["low"],
            "effect_high": boot["high"], "per_policy": dict(zip(diffs, eff.tolist())),
            "agree": SS.agreement(list(diffs.values()))["agree"], "iqm": SS.iqm(eff)}


def seed_level_claims(sets: dict, alpha: float = 0.05, level: float = 0.95, n_boot: int = 2000) -> list[dict]:
    """The thesis's claims over several trained policy sets (``sets``: name -> :func:`per_trial_metrics`
    of one study run, each on its own independently trained baseline + curriculum pair): per claim the
    pooled effect low - high (mean of the per-policy Hodges-Lehmann effects, trials paired by seed)
    with a hierarchical bootstrap CI and p (husls_lib.seed_stats), each policy set's effect, how many
    agree with the pooled sign, the IQM of the per-policy effects and P(improvement): the probability
    that a random policy set's low cell beats (is below) a random set's high cell, from the per-set
    medians. The verdict logic is :func:`verdicts`' on pooled tests: the claims, the payload contrasts
    (static_reach - baseline) and the factorial's contrasts form one Holm family; :func:`classify`
    gives the verdict, refined by :func:`qualify` with the pooled balancer / pose main effects and
    the pooled payload contrast, each kept in the row's ``tests``."""
    from husls_lib import seed_stats as SS

    tests, rows = {}, []
    for claim, (metric, low, high, _) in CLAIMS.items():
        d = _set_differences(sets, metric, {low: 1.0, high: -1.0})
        if d:
            tests[("claim", claim)] = _pooled_test(d, level, n_boot)
            if high == "baseline" and low != "static_reach":
                pay = _set_differences(sets, metric, {"static_reach": 1.0, "baseline": -1.0})
                if pay:
                    tests[("payload", claim)] = _pooled_test(pay, level, n_boot)
    for metric in dict.fromkeys(CLAIMS[c][0] for c in CLAIMS if CLAIMS[c][0] in FACTORIAL_METRICS):
        for name, w in FACTORIAL.items():
            d = _set_differences(sets, metric, w)
            if d:
                tests[("factorial", metric, name)] = _pooled_test(d, level, n_boot)
    for t, p in zip(tests.values(), M.holm([t["p"] for t in tests.values()])):
        t["p_holm"] = float(p)
    for claim, (metric, low, high, words) in CLAIMS.items():
        m = tests.get(("claim", claim))
        if m is None:
            rows.append({"claim": claim, "thesis": words, "verdict": "not run", "policies": 0})
            continue
        pooled_cells = {}  # smallest_effect reads the cells' medians (pooled over sets)
        for pt in sets.values():
            for c, v in pt.get(metric, {}).items():
                pooled_cells.setdefault(c, []).extend(np.asarray(v, float).tolist())
        small = smallest_effect(claim, {metric: pooled_cells})
        word = classify(m["effect"], m["effect_low"], m["effect_high"], m["p_holm"], small, alpha)
        word, extra = qualify(word, claim, tests.get(("factorial", metric, "balancer main effect (on - off)")),
                              tests.get(("factorial", metric, "pose main effect (neutral - reach)")),
                              tests.get(("payload", claim)), alpha)
        have = [n for n in sets if n in m["per_policy"]]
        med = {k: np.array([np.nanmedian(sets[n][metric][k]) for n in have]) for k in (low, high)}
        rows.append({"claim": claim, "thesis": words, "metric": metric, "contrast": f"{low} - {high}", **m,
                     "p_improvement": SS.probability_of_improvement(-med[low], -med[high]),
                     "smallest_effect": small, "verdict": word, "tests": extra})
    return rows


def format_seed_level(rows: list[dict]) -> str:
    """:func:`seed_level_claims` as Markdown."""
    L = ["## The thesis's claims over independently trained policies", "",
         "Pooled effect: the mean over policy sets of each set's Hodges-Lehmann effect (low - high, trials",
         "paired by seed), with a hierarchical bootstrap 95 % CI (policies, then trials) and p, Holm over the",
         "claims, payload and factorial tests together; the study's verdict logic on the pooled tests (a",
         "reproduced claim carried by the pose or the payload alone says so); agreement: policy sets whose",
         "effect has the pooled sign; P(improvement): a random set's low cell below a random set's high cell",
         "(per-set medians).", "",
         "| claim (thesis) | verdict | pooled effect [95 % CI] | p (Holm) | per policy set | agree | IQM | P(improvement) |",
         "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        if not r.get("policies"):
            L.append(f"| {r['thesis']} | not run | | | | | | |")
            continue
        per = ", ".join(f"{n}: {_num(v)}" for n, v in r["per_policy"].items())
        L.append(f"| {r['thesis']} | **{r['verdict']}** | {_effect(r)} | {_num(r['p_holm'])} | {per} | "
                 f"{r['agree']} of {r['policies']} | {_num(r['iqm'])} | {_num(r['p_improvement'])} |")
    qual = [(r, name, t) for r in rows for name, t in (r.get("tests") or {}).items()]
    if qual:
        L += ["", "The tests behind the qualified verdicts (pooled the same way, the same Holm family):", "",
              "| claim | test | pooled effect [95 % CI] | p (Holm) | per policy set | agree |", "|---|---|---|---|---|---|"]
        for r, name, t in qual:
            per = ", ".join(f"{n}: {_num(v)}" for n, v in t["per_policy"].items())
            L.append(f"| {r['claim']} | {name} | {_effect(t)} | {_num(t['p_holm'])} | {per} | "
                     f"{t['agree']} of {t['policies']} |")
    return "\n".join(L) + "\n"


def reproduce_policy_sets(cfg: ReproduceConfig, sets: dict, results_dir=DEFAULT_OUT, figures_dir=DEFAULT_FIGURES,
                          reuse: bool = False, progress: bool = True) -> dict:
    """The study on each policy set (``sets``: name -> a folder holding ``baseline/`` and
    ``curriculum/``, one independently trained pair), into ``<results_dir>/<name>`` and
    ``<figures_dir>/<name>``, then :func:`seed_level_claims` over the sets into
    ``<figures_dir>/seed_level.md``. Returns {"sets": {name: reproduce's output}, "claims": rows}."""
    if not sets:
        raise ValueError("give at least one policy set")
    for name, folder in sets.items():
        for v in ("baseline", "curriculum"):
            if not (Path(folder) / v / "run.json").is_file():
                raise FileNotFoundError(f"policy set {name!r}: {Path(folder) / v} has no run.json")
    runs = {n: reproduce(cfg, Path(results_dir) / n, Path(figures_dir) / n, policies_dir=folder, reuse=reuse,
                         progress=progress) for n, folder in sets.items()}
    per = {n: per_trial_metrics(r["results"]) for n, r in runs.items()}
    claims = seed_level_claims(per, alpha=cfg.alpha)
    figures_dir = P.check_output(figures_dir, flag="--figures")
    W.write_text(figures_dir / "seed_level.md", format_seed_level(claims))
    W.write_json(figures_dir / SEED_LEVEL_JSON, seed_level_record(cfg, sets, runs, per, claims))
    return {"sets": runs, "claims": claims}


SEED_LEVEL_JSON = "seed_level.json"  # reproduce --policy-sets: what seed_level.md is computed from


def seed_level_record(cfg: ReproduceConfig, sets: dict, runs: dict, per: dict, claims: list) -> dict:
    """What ``seed_level.md`` is computed from, as strict JSON: per policy set its two policies
    (path, checkpoint sha256), the digests of its result files and its per-trial metrics
    ({metric: {cell: [value per trial]}}, None for NaN); the claims; the trial settings.
    :func:`claims_from_record` recomputes the claims from it."""
    from husls_lib import policy_files as PF
    from husls_lib.provenance import git_revision, strict_json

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
    return seed_level_claims(per, alpha=record["alpha"])


def _num(x) -> str:
    return "" if x is None or (isinstance(x, float) and not np.isfinite(x)) else f"{x:.4g}"


def _md_section(title: str, intro: list, columns: list, rows: list) -> list:
    """Markdown lines of one results section: a heading, intro lines, a table."""
    head = ["", f"## {title}", ""] + (intro + [""] if intro else [])
    return head + ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)] + [
        "| " + " | ".join(str(x) for x in r) + " |" for r in rows]


def _effect(c: dict) -> str:
    """``estimate [low, high]`` of a test's effect (empty where there is none)."""
    if not np.isfinite(c.get("effect", np.nan)):
        return ""
    ci = f" [{_num(c['effect_low'])}, {_num(c['effect_high'])}]" if np.isfinite(c.get("effect_low", np.nan)) else ""
    return _num(c["effect"]) + ci


def results_tables(results: dict, dt: float = C.CONTROL_DT, alpha: float = 0.05) -> dict:
    """Everything the results table shows: per-cell summaries, contrasts, verdicts, pooled GRF
    fits with their dropped flight samples, falls."""
    from husls_lib.scenarios import SCENARIO_TABLE

    per = per_trial_metrics(results, dt)
    seeds = {c: np.asarray(r.get("seeds", np.arange(len(r["valid"])))) for c, r in results.items()}
    contrasts = []
    for metric, cells in per.items():
        for name, (a, b) in CONTRASTS.items():
            if a in cells and b in cells:
                contrasts.append({"metric": metric, "contrast": name, "a": a, "b": b,
                                  **compare(cells[a], cells[b], seeds[a], seeds[b])})
    pooled = {}
    for c, r in results.items():
        pca, dropped = M.scenario_grf_pca_dropped(r)
        total = int(sum(M.valid_slice(r, s).sum() for s in range(len(r["valid"]))))
        pooled[c] = {"orientation_error_deg": pca.orientation_error_deg, "eigen_ratio": pca.eigen_ratio,
                     "dropped": dropped, "samples": total}
    thesis_name = {c: SCENARIO_TABLE[c].thesis for c in results if c in SCENARIO_TABLE}
    claims, fact, family = verdicts(per, seeds, alpha)
    return {"summaries": cell_summaries(per), "per_trial": per, "contrasts": contrasts,
            "verdicts": claims, "factorial": fact, "power": trials_by_power(per, max(family, 1), alpha),
            "family_size": family, "pooled_grf": pooled,
            "falls": {c: (int(np.sum(r["fell"])), len(r["fell"])) for c, r in results.items()},
            "thesis_name": thesis_name}


def results_rows(tables: dict) -> list[dict]:
    """Flat rows (metric, scenario, thesis name, median [CI], n, thesis value) for the CSV."""
    rows = []
    for metric, cells in tables["summaries"].items():
        for c, s in cells.items():
            tn = tables["thesis_name"].get(c)
            rows.append({"metric": metric, "scenario": c, "thesis_name": tn or "", **s,
                         "thesis": THESIS.get(metric, {}).get(tn, np.nan) if tn else np.nan})
    return rows


def format_markdown(tables: dict, note: str = "") -> str:
    """The results as Markdown: declared metrics, per-cell values, contrasts, verdicts."""
    L = ["## Declared metrics (per trial; fixed before the run)", ""]
    L += [f"* `{k}`: {v}" for k, v in DECLARED_METRICS.items()]
    L += ["", "## Per scenario cell: median of per-trial values [95 % bootstrap CI]", "",
          "| metric | scenario (thesis name) | ours: median [95 % CI] | n | thesis |", "|---|---|---|---|---|"]
    for r in results_rows(tables):
        ci = f" [{_num(r['ci_low'])}, {_num(r['ci_high'])}]" if np.isfinite(r["ci_low"]) else ""
        thesis = "" if not np.isfinite(r["thesis"]) else f"{r['thesis']:g}"
        tn = f" ({r['thesis_name']})" if r["thesis_name"] else ""
        L.append(f"| {r['metric']} | {r['scenario']}{tn} | {_num(r['median'])}{ci} | {r['n']} | {thesis} |")
    L += ["", "## Contrasts (a vs b, per-trial values): effect first", "",
          "Effect: Hodges-Lehmann estimate of a - b (paired by seed) with its exact 95 % signed-rank CI;",
          "then the Wilcoxon signed-rank test (p uncorrected; the claims' family is Holm-corrected below).", "",
          "| metric | contrast | effect a - b [95 % CI] | test | n | median a | median b | p |",
          "|---|---|---|---|---|---|---|---|"]
    for c in tables["contrasts"]:
        L.append(f"| {c['metric']} | {c['contrast']} | {_effect(c)} | {c['test']} | {c['n']} | "
                 f"{_num(c['median_a'])} | {_num(c['median_b'])} | {_num(c['p'])} |")
    if tables.get("factorial"):
        L += _md_section("The 2 x 2 factorial: main effects and interaction (per-seed contrasts vs 0)", [],
                         ["metric", "contrast", "effect [95 % CI]", "n", "p", "p (Holm)"],
                         [[c["metric"], c["contrast"], _effect(c), c["n"], _num(c["p"]), _num(c["p_holm"])]
                          for c in tables["factorial"]])
    L += ["", "## The thesis's claims", "",
          "Verdicts (computed from the effects and the Holm-corrected tests of one family: the claims, the",
          "payload-alone test and the factorial's main effects and interaction): reproduced (significant,",
          "the thesis's direction; \"explained by\" the factor that carries it); contradicted (significant,",
          "the opposite direction); not detected (the CI excludes the smallest effect the claim needs);",
          "inconclusive (the CI holds both that effect and 0). Smallest effects, stated before the run:",
          "DTW -47 % of the higher cell, GCSM 2 mm, GRF orientation error 1 deg.", "",
          "| claim (thesis) | verdict | effect low - high [95 % CI] | smallest effect | p | p (Holm) | tests (p) |",
          "|---|---|---|---|---|---|---|"]
    for v in tables["verdicts"]:
        tests = "; ".join(f"{k}: {t['test']}, p={_num(t['p'])}" for k, t in v["tests"].items())
        L.append(f"| {v['thesis']} | **{v['verdict']}** | {_effect(v)} | {_num(v.get('smallest_effect'))} | "
                 f"{_num(v.get('p'))} | {_num(v.get('p_holm'))} | {tests} |")
    if tables.get("mass"):
        L += _md_section("Payload mass as a factor: the balancer's effect (on - off, neutral pose) per SL mass",
                         ["Exploratory (outside the claims' family): Hodges-Lehmann effect [95 % CI], paired Wilcoxon."],
                         ["SL mass (kg)", "metric", "effect on - off [95 % CI]", "n", "median on", "median off", "p"],
                         [[f"{r['mass_kg']:g}", r["metric"], _effect(r), r["n"], _num(r["median_a"]),
                           _num(r["median_b"]), _num(r["p"])] for r in tables["mass"]])
    if tables.get("controllers"):
        L += _md_section("Each arm controller in unperturbed walking: its balanced neutral cell minus the balancer off",
                         ["Exploratory (outside the claims' family): Hodges-Lehmann effect [95 % CI], paired Wilcoxon;",
                          "`thesis` is the table's own neutral_balanced (reproduce --controllers adds the others)."],
                         ["controller", "metric", "effect on - off [95 % CI]", "n", "median on", "median off", "p"],
                         [[r["controller"], r["metric"], _effect(r), r["n"], _num(r["median_a"]),
                           _num(r["median_b"]), _num(r["p"])] for r in tables["controllers"]])
    if tables.get("power"):
        L += _md_section(f"Trials by power (80 %; from this run's spread; family of {tables['family_size']} tests)", [],
                         ["claim", "metric", "s.d. of paired differences", "smallest effect",
                          "pairs needed (alpha 0.05)", "pairs needed (alpha / family)", "pairs here"],
                         [[r["claim"], r["metric"], _num(r["sd_diff"]), _num(r["smallest_effect"]), r["n_needed"],
                           r["n_needed_family"], r["n"]] for r in tables["power"]])
    if tables.get("push"):
        L += _md_section("Push recovery: maximum recoverable impulse I50 per arm controller (reproduce --push)",
                         ["Pelvis impulse 0.2 s at the first left single support after 3 s; I50: the logistic 50 %",
                          "point with its bootstrap 95 % CI (\"jump\": all to none between two levels, the midpoint);",
                          "difference to off paired on the same seeds and phases."],
                         ["row", "controller", "I50 (N s) [95 % CI]", "vs off (N s) [95 % CI]", "trials per level"],
                         [[r["protocol"], r["controller"],
                           f"{_num(r['i50'])} [{_num(r['ci_low'])}, {_num(r['ci_high'])}]"
                           + (" jump" if r["separated"] else ""),
                           "—" if r["diff_n_s"] is None else
                           f"{_num(r['diff_n_s'])} [{_num(r['diff_ci_low'])}, {_num(r['diff_ci_high'])}]",
                           r["trials"]] for r in tables["push"]])
    L += ["", "## Pooled GRF phase-plane fits and falls", "",
          "| scenario | orientation error (deg) | variance ratio | flight samples dropped | trials fell |",
          "|---|---|---|---|---|"]
    for c, g in tables["pooled_grf"].items():
        f, n = tables["falls"][c]
        L.append(f"| {c} | {_num(g['orientation_error_deg'])} | {_num(g['eigen_ratio'])} | "
                 f"{g['dropped']} of {g['samples']} | {f} of {n} |")
    if tables.get("inputs"):
        L += ["", "## Input files (sha256)", ""]
        L += [f"* `{name}` sha256 `{digest}`" for name, digest in sorted(tables["inputs"].items())]
    return "\n".join(L) + ("\n\n" + note if note else "") + "\n"


def input_digests(paths) -> dict:
    """File name -> sha256 of each result file (recorded in ``results.md``)."""
    import hashlib

    return {Path(p).name: hashlib.sha256(Path(p).read_bytes()).hexdigest() for p in paths}


def recorded_digests(md_path) -> dict:
    """The input digests a ``results.md`` records ({} if it records none)."""
    import re

    md_path = Path(md_path)
    if not md_path.is_file():
        raise FileNotFoundError(f"{md_path} does not exist")
    return dict(re.findall(r"^\* `([^`]+\.npz)` sha256 `([0-9a-f]{64})`$", md_path.read_text(), re.M))


def write_table(tables: dict, out_dir, note: str = "") -> tuple[Path, Path]:
    """Write ``results.md`` and ``results.csv`` into ``out_dir`` (atomically)."""
    out_dir = Path(out_dir)
    md = W.write_text(out_dir / "results.md", format_markdown(tables, note))
    rows = results_rows(tables)
    path = out_dir / "results.csv"
    with W.atomic_path(path) as tmp, tmp.open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)
    return md, path


def torque_limits(variant: str = "sl") -> dict:
    """Actuator name -> real motor torque limit (N m), from the model's force ranges."""
    from husls_lib.robot import build_robot

    m = build_robot(variant).model
    return {m.actuator(i).name: float(m.actuator_forcerange[i, 1]) for i in range(m.nu)}


def make_figures(results: dict, out_dir, policies_dir=None, tables: dict | None = None) -> list[Path]:
    """Every results figure from ``results`` and the shipped training logs, saved under
    ``out_dir`` (PNG + PDF); returns the PNG paths."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from husls_lib import figures as F
    from husls_lib.policy_files import read_log

    out_dir = Path(out_dir)
    policies_dir = Path(policies_dir or P.POLICIES_DIR)
    made = []

    def keep(fig, name):
        F.save(fig, out_dir / name)
        plt.close(fig)
        made.append(out_dir / f"{name}.png")

    logs, bounds = {}, []
    for name in ("baseline", "curriculum"):
        if (policies_dir / name / "log.csv").is_file():
            logs[name] = read_log(policies_dir / name)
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
    tables = tables or results_tables(results)
    keep(F.factorial(tables["summaries"], ["dtw", "dtw_detrended", "gcsm", "grf_error"]), "factorial")
    if tables.get("mass"):
        keep(F.mass_effect(tables["mass"]), "mass_effect")
    return made


# ------------------------------------------------------------------------- the run --
def trial_settings(result_meta: dict) -> dict:
    """The settings that must agree for results to be combined (from a file's metadata)."""
    out = {k: result_meta.get(k) for k in ("duration_s", "seeds", "sl_mass_kg", "accurate_contacts", "balancer",
                                           "servo_gains")}
    return dict(out, controller=(result_meta.get("controller") or {}).get("name", "thesis") if out["balancer"] else None)


def expected_settings(name: str, scfg) -> dict:
    """:func:`trial_settings` that a run of scenario ``name`` with ``scfg`` would write."""
    from husls_lib import scenarios as S

    sc = S.get_scenario(name)
    return {"duration_s": scfg.duration, "seeds": list(scfg.seeds), "sl_mass_kg": scfg.mass_of(sc),
            "accurate_contacts": scfg.accurate_contacts,
            "balancer": dataclasses.asdict(scfg.balance) if sc.balancer else None,
            "servo_gains": scfg.servo_gains if sc.variant == "sl" else None,
            "controller": scfg.controller.name if sc.balancer else None}


def settings_difference(want: dict, have: dict) -> list[str]:
    """The settings fields that differ (the balancer's saved kp/kd are extra, not compared)."""
    def strip(x):
        x = dict(x)
        if isinstance(x.get("balancer"), dict):
            x["balancer"] = {k: v for k, v in x["balancer"].items() if k not in ("kp", "kd")}
        return json.loads(json.dumps(x))
    a, b = strip(want), strip(have)
    return [k for k in a if a[k] != b.get(k)]


def _cell_result(name, path, stage, scfg, reuse, policies_dir, policies, progress, command, workers: int = 1) -> dict:
    """One cell's results: ``path`` reused (``reuse``, settings checked) or run and written to ``stage``."""
    from husls_lib import scenarios as S
    from husls_lib.policy_files import has_policy, load_any

    if reuse and path.is_file():
        try:
            res = S.load_results(path, cell=name)  # that cell's, arrays agreeing with its metadata
        except ValueError as err:
            raise ValueError(f"--reuse: {err}") from None
        want, have = expected_settings(name, scfg), trial_settings(res["meta"])
        diff = settings_difference(want, have)
        if diff:
            raise ValueError(f"--reuse: {path} has " + ", ".join(f"{k}={have.get(k)!r}" for k in diff)
                             + ", this run needs " + ", ".join(f"{k}={want[k]!r}" for k in diff)
                             + "; rerun without --reuse or match --seeds/--duration")
        return res
    pol = policies_dir / S.get_scenario(name).policy
    if not (pol / "run.json").is_file() or not has_policy(pol):
        raise FileNotFoundError(f"policy {pol} not found: train it with `python -m husls_lib.train "
                                f"--variant {S.get_scenario(name).variant} --out {pol}`")
    t0 = time.time()
    if workers > 1:  # each worker process loads the policy folder itself
        res = S.run_scenario(name, pol, scfg, progress=progress, workers=workers)
    else:
        policies.setdefault(pol, load_any(pol))
        res = S.run_scenario(name, policies[pol], scfg, progress=progress)
    S.save_results(res, stage / path.name, policy=P.repo_relative(pol), wall_time_s=round(time.time() - t0, 1),
                   command=command)
    return S.load_results(stage / path.name)


def reproduce(cfg: ReproduceConfig = ReproduceConfig(), results_dir=DEFAULT_OUT, figures_dir=DEFAULT_FIGURES,
              policies_dir=None, reuse: bool = False, progress: bool = True, scenarios=None) -> dict:
    """Scenarios (or ``reuse`` saved ones) -> figures + table; returns {"tables", "figures",
    "results"}. Never into a shipped folder (publish with ``python -m husls_lib.ship results``);
    each folder is locked while written, and its files are replaced only when all are made."""
    from husls_lib import scenarios as S

    cfg = cfg.validated()
    names = list(scenarios or S.SCENARIOS)
    for n in names:
        S.get_scenario(n)
    results_dir = P.check_output(results_dir, flag="--out")
    figures_dir = P.check_output(figures_dir, flag="--figures")
    policies_dir = Path(policies_dir or P.POLICIES_DIR)
    import contextlib

    with contextlib.ExitStack() as locks:
        for folder in dict.fromkeys([results_dir.resolve(), figures_dir.resolve()]):  # one lock per folder
            locks.enter_context(W.folder_lock(folder))
        return _reproduce(cfg, names, results_dir, figures_dir, policies_dir, reuse, progress)


def _reproduce(cfg: ReproduceConfig, names, results_dir: Path, figures_dir: Path, policies_dir: Path,
               reuse: bool, progress: bool) -> dict:
    """:func:`reproduce` once both folders are locked."""
    from husls_lib import scenarios as S

    scfg = S.ScenarioConfig(duration=cfg.duration, seeds=tuple(range(cfg.seeds)))
    # the line each result file records (the worker count changes no number, so it is left out)
    command = ReproduceCommand(seeds=cfg.seeds, duration=cfg.duration, masses=tuple(cfg.masses),
                               out=str(results_dir), workers=ReproduceCommand.workers).command()
    results, policies, mass_results = {}, {}, {}
    masses = [m for m in cfg.masses if set(MASS_CELLS) <= set(names) and "baseline" in names]
    controllers = list(cfg.controllers) if {"baseline", "neutral"} <= set(names) else []
    files = ([f"{n}.npz" for n in names] + [mass_file(c, m) for m in masses for c in MASS_CELLS]
             + [controller_file(c) for c in controllers])
    controller_results = {}
    with P.staged_writes(results_dir) as stage:  # result files replaced only once every cell has run
        for name in names:
            results[name] = _cell_result(name, results_dir / f"{name}.npz", stage, scfg, reuse, policies_dir,
                                         policies, progress, command,
                                         cfg.workers)
        for m in masses:
            for c in MASS_CELLS:
                mass_results.setdefault(float(m), {})[c] = _cell_result(
                    c, results_dir / mass_file(c, m), stage, dataclasses.replace(scfg, sl_mass=float(m)), reuse,
                    policies_dir, policies, progress, command,
                    cfg.workers)
        for c in controllers:
            from husls_lib.balancers import ArmControlConfig

            controller_results[c] = _cell_result(
                "neutral_balanced", results_dir / controller_file(c), stage,
                dataclasses.replace(scfg, controller=ArmControlConfig(c)), reuse, policies_dir, policies, progress,
                command, cfg.workers)
    tables = results_tables(results, alpha=cfg.alpha)
    if controller_results:
        tables["controllers"] = controller_effects(results, controller_results)
    if mass_results:
        tables["mass"] = mass_effects(results, mass_results)
    tables["inputs"] = input_digests(results_dir / f for f in files)
    push_tables = run_push(cfg, results_dir / "push", policies_dir, reuse) if cfg.push else {}
    if push_tables:
        from husls_lib.push import push_rows  # (the push module imports the scenario runner)
        tables["push"] = push_rows(push_tables)
    made_by = sorted({(r["meta"].get("command", "?"), r["meta"]["duration_s"], len(r["meta"]["seeds"]),
                       r["meta"].get("policy", "?")) for r in results.values()})
    note = ("Made from these result files (their own metadata): "
            + "; ".join(f"`{c}` ({n} trials of {d:g} s, policy `{p}`)" for c, d, n, p in made_by)
            + ". DTW sums depend on sampling rate (here 50 Hz) and duration, so compare relative "
            "changes. Trials that fell enter every metric with their recorded (pre-fall) part.")
    with P.staged_writes(figures_dir) as stage:  # table and figures replaced together at the end
        write_table(tables, stage, note)
        figs = [figures_dir / p.name for p in make_figures(results, stage, policies_dir, tables)]
        if push_tables:
            import matplotlib.pyplot as plt

            from husls_lib import figures as F
            plt.close(F.push_recovery(push_tables, stage / "push_recovery"))
            figs.append(figures_dir / "push_recovery.png")
    return {"tables": tables, "figures": figs, "results": results}


def run_push(cfg: ReproduceConfig, out: Path, policies_dir: Path, reuse: bool) -> dict:
    """The push comparison (:data:`husls_lib.push.PUSH_PROTOCOL`) into ``out/<row>/push_table.json``;
    with ``reuse`` a row whose file records the same command is read instead of run."""
    from husls_lib import push as PU  # (imports the scenario runner)

    tables = {}
    for name, cmd in PU.protocol_commands(out, cfg.push_seeds, cfg.push_seconds, policies_dir / "curriculum").items():
        path = Path(cmd.out) / "push_table.json"
        if reuse and path.is_file() and json.loads(path.read_text()).get("command") == cmd.command():
            tables[name] = json.loads(path.read_text())
            continue
        print(f"push row {name}: {cmd.command()}", flush=True)
        tables[name] = PU.run_command(cmd)
    return tables


@dataclasses.dataclass(frozen=True)
class ReproduceCommand:
    """Everything ``python -m husls_lib.reproduce`` takes (the CLI and the repeat line derive from it)."""

    seeds: int = CM.option(pick(DESIGN_TRIALS, 2), "trials per scenario (the design's, chosen by power: "
                           "DESIGN_TRIALS)")
    duration: float = CM.option(pick(10.0, 4.0), "s per trial")
    reuse: bool = CM.option(False, "reuse <out>/<scenario>.npz where present (refused if its settings differ)")
    out: str = CM.option(str(DEFAULT_OUT), "folder for the .npz results", path=True, always=True)
    figures: str = CM.option(str(DEFAULT_FIGURES), "folder for figures and results.md (publish a full study "
                             "into data/results and figures/ with `python -m husls_lib.ship results OUT "
                             "FIGURES`)", path=True)
    scenarios: tuple | None = CM.option(None, "subset of the scenario cells (None: all)")
    masses: tuple = CM.option(MASS_LEVELS, "kg: SL masses at which the balancer contrast runs too (none: skip)",
                              type=float, nargs="*")
    workers: int = CM.option(os.cpu_count() or 1, "trial processes (the numbers are the same for any count)")
    push: bool = CM.option(False, "also the push-recovery comparison (push.PUSH_PROTOCOL: off / thesis / momentum "
                           "/ qp x push +y, -y, +y with torque limits; ~25 min on 2 cores) into <out>/push and "
                           "the push_recovery figure")
    push_seeds: int = CM.option(pick(20, 2), "trials per impulse level of the push comparison")
    policy_sets: tuple | None = CM.option(None, "instead of data/policies: run the study on each of these folders "
                                          "(each holds baseline/ and curriculum/, an independently trained pair) "
                                          "and write the claims over them (seed_level.md)", path=True)
    controllers: tuple = CM.option((), "arm controllers run in the balanced neutral cell besides the thesis law "
                                   "(e.g. momentum qp trim), each against the balancer off", nargs="*")

    def config(self) -> ReproduceConfig:
        return ReproduceConfig(seeds=self.seeds, duration=self.duration, masses=tuple(self.masses),
                               workers=self.workers, push=self.push, push_seeds=self.push_seeds,
                               controllers=tuple(self.controllers)).validated()

    def validated(self) -> "ReproduceCommand":
        self.config()
        if self.policy_sets:
            names = [Path(f).name for f in self.policy_sets]
            if len(set(names)) != len(names):
                raise ValueError(f"policy_sets {list(self.policy_sets)}: the folder names must differ (they name the sets)")
            if self.scenarios:
                raise ValueError("policy_sets runs every scenario cell; drop --scenarios")
        return self

    def command(self) -> str:
        return CM.command("python -m husls_lib.reproduce", self)


def main() -> None:
    """The command line: ``python -m husls_lib.reproduce --help``."""
    CM.run_cli("python -m husls_lib.reproduce", ReproduceCommand, run_command, __doc__.split("\n")[0])


def run_command(cmd: ReproduceCommand) -> dict:
    """Run a :class:`ReproduceCommand`: :func:`reproduce`, then print the table and the figures."""
    cmd = cmd.validated()
    if cmd.policy_sets:
        out = reproduce_policy_sets(cmd.config(), {Path(f).name: Path(f) for f in cmd.policy_sets}, cmd.out,
                                    cmd.figures, reuse=cmd.reuse)
        print(format_seed_level(out["claims"]))
        return out
    out = reproduce(cmd.config(), cmd.out, cmd.figures, reuse=cmd.reuse, scenarios=cmd.scenarios)
    print(format_markdown(out["tables"]))
    print("figures:", ", ".join(str(p) for p in out["figures"]))
    return out


if __name__ == "__main__":
    main()
