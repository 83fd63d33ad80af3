"""Every statistic of the study, pure numpy / scipy, tested on known answers.

* per cell: median with a percentile-bootstrap CI;
* between two cells (trials paired by seed): the Hodges-Lehmann effect with its exact
  signed-rank CI, the Wilcoxon signed-rank test, Mann-Whitney U where seeds differ; Holm over a
  family; pairs needed by power;
* over trained policies (the unit of replication): each policy's effect, the two-level
  bootstrap (a description), IQM, P(improvement), agreement of signs; and the inference
  (:func:`random_effects`): a random-effects estimate with the Hartung-Knapp-Sidik-Jonkman CI
  (t, k - 1 df), tau, I^2, the prediction interval for a new policy and the exact sign-flip p;
* push recovery: the logistic 50 % survival impulse (and its bracket under separation), the
  per-seed threshold by bisection, and the thresholds' median, paired difference and TOST.

Small, numpy and scipy only (the archived ``rliable`` package pulls pandas, seaborn and arch for a few of these).
"""
from __future__ import annotations

import dataclasses

import numpy as np
from scipy import optimize, stats


# ------------------------------------------------------------------ per cell, two cells --
@dataclasses.dataclass(frozen=True)
class Summary:
    """Median and bootstrap CI of one metric across seeds/cycles."""

    n: int
    median: float
    mean: float
    ci_low: float
    ci_high: float


def bootstrap_median_ci(x, level: float = 0.95, n_boot: int = 10_000, seed: int = 0) -> Summary:
    """Median with a percentile-bootstrap CI (``level``) from ``n_boot`` resamples."""
    x = np.asarray(x, float)
    x = x[np.isfinite(x)]
    if len(x) == 0:
        raise ValueError("no finite samples")
    if not 0 < level < 1:
        raise ValueError(f"level {level!r} must be in (0, 1)")
    rng = np.random.default_rng(seed)
    meds = np.median(rng.choice(x, size=(n_boot, len(x)), replace=True), axis=1)
    lo, hi = np.quantile(meds, [(1 - level) / 2, 1 - (1 - level) / 2])
    return Summary(len(x), float(np.median(x)), float(np.mean(x)), float(lo), float(hi))


def wilcoxon_paired(a, b) -> tuple[float, float, int]:
    """Two-sided Wilcoxon signed-rank test of paired samples (same seeds): (statistic,
    p-value, pairs used); pairs with a NaN are dropped. p = 1 when every difference is 0."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape:
        raise ValueError(f"paired samples need equal shapes, got {a.shape} and {b.shape}")
    ok = np.isfinite(a) & np.isfinite(b)
    a, b = a[ok], b[ok]
    if len(a) < 2:
        raise ValueError(f"need >= 2 finite pairs, got {len(a)}")
    if np.all(a == b):
        return 0.0, 1.0, len(a)
    res = stats.wilcoxon(a, b, alternative="two-sided")
    return float(res.statistic), float(res.pvalue), len(a)


def mann_whitney(a, b) -> tuple[float, float]:
    """Two-sided Mann-Whitney U test: (U statistic of ``a``, p-value)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if len(a) < 1 or len(b) < 1:
        raise ValueError("both samples need at least one value")
    res = stats.mannwhitneyu(a, b, alternative="two-sided")
    return float(res.statistic), float(res.pvalue)


