"""The study as declared rows, and the verdicts computed from them.

The cells are :data:`husls_lib.scenario_table.SCENARIO_TABLE`'s; here are the metrics
(:data:`DECLARED_METRICS`), the contrasts between cells (:data:`CONTRASTS`), the 2 x 2
factorial (:data:`FACTORIAL`), the thesis's claims (:data:`CLAIMS`) with the smallest effect each
needs (:data:`SMALLEST_EFFECTS`), and the payload-mass and arm-controller families. Adding a
metric, contrast or claim is one row. Every statistic is :mod:`husls_lib.analysis`'s; running
the cells and writing the table is :mod:`husls_lib.reproduce`'s.
"""
from __future__ import annotations

import numpy as np

from husls_lib import analysis as A
from husls_lib import constants as C
from husls_lib import metrics as M
from husls_lib.scenario_table import SCENARIO_TABLE


# -------------------------------------------------------------------- the declared study --
# The thesis's reported numbers (Results chapter), quoted exactly, by the thesis's scenario
# names. DTW is a sum over aligned samples: its absolute value depends on the sampling rate and
# duration, so compare the relative change.
THESIS = {
    "dtw": {"static": 123.71, "dynamic": 65.54},                      # CoM path vs baseline
    "grf_error": {"baseline": 8.37, "static": 5.59, "dynamic": 1.95},  # deg
}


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
# The arm controllers the study runs in the balanced neutral cell besides the thesis law (balancers.CONTROLLERS),
# each against the balancer off on MASS_METRICS: exploratory, outside the claims' family
STUDY_CONTROLLERS: tuple = ("momentum", "qp", "trim")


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


# GCSM's cycle (metrics.CycleConfig pins the thesis's: every peak of D); the sensitivity row cuts
# cycles at least one reference step apart (the shipped reference: a 0.8 s gait cycle, 0.4 s a step)
GCSM_SENSITIVITY: dict[str, M.CycleConfig] = {
    "cycles >= one reference step (0.4 s) apart": M.CycleConfig(min_period=0.4),
}
# IQM and P(improvement) describe a set of policies; below this many they are the range of a few numbers
MIN_POLICIES_SUMMARY = 5
VERDICTS = ("reproduced", "reproduced but explained by the pose", "reproduced but explained by the payload",
            "reproduced; neither factor alone is significant", "contradicted", "not detected", "inconclusive",
            "depends on the policy",
            "not run")


# ----------------------------------------------------------------------------- per trial --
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
    s = A.bootstrap_median_ci(x)
    return {"n": s.n, "median": s.median, "ci_low": s.ci_low, "ci_high": s.ci_high}


def cell_summaries(per_trial: dict) -> dict:
    """{metric: {cell: {n, median, ci_low, ci_high}}}: median of per-trial values, 95 %
    percentile-bootstrap CI."""
    return {m: {c: _summary(v) for c, v in cells.items()} for m, cells in per_trial.items()}


# -------------------------------------------------------------------------- the verdicts --
def smallest_effect(claim: str, per_trial: dict) -> float:
    """The claim's smallest effect (low - high) in the metric's unit (:data:`SMALLEST_EFFECTS`)."""
    kind, value = SMALLEST_EFFECTS[claim]
    if kind == "absolute":
        return value
    metric, _, high, _ = CLAIMS[claim]
    return value * float(np.nanmedian(per_trial[metric][high]))


def trials_by_power(per_trial: dict, family: int, alpha: float = 0.05, power: float = POWER) -> list[dict]:
    """Per claim: the s.d. of its paired differences in this run, its smallest effect, and the
    pairs a paired test needs for ``power`` at ``alpha`` and at ``alpha / family``
    (:func:`husls_lib.analysis.paired_sample_size`), beside the pairs this run has."""
    out = []
    for claim, (metric, low, high, _) in CLAIMS.items():
        v = per_trial.get(metric, {})
        if low not in v or high not in v:
            continue
        d = np.asarray(v[low], float) - np.asarray(v[high], float)
        d = d[np.isfinite(d)]
        sd, eff = float(np.std(d, ddof=1)) if len(d) > 1 else np.nan, smallest_effect(claim, per_trial)
        need = [A.paired_sample_size(sd, eff, a, power) if np.isfinite(sd) else None for a in (alpha, alpha / family)]
        out.append({"claim": claim, "metric": metric, "sd_diff": sd, "smallest_effect": eff, "n": len(d),
                    "n_needed": need[0], "n_needed_family": need[1]})
    return out


