"""Policy-level statistics: a study run on several independently trained policies per variant.

One trained policy is an anecdote (Henderson et al. 2018); with ``P`` policies the effect of a
contrast has two sources of variance, policy to policy and trial to trial. These functions take
one array of paired trial differences per policy (``on - off`` on the same seeds, in the metric's
unit) and report:

* :func:`hierarchical_bootstrap` — the pooled effect (the mean over policies of each policy's
  Hodges–Lehmann / median / mean effect) with a percentile CI from resampling policies, then
  trials within each resampled policy;
* :func:`iqm` — the interquartile mean (Agarwal et al. 2021, ``rliable``'s aggregate): the mean of
  the middle 50 % of the values;
* :func:`probability_of_improvement` — P(X > Y) of two score sets (ties count 1/2), e.g. the
  per-policy metric with the balancer on vs off;
* :func:`agreement` — how many policies' effects have the pooled effect's sign.

Small, numpy and scipy only (the archived ``rliable`` package pulls pandas, seaborn and arch for these).
"""
from __future__ import annotations

import numpy as np

ESTIMATORS = ("hodges_lehmann", "median", "mean")


def _effect(d: np.ndarray, how: str) -> float:
    """One policy's effect of paired differences ``d`` (n,)."""
    if how == "mean":
        return float(d.mean())
    if how == "median":
        return float(np.median(d))
    i, j = np.triu_indices(len(d))  # Walsh averages (d_i + d_j) / 2, i <= j
    return float(np.median((d[i] + d[j]) / 2.0))


def _check(per_policy) -> list[np.ndarray]:
    arrays = [np.asarray(d, float) for d in per_policy]
    if not arrays:
        raise ValueError("need the paired differences of at least one policy")
    for k, d in enumerate(arrays):
        if d.ndim != 1 or len(d) < 1 or not np.isfinite(d).all():
            raise ValueError(f"policy {k}: differences must be a finite 1-D array with >= 1 value, got {d.shape}")
    return arrays


def policy_effects(per_policy, how: str = "hodges_lehmann") -> np.ndarray:
    """Each policy's effect (P,) of its paired differences (``how`` in :data:`ESTIMATORS`)."""
    if how not in ESTIMATORS:
        raise ValueError(f"unknown estimator {how!r}; allowed: {list(ESTIMATORS)}")
    return np.array([_effect(d, how) for d in _check(per_policy)])


def hierarchical_bootstrap(per_policy, how: str = "hodges_lehmann", level: float = 0.95, n_boot: int = 2000,
                           seed: int = 0) -> dict:
    """Pooled effect (mean over policies of :func:`policy_effects`) with a two-level bootstrap CI:
    each replicate draws ``P`` policies with replacement, then each drawn policy's trials with
    replacement, and recomputes the pooled effect. Returns ``{"effect", "low", "high",
    "p", "policies", "trials"}`` (units of the differences; ``p``: twice the smaller share of
    replicates on either side of 0, plus 1 / n_boot). With one policy it is the trial
    bootstrap alone (say so when you report it)."""
    arrays = _check(per_policy)
    if not 0 < level < 1:
        raise ValueError(f"level {level!r} must be in (0, 1)")
    if int(n_boot) != n_boot or n_boot < 100:
        raise ValueError(f"n_boot {n_boot!r} must be an integer >= 100")
    rng = np.random.default_rng(seed)
    effect = float(policy_effects(arrays, how).mean())
    reps = np.empty(int(n_boot))
    for b in range(int(n_boot)):
        drawn = rng.integers(len(arrays), size=len(arrays))
        reps[b] = np.mean([_effect(arrays[k][rng.integers(len(arrays[k]), size=len(arrays[k]))], how)
                           for k in drawn])
    lo, hi = np.quantile(reps, [(1 - level) / 2, (1 + level) / 2])
    # two-sided bootstrap p of "no effect": twice the smaller tail of the replicates at 0
    p = min(1.0, 2.0 * min((reps <= 0).mean(), (reps >= 0).mean()) + 1.0 / len(reps))
    return {"effect": effect, "low": float(lo), "high": float(hi), "p": float(p), "policies": len(arrays),
            "trials": int(sum(len(d) for d in arrays))}


def iqm(x) -> float:
    """Interquartile mean: the mean after trimming 25 % of the values at each end
    (``scipy.stats.trim_mean(x, 0.25)``, ``rliable``'s IQM; with n values, floor(n / 4) go at each end)."""
    from scipy import stats

    x = np.asarray(x, float).ravel()
    if len(x) == 0 or not np.isfinite(x).all():
        raise ValueError("iqm needs at least one finite value")
    return float(stats.trim_mean(x, 0.25))


def probability_of_improvement(x, y) -> float:
    """P(X > Y) + P(X = Y) / 2 over all pairs of ``x`` (n,) and ``y`` (m,) (the Mann–Whitney U
    statistic over n m; 0.5 = no difference). For a metric where larger is better, ``x`` the
    balancer's per-policy scores and ``y`` off's."""
    x, y = np.asarray(x, float).ravel(), np.asarray(y, float).ravel()
    if len(x) == 0 or len(y) == 0:
        raise ValueError("probability_of_improvement needs at least one value on each side")
    greater = (x[:, None] > y[None, :]).mean()
    ties = (x[:, None] == y[None, :]).mean()
    return float(greater + 0.5 * ties)


def agreement(per_policy, how: str = "hodges_lehmann") -> dict:
    """How many policies' effects share the pooled effect's sign: ``{"agree", "policies", "sign"}``
    (sign 0: the pooled effect is exactly 0, and only policies at 0 agree)."""
    eff = policy_effects(per_policy, how)
    sign = int(np.sign(eff.mean()))
    return {"agree": int((np.sign(eff) == sign).sum()), "policies": len(eff), "sign": sign}