def signed_rank_null(n: int) -> np.ndarray:
    """(n(n+1)/2 + 1,) exact null distribution of the Wilcoxon signed-rank statistic T+ for n
    pairs without ties: P(T+ = t), by counting the subsets of ranks {1..n} that sum to t."""
    if n < 1:
        raise ValueError(f"n {n!r} must be >= 1")
    counts = np.zeros(n * (n + 1) // 2 + 1)
    counts[0] = 1.0
    for r in range(1, n + 1):
        counts[r:] = counts[r:] + counts[:-r].copy()
    return counts / 2.0 ** n


def hodges_lehmann_paired(a, b, level: float = 0.95) -> tuple[float, float, float, int]:
    """Paired effect of ``a`` over ``b`` (same seeds): (estimate, CI low, CI high, pairs). The
    Hodges-Lehmann estimate is the median of the Walsh averages (d_i + d_j)/2, i <= j, of the
    differences d = a - b; the CI is the exact distribution-free one that inverts the signed-rank
    test (Hollander & Wolfe): [W_(C+1), W_(M-C)] of the M sorted Walsh averages, C the largest
    count with P(T+ <= C) <= (1 - level)/2. Pairs with a NaN are dropped; ``ValueError`` below
    2 pairs or when no CI of that level exists (too few pairs: 6 for 95 %)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    if a.shape != b.shape:
        raise ValueError(f"paired samples need equal shapes, got {a.shape} and {b.shape}")
    d = (a - b)[np.isfinite(a) & np.isfinite(b)]
    n = len(d)
    if n < 2:
        raise ValueError(f"need >= 2 finite pairs, got {n}")
    i, j = np.triu_indices(n)
    walsh = np.sort((d[i] + d[j]) / 2.0)
    cdf = np.cumsum(signed_rank_null(n))
    c = int(np.searchsorted(cdf, (1.0 - level) / 2.0, side="right"))  # P(T+ <= c - 1) <= alpha/2
    if c < 1:
        raise ValueError(f"{n} pairs cannot give a {level:.0%} signed-rank CI")
    return float(np.median(walsh)), float(walsh[c - 1]), float(walsh[len(walsh) - c]), n


def holm(pvalues) -> np.ndarray:
    """Holm-Bonferroni adjusted p-values (same order as ``pvalues``; NaN stays NaN): the k-th
    smallest of m is multiplied by (m - k + 1), made monotone, capped at 1."""
    p = np.asarray(pvalues, float)
    out = np.full(p.shape, np.nan)
    ok = np.flatnonzero(np.isfinite(p))
    if not len(ok):
        return out
    order = ok[np.argsort(p[ok], kind="stable")]
    m = len(order)
    adj = np.minimum(1.0, np.maximum.accumulate(p[order] * (m - np.arange(m))))
    out[order] = adj
    return out


def paired_sample_size(sd_diff: float, effect: float, alpha: float = 0.05, power: float = 0.8) -> int:
    """Pairs a two-sided paired test needs to detect a mean difference ``effect`` given the
    s.d. of the paired differences ``sd_diff``, with ``power``: the normal approximation
    n = ((z_(1-alpha/2) + z_power) sd / effect)^2, divided by the Wilcoxon test's asymptotic
    relative efficiency against the t-test for normal data (3/pi), rounded up."""
    if not (np.isfinite(sd_diff) and sd_diff >= 0 and np.isfinite(effect) and effect != 0):
        raise ValueError(f"sd_diff {sd_diff!r} must be >= 0 and effect {effect!r} finite and non-zero")
    z = stats.norm.ppf(1 - alpha / 2) + stats.norm.ppf(power)
    return int(np.ceil((z * sd_diff / abs(effect)) ** 2 / (3 / np.pi)))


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
            _, p, n = wilcoxon_paired(a, b)
            ok = np.isfinite(a) & np.isfinite(b)
            out.update(test="Wilcoxon (paired)", n=n, p=p, median_diff=float(np.median(a[ok] - b[ok])))
            try:
                est, lo, hi, _ = hodges_lehmann_paired(a, b, level)
                out.update(effect=est, effect_low=lo, effect_high=hi)
            except ValueError:  # too few pairs for a CI of this level
                pass
        else:
            fa, fb = a[np.isfinite(a)], b[np.isfinite(b)]
            _, p = mann_whitney(fa, fb)
            out.update(test="Mann-Whitney", n=min(len(fa), len(fb)), p=p,
                       median_diff=out["median_a"] - out["median_b"], effect=out["median_a"] - out["median_b"])
    except ValueError:
        out.update(test="too few trials", n=0, p=np.nan, median_diff=np.nan)
    return out


# ---------------------------------------------------------------- over policies --
ESTIMATORS = ("hodges_lehmann", "median", "mean")


def _policy_effect(d: np.ndarray, how: str) -> float:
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
    return np.array([_policy_effect(d, how) for d in _check(per_policy)])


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
        reps[b] = np.mean([_policy_effect(arrays[k][rng.integers(len(arrays[k]), size=len(arrays[k]))], how)
                           for k in drawn])
    lo, hi = np.quantile(reps, [(1 - level) / 2, (1 + level) / 2])
    # two-sided bootstrap p of "no effect": twice the smaller tail of the replicates at 0
    p = min(1.0, 2.0 * min((reps <= 0).mean(), (reps >= 0).mean()) + 1.0 / len(reps))
    return {"effect": effect, "low": float(lo), "high": float(hi), "p": float(p), "policies": len(arrays),
            "trials": int(sum(len(d) for d in arrays))}


def iqm(x) -> float:
    """Interquartile mean: the mean after trimming 25 % of the values at each end
    (``scipy.stats.trim_mean(x, 0.25)``, ``rliable``'s IQM; with n values, floor(n / 4) go at each end)."""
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


# ------------------------------------------------ inference with the policy as the unit --
def smallest_sign_flip_p(k: int) -> float:
    """The smallest two-sided p an exact sign-flip test on ``k`` per-policy effects can give:
    2 / 2^k (all k effects of one sign; k = 3: 0.25, k = 5: 0.0625, k = 7: 0.0156)."""
    if int(k) != k or k < 1:
        raise ValueError(f"k {k!r} must be an integer >= 1")
    return float(min(1.0, 2.0 ** (1 - int(k))))


def sign_flip_p(effects) -> float:
    """Exact two-sided sign-flip p of "the mean effect is 0" from ``effects`` (k,), one per policy:
    the share of the 2^k sign patterns whose |mean| is at least the observed |mean| (k <= 20)."""
    y = np.asarray(effects, float).ravel()
    if len(y) < 1 or len(y) > 20 or not np.isfinite(y).all():
        raise ValueError(f"sign_flip_p needs 1-20 finite effects, got {len(y)}")
    signs = 1.0 - 2.0 * ((np.arange(2 ** len(y))[:, None] >> np.arange(len(y))) & 1)
    stat = np.abs(signs @ y)
    return float(np.mean(stat >= abs(y.sum()) * (1 - 1e-12)))


def random_effects(effects, variances, level: float = 0.95) -> dict:
    """Random-effects estimate of the mean effect over trained policies, Eq. y_i = mu + u_i + e_i,
    u_i ~ N(0, tau^2) the policy-to-policy spread, e_i ~ N(0, v_i) the policy's own trial noise.

    ``effects`` (k,): each policy's effect; ``variances`` (k,): its squared standard error.
    tau^2 by DerSimonian-Laird; the CI by Hartung-Knapp-Sidik-Jonkman: mu +- t_(k-1) sqrt(q / sum w),
    w_i = 1 / (v_i + tau^2), q = max(1, sum w_i (y_i - mu)^2 / (k - 1)) (the ad hoc correction:
    never narrower than the fixed-tau interval); p from the same t; the prediction interval for a
    new policy of the same recipe mu +- t_(k-2) sqrt(tau^2 + se^2) (Higgins et al. 2009; k >= 3).
    Returns {effect, effect_low, effect_high, p, se, df, tau, tau2, i2, q_cochran, pi_low, pi_high,
    p_sign_flip, smallest_p_sign_flip, policies} (units of the effects; i2 in [0, 1])."""
    y, v = np.asarray(effects, float).ravel(), np.asarray(variances, float).ravel()
    k = len(y)
    if k < 2 or v.shape != y.shape or not (np.isfinite(y).all() and np.isfinite(v).all()) or (v < 0).any():
        raise ValueError(f"random_effects needs >= 2 finite effects and as many finite variances >= 0, "
                         f"got {k} effects and {len(v)} variances")
    if not 0 < level < 1:
        raise ValueError(f"level {level!r} must be in (0, 1)")
    v = np.maximum(v, 1e-12 * max(1.0, float(np.max(np.abs(y))) ** 2))  # a zero-variance policy: tiny, not 0
    w0 = 1.0 / v
    mu0 = float(np.sum(w0 * y) / np.sum(w0))
    q_c = float(np.sum(w0 * (y - mu0) ** 2))  # Cochran's Q
    denom = float(np.sum(w0) - np.sum(w0 ** 2) / np.sum(w0))
    tau2 = max(0.0, (q_c - (k - 1)) / denom) if denom > 0 else 0.0  # DerSimonian-Laird
    w = 1.0 / (v + tau2)
    mu = float(np.sum(w * y) / np.sum(w))
    q = max(1.0, float(np.sum(w * (y - mu) ** 2)) / (k - 1))
    se = float(np.sqrt(q / np.sum(w)))
    t = stats.t.ppf(0.5 + level / 2, k - 1)
    p = float(2 * stats.t.sf(abs(mu) / se, k - 1)) if se > 0 else (0.0 if mu != 0 else 1.0)
    if k >= 3:
        half = stats.t.ppf(0.5 + level / 2, k - 2) * np.sqrt(tau2 + se ** 2)
        pi = (mu - half, mu + half)
    else:
        pi = (np.nan, np.nan)
    return {"effect": mu, "effect_low": float(mu - t * se), "effect_high": float(mu + t * se), "p": p, "se": se, "df": k - 1,
            "tau": float(np.sqrt(tau2)), "tau2": tau2, "i2": max(0.0, (q_c - (k - 1)) / q_c) if q_c > 0 else 0.0,
            "q_cochran": q_c, "pi_low": float(pi[0]), "pi_high": float(pi[1]), "p_sign_flip": sign_flip_p(y),
            "smallest_p_sign_flip": smallest_sign_flip_p(k), "policies": k}


def policy_effect_ci(d, level: float = 0.95) -> dict:
    """One policy's paired differences ``d`` (n,) -> its Hodges-Lehmann effect with the exact
    signed-rank CI and the variance that CI implies, ((high - low) / (2 z))^2, for
    :func:`random_effects`: {effect, low, high, variance, n}. Below the pairs that CI needs (6 for
    95 %, a quick look), low / high are NaN and the variance is that of the mean, var(d) / n."""
    d = np.asarray(d, float)
    d = d[np.isfinite(d)]
    if len(d) < 1:
        raise ValueError("policy_effect_ci needs at least one finite difference")
    try:
        est, lo, hi, n = hodges_lehmann_paired(d, np.zeros_like(d), level)
    except ValueError:  # too few pairs for the exact CI
        est, n = _policy_effect(d, "hodges_lehmann"), len(d)
        return {"effect": est, "low": np.nan, "high": np.nan, "n": n,
                "variance": float(np.var(d, ddof=1) / n) if n > 1 else 0.0}
    z = stats.norm.ppf(0.5 + level / 2)
    return {"effect": est, "low": lo, "high": hi, "variance": ((hi - lo) / (2 * z)) ** 2, "n": n}


def policies_needed(sd: float, effect: float, alpha: float = 0.05, power: float = 0.8, cap: int = 10_000) -> int | None:
    """Policies a one-sample t test on per-policy effects needs to detect a mean ``effect`` with
    ``power`` at two-sided ``alpha`` when the per-policy effects spread with s.d. ``sd``
    (sqrt(tau^2 + v)): the smallest k >= 2 whose noncentral-t power reaches it (None above ``cap``)."""
    if not (np.isfinite(sd) and sd >= 0 and np.isfinite(effect) and effect != 0):
        raise ValueError(f"sd {sd!r} must be >= 0 and effect {effect!r} finite and non-zero")
    if sd == 0:
        return 2
    def reach(k):
        df = k - 1
        crit = stats.t.ppf(1 - alpha / 2, df)
        nc = abs(effect) / sd * np.sqrt(k)
        lower = stats.nct.cdf(-crit, df, nc)  # the wrong-sign tail: negligible, and NaN where scipy underflows
        return stats.nct.sf(crit, df, nc) + (lower if np.isfinite(lower) else 0.0) >= power
    lo, hi = 2, 2
    while not reach(hi):
        if hi >= cap:
            return None
        lo, hi = hi, min(cap, hi * 2)
    while lo < hi:  # the smallest k in (lo, hi] that reaches the power
        mid = (lo + hi) // 2
        lo, hi = (mid + 1, hi) if not reach(mid) else (lo, mid)
    return int(hi)


# ------------------------------------------------------------ thresholds and equivalence --
def median_ci(x, level: float = 0.95) -> tuple[float, float, float]:
    """(median, CI low, CI high) of ``x`` (n,; +-inf allowed: censored values) with the exact
    distribution-free CI of the median from order statistics: [x_(c), x_(n+1-c)], c the largest
    rank with P(Binomial(n, 1/2) < c) <= (1 - level) / 2. ``ValueError`` when n is too small for
    that level (6 values for 95 %)."""
    x = np.sort(np.asarray(x, float).ravel())
    x = x[~np.isnan(x)]
    n = len(x)
    c = int(stats.binom.ppf((1 - level) / 2, n, 0.5))  # P(B <= c - 1) <= alpha / 2 < P(B <= c)
    if stats.binom.cdf(c, n, 0.5) <= (1 - level) / 2:
        c += 1
    if c < 1:
        raise ValueError(f"{n} values cannot give a {level:.0%} CI of the median")
    return float(np.median(x)), float(x[c - 1]), float(x[n - c])


def equivalence_paired(d, margin: float, alpha: float = 0.05) -> dict:
    """Two one-sided tests (TOST) of "the paired differences ``d`` (n,) lie within +-``margin``":
    p_tost = max of the one-sided signed-rank p of median(d) > -margin and of median(d) < +margin;
    equivalent when p_tost < alpha, i.e. the Hodges-Lehmann (1 - 2 alpha) CI lies inside the margin.
    Also the two-sided (1 - alpha) HL CI and signed-rank p of "no difference". Returns {effect,
    low, high (1 - alpha CI), tost_low, tost_high (1 - 2 alpha CI), p, p_tost, equivalent, margin, n}."""
    d = np.asarray(d, float)
    d = d[np.isfinite(d)]
    if not (np.isfinite(margin) and margin > 0):
        raise ValueError(f"margin {margin!r} must be a finite number > 0")
    est, lo, hi, n = hodges_lehmann_paired(d, np.zeros_like(d), 1 - alpha)
    _, tlo, thi, _ = hodges_lehmann_paired(d, np.zeros_like(d), 1 - 2 * alpha)
    p_up = stats.wilcoxon(d + margin, alternative="greater").pvalue if np.any(d + margin) else 0.0
    p_down = stats.wilcoxon(d - margin, alternative="less").pvalue if np.any(d - margin) else 0.0
    p = stats.wilcoxon(d).pvalue if np.any(d) else 1.0
    p_tost = float(max(p_up, p_down))
    return {"effect": est, "low": lo, "high": hi, "tost_low": tlo, "tost_high": thi, "p": float(p),
            "p_tost": p_tost, "equivalent": bool(p_tost < alpha), "margin": float(margin), "n": n}


def separation(impulses, survived) -> tuple:
    """(highest impulse with a survivor, lowest with a fall) if every survivor was pushed less
    than every trial that fell (complete separation: the logistic MLE does not exist), else
    (None, None)."""
    x = np.repeat(np.asarray(impulses, float), np.asarray(survived).shape[1])
    y = np.asarray(survived, bool).ravel()
    if y.all() or not y.any() or x[y].max() >= x[~y].min():
        return None, None
    return float(x[y].max()), float(x[~y].min())


def logistic_fit(impulses, survived) -> tuple[float, float]:
    """(I50 in N s, slope per N s) of P(survive | I) = 1 / (1 + exp(slope (I - I50))) by
    maximum likelihood on per-trial outcomes; ``impulses`` (L,), ``survived`` (L, n) bool.
    ``ValueError`` when the data hold no crossing (all survive or all fail at every level)."""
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


def thresholds_over_policies(per_policy: list, controllers, reference: str = "off", level: float = 0.95) -> list[dict]:
    """Push thresholds with the trained policy as the unit. ``per_policy``: one ``{controller: [seed_threshold
    entries]}`` per policy (the same seeds). Per controller but ``reference``: each policy's I50 of the
    reference, its Hodges-Lehmann effect of the paired differences on the seeds whose both brackets closed
    (:func:`policy_effect_ci`, N s) and their :func:`random_effects` estimate over the policies."""
    if len(per_policy) < 2:
        raise ValueError(f"thresholds_over_policies needs >= 2 policies, got {len(per_policy)}")
    rows = []
    for name in [c for c in controllers if c != reference]:
        per = [policy_effect_ci([a["threshold"] - b["threshold"] for a, b in zip(rec[name], rec[reference])
                                 if a["censored"] is None and b["censored"] is None], level) for rec in per_policy]
        pooled = random_effects([e["effect"] for e in per], [e["variance"] for e in per], level)
        rows.append({"controller": name, "reference_i50": [float(np.median([threshold_value(e) for e in rec[reference]]))
                                                           for rec in per_policy],
                     "per_policy": [e["effect"] for e in per], "pairs": [e["n"] for e in per],
                     **{k: pooled[k] for k in ("effect", "effect_low", "effect_high", "i2", "p_sign_flip",
                                               "smallest_p_sign_flip", "policies")}})
    return rows


def threshold_rows(per_seed: dict, controllers, margin: float = EQUIVALENCE_MARGIN, reference: str = "off") -> list[dict]:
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
            med, lo, hi = median_ci(t)
        except ValueError:  # a quick look: too few seeds for the CI
            med, lo, hi = float(np.median(t)), None, None
        row = {"controller": name, "i50": med, "ci_low": lo, "ci_high": hi, "trials": len(t),
               "censored_above": int(np.isinf(t).sum()),
               "censored_below": sum(e["censored"] == "below" for e in per_seed[name])}
        if name != reference and reference in per_seed:
            closed = [(a["threshold"], b["threshold"]) for a, b in zip(per_seed[name], per_seed[reference])
                      if a["censored"] is None and b["censored"] is None]
            d = np.array([a - b for a, b in closed])
            try:
                eq = equivalence_paired(d, margin)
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