def factorial_tests(per_trial: dict, level: float = 0.95) -> list[dict]:
    """The factorial's main effects and interaction per metric of :data:`FACTORIAL_METRICS`:
    the per-seed contrast (weights of :data:`FACTORIAL`) against 0, as :func:`husls_lib.analysis.compare`."""
    out = []
    for metric in FACTORIAL_METRICS:
        cells = per_trial.get(metric, {})
        for name, w in FACTORIAL.items():
            if not set(w) <= set(cells):
                continue
            x = sum(wt * np.asarray(cells[c], float) for c, wt in w.items())
            out.append({"metric": metric, "contrast": name, **A.compare(x, np.zeros_like(x), level=level)})
    return out


def depends_on_policy(pi_low: float, pi_high: float, smallest: float) -> bool:
    """True when the prediction interval for a new policy holds an effect of the claim's size in
    the claim's direction (at or below ``smallest`` < 0) and one of that size in the opposite
    direction (at or above -``smallest``): which way a new policy goes depends on the policy."""
    return bool(np.isfinite(pi_low) and np.isfinite(pi_high) and pi_low <= smallest and pi_high >= -smallest)


def classify(effect: float, low: float, high: float, p_adjusted: float, smallest: float,
             alpha: float = 0.05, prediction: tuple | None = None) -> str:
    """A claim's verdict from its effect (low cell - high cell, the claim predicts < 0), the
    effect's CI, its multiplicity-adjusted p and the smallest effect the claim needs (< 0). Over
    trained policies, ``prediction`` (the prediction interval for a new policy) comes first:
    "depends on the policy" when it holds effects of the claim's size both ways
    (:func:`depends_on_policy`). Then: significant and negative "reproduced"; significant and
    positive "contradicted"; otherwise "not detected" when the CI excludes the smallest effect
    (lies above it), else "inconclusive" (the CI holds both it and 0)."""
    if prediction is not None and depends_on_policy(*prediction, smallest):
        return "depends on the policy"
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
            mains[claim] = A.compare(v[low], v[high], seeds.get(low), seeds.get(high), level)
    payload = {}  # claims against the baseline: the static (unbalanced laden) cell against it
    for claim, (metric, low, high, _) in CLAIMS.items():
        v = per_trial.get(metric, {})
        if claim in mains and high == "baseline" and low != "static_reach" and "static_reach" in v:
            payload[claim] = A.compare(v["static_reach"], v["baseline"], seeds.get("static_reach"), seeds.get("baseline"), level)
    fact = factorial_tests(per_trial, level)
    family = [*mains.values(), *payload.values(), *fact]
    for t, p in zip(family, A.holm([t["p"] for t in family])):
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


# --------------------------------------------------------------------- the results table --
def results_tables(results: dict, dt: float = C.CONTROL_DT, alpha: float = 0.05) -> dict:
    """Everything the results table shows: per-cell summaries, contrasts, verdicts, pooled GRF
    fits with their dropped flight samples, falls."""
    per = per_trial_metrics(results, dt)
    seeds = {c: np.asarray(r.get("seeds", np.arange(len(r["valid"])))) for c, r in results.items()}
    contrasts = []
    for metric, cells in per.items():
        for name, (a, b) in CONTRASTS.items():
            if a in cells and b in cells:
                contrasts.append({"metric": metric, "contrast": name, "a": a, "b": b,
                                  **A.compare(cells[a], cells[b], seeds[a], seeds[b])})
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
            "family_size": family, "pooled_grf": pooled, "gcsm_sensitivity": gcsm_sensitivity(results, seeds, dt),
            "falls": {c: (int(np.sum(r["fell"])), len(r["fell"])) for c, r in results.items()},
            "thesis_name": thesis_name}


def gcsm_sensitivity(results: dict, seeds: dict, dt: float = C.CONTROL_DT) -> list[dict]:
    """The GCSM claims under the pinned cycle and each of :data:`GCSM_SENSITIVITY`: per definition and
    claim the effect (Hodges-Lehmann [CI], Wilcoxon p, uncorrected: a sensitivity row, outside the
    family), and per cell the median cycles per touchdown (1: a cycle per step)."""
    rows = []
    for name, cfg in {"pinned (every peak of D; metrics.CycleConfig)": M.CycleConfig(), **GCSM_SENSITIVITY}.items():
        per = {c: M.scenario_gcsm_per_trial(r, dt, cfg) for c, r in results.items()}
        steps = {c: float(np.nanmedian(M.cycles_per_touchdown(r, dt, cfg))) for c, r in results.items()}
        for claim, (metric, low, high, _) in CLAIMS.items():
            if metric == "gcsm" and low in per and high in per:
                rows.append({"definition": name, "claim": claim, "cycles_per_touchdown": steps,
                             **A.compare(per[low], per[high], seeds.get(low), seeds.get(high))})
    return rows


def results_rows(tables: dict) -> list[dict]:
    """Flat rows (metric, scenario, thesis name, median [CI], n, thesis value) for the CSV."""
    rows = []
    for metric, cells in tables["summaries"].items():
        for c, s in cells.items():
            tn = tables["thesis_name"].get(c)
            rows.append({"metric": metric, "scenario": c, "thesis_name": tn or "", **s,
                         "thesis": THESIS.get(metric, {}).get(tn, np.nan) if tn else np.nan})
    return rows


def _metric_pair(metric: str, on: dict, off: dict, base: dict, dt: float) -> tuple:
    """Per-trial values (on, off) of one of :data:`MASS_METRICS`; DTW against the same seed's baseline."""
    if metric == "gcsm":
        return M.scenario_gcsm_per_trial(on, dt), M.scenario_gcsm_per_trial(off, dt)
    if metric == "grf_error":
        return per_trial_grf_error(on), per_trial_grf_error(off)
    return M.scenario_dtw(on, base), M.scenario_dtw(off, base)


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
            rows.append({"mass_kg": mass, "metric": metric, **A.compare(a, b, on.get("seeds"), off.get("seeds"), level)})
    return rows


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
             **A.compare(*_metric_pair(metric, on, off, base, dt), on.get("seeds"), off.get("seeds"), level)}
            for name, on in cells.items() for metric in MASS_METRICS]


def controller_metrics(cells: dict, controllers, dt: float = C.CONTROL_DT) -> dict:
    """One walker's per-trial :data:`MASS_METRICS` of the cells the arm-controller table compares:
    ``cells`` {"baseline", "neutral", "neutral_balanced" (the thesis law), controller: result};
    returns {metric: {"off" | "thesis" | controller: [value per trial]}} (DTW against the same seed's
    baseline; NaN where a trial has no value)."""
    on = {"thesis": cells["neutral_balanced"], **{c: cells[c] for c in controllers}}
    out = {}
    for metric in MASS_METRICS:
        pairs = {name: _metric_pair(metric, res, cells["neutral"], cells["baseline"], dt) for name, res in on.items()}
        out[metric] = {"off": np.asarray(next(iter(pairs.values()))[1], float).tolist(),
                       **{name: np.asarray(a, float).tolist() for name, (a, _) in pairs.items()}}
    return out


def controller_effects_over_walkers(per: dict, level: float = 0.95) -> list[dict]:
    """The arm-controller table with the walker as the unit: ``per`` {walker: :func:`controller_metrics`}
    (>= 2 walkers, the same seeds); per controller and metric each walker's paired effect on - off
    (Hodges-Lehmann, exact CI) pooled by random effects (:func:`_pooled_test`: Hartung-Knapp CI, I^2,
    prediction interval, exact sign-flip p and its floor). Exploratory: outside the claims' family."""
    if len(per) < 2:
        raise ValueError(f"the table over walkers needs >= 2 walkers, got {len(per)}: {sorted(per)}")
    first = next(iter(per.values()))
    rows = []
    for name in [c for c in first[MASS_METRICS[0]] if c != "off"]:
        for metric in MASS_METRICS:
            diffs = {w: np.asarray(m[metric][name], float) - np.asarray(m[metric]["off"], float) for w, m in per.items()}
            rows.append({"controller": name, "metric": metric, **_pooled_test(
                {w: d[np.isfinite(d)] for w, d in diffs.items()}, level)})
    return rows


# ----------------------------------------------------------------- over trained policies --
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


def _pooled_test(diffs: dict, level: float) -> dict:
    """The policy-level test of per-set paired differences (the policy is the unit): each set's
    Hodges-Lehmann effect with its exact CI, then :func:`husls_lib.analysis.random_effects` over the
    sets (Hartung-Knapp CI and t p, tau, I^2, prediction interval, exact sign-flip p), agreement."""
    per = {n: A.policy_effect_ci(d, level) for n, d in diffs.items()}
    eff = np.array([r["effect"] for r in per.values()])
    re = A.random_effects(eff, [r["variance"] for r in per.values()], level)
    return {**re, "trials": int(sum(r["n"] for r in per.values())), "per_policy": dict(zip(per, eff.tolist())),
            "per_policy_ci": {n: [r["low"], r["high"]] for n, r in per.items()},
            "per_policy_variance": [r["variance"] for r in per.values()],
            "agree": int((np.sign(eff) == np.sign(re["effect"])).sum())}


def seed_level_claims(sets: dict, alpha: float = 0.05, level: float = 0.95) -> list[dict]:
    """The thesis's claims over several trained policy sets (``sets``: name -> :func:`per_trial_metrics`
    of one study run, each on its own independently trained baseline + curriculum pair), with the
    trained policy as the unit of inference: per claim each set's Hodges-Lehmann effect low - high
    (trials paired by seed) with its exact CI, and over the sets the random-effects estimate with its
    Hartung-Knapp t CI and p, tau, I^2, the prediction interval for a new policy and the exact
    sign-flip p (:func:`_pooled_test`; the smallest p k policies can give is in the row). The
    verdict logic is :func:`verdicts`' on these tests: the claims, the payload contrasts
    (static_reach - baseline) and the factorial's contrasts form one Holm family (on the t p);
    :func:`classify` gives the verdict with the prediction interval ("depends on the policy"),
    refined by :func:`qualify` with the balancer / pose main effects and the payload contrast, each
    kept in the row's ``tests``. IQM and P(improvement) are given from :data:`MIN_POLICIES_SUMMARY`
    policies on. Needs >= 2 sets."""
    if len(sets) < 2:
        raise ValueError(f"the claims over policies need >= 2 policy sets, got {len(sets)}: {sorted(sets)}")
    tests, rows = {}, []
    for claim, (metric, low, high, _) in CLAIMS.items():
        d = _set_differences(sets, metric, {low: 1.0, high: -1.0})
        if d:
            tests[("claim", claim)] = _pooled_test(d, level)
            if high == "baseline" and low != "static_reach":
                pay = _set_differences(sets, metric, {"static_reach": 1.0, "baseline": -1.0})
                if pay:
                    tests[("payload", claim)] = _pooled_test(pay, level)
    for metric in dict.fromkeys(CLAIMS[c][0] for c in CLAIMS if CLAIMS[c][0] in FACTORIAL_METRICS):
        for name, w in FACTORIAL.items():
            d = _set_differences(sets, metric, w)
            if d:
                tests[("factorial", metric, name)] = _pooled_test(d, level)
    for t, p in zip(tests.values(), A.holm([t["p"] for t in tests.values()])):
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
        word = classify(m["effect"], m["effect_low"], m["effect_high"], m["p_holm"], small, alpha,
                        prediction=(m["pi_low"], m["pi_high"]))
        word, extra = qualify(word, claim, tests.get(("factorial", metric, "balancer main effect (on - off)")),
                              tests.get(("factorial", metric, "pose main effect (neutral - reach)")),
                              tests.get(("payload", claim)), alpha)
        have = [n for n in sets if n in m["per_policy"]]
        summary = {}
        if len(have) >= MIN_POLICIES_SUMMARY:
            med = {k: np.array([np.nanmedian(sets[n][metric][k]) for n in have]) for k in (low, high)}
            summary = {"iqm": A.iqm(list(m["per_policy"].values())),
                       "p_improvement": A.probability_of_improvement(-med[low], -med[high])}
        sd = float(np.sqrt(m["tau2"] + np.mean(m["per_policy_variance"])))
        need = [A.policies_needed(sd, small, a) for a in (alpha, alpha / len(tests))]
        rows.append({"claim": claim, "thesis": words, "metric": metric, "contrast": f"{low} - {high}", **m, **summary,
                     "smallest_effect": small, "verdict": word, "tests": extra, "sd_policy_effect": sd,
                     "policies_needed": need[0], "policies_needed_family": need[1], "family_size": len(tests)})
    return rows


def gcsm_row(res: dict, off=None) -> dict:
    """The sweep's objective on one scenario result (:data:`husls_lib.scenarios.SWEEP_OBJECTIVE`): falls, trials,
    per-trial GCSM (m), their median, the mean CoM-CoS distance (m) and, given the balancer-off
    per-trial GCSM ``off`` (same seeds), the paired Wilcoxon p (NaN without ``off``)."""
    d = np.concatenate([M.trial_d(res, s) for s in range(len(res["valid"]))])
    per = M.scenario_gcsm_per_trial(res, C.CONTROL_DT)
    row = {"falls": int(res["fell"].sum()), "trials": len(res["fell"]), "gcsm_per_trial": per.tolist(),
           "median_gcsm_m": float(np.nanmedian(per)) if np.isfinite(per).any() else float("nan"),
           "mean_d_m": float(np.mean(d)) if len(d) else float("nan"), "p_vs_off": float("nan")}
    if off is not None:
        try:
            row["p_vs_off"] = A.wilcoxon_paired(per, np.asarray(off))[1]
        except ValueError:
            pass
    return row
