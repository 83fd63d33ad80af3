"""husls_lib.analysis: the statistics on known answers (two cells; over policies: effects, the two-level
bootstrap, IQM, P(improvement), agreement, the random-effects inference; push recovery: the logistic I50, per-seed thresholds and their TOST)."""
import numpy as np
import pytest
from scipy import stats

from husls_lib import analysis as A


def test_one_policy_effect_is_the_studys_hodges_lehmann():
    rng = np.random.default_rng(0)
    a, b = rng.normal(1.0, 1.0, 30), rng.normal(0.0, 1.0, 30)
    assert A.policy_effects([a - b])[0] == pytest.approx(A.hodges_lehmann_paired(a, b)[0])
    assert A.policy_effects([a - b], "median")[0] == pytest.approx(np.median(a - b))


def test_the_hierarchical_ci_sees_policy_to_policy_variance():
    """Same trial noise; policies that disagree widen the CI beyond the trial-only one, and the
    CI covers the pooled effect."""
    rng = np.random.default_rng(1)
    alike = [rng.normal(1.0, 1.0, 30) for _ in range(5)]
    spread = [rng.normal(mu, 1.0, 30) for mu in (-1.0, 0.0, 1.0, 2.0, 3.0)]
    a, s = A.hierarchical_bootstrap(alike, n_boot=500), A.hierarchical_bootstrap(spread, n_boot=500)
    assert a["low"] < a["effect"] < a["high"] and s["low"] < s["effect"] < s["high"]
    assert (s["high"] - s["low"]) > 2 * (a["high"] - a["low"])
    assert a["policies"] == 5 and a["trials"] == 150
    assert a["p"] < 0.01 and A.hierarchical_bootstrap([rng.normal(0, 1, 30) for _ in range(5)], n_boot=500)["p"] > 0.05
    assert A.hierarchical_bootstrap(alike, n_boot=500, seed=3) == A.hierarchical_bootstrap(alike, n_boot=500, seed=3)
    with pytest.raises(ValueError, match="policy 1"):
        A.hierarchical_bootstrap([np.ones(3), np.array([1.0, np.nan])])
    with pytest.raises(ValueError, match="unknown estimator"):
        A.policy_effects([np.ones(3)], "mode")


def test_iqm_is_the_mean_of_the_middle_half():
    assert A.iqm([1, 2, 3, 4]) == pytest.approx(2.5) and A.iqm([0, 0, 1, 100]) == pytest.approx(0.5)
    assert A.iqm([1, 2, 3, 4, 5, 6, 7, 1000]) == pytest.approx(4.5)  # the outlier is trimmed
    assert A.iqm([5.0]) == 5.0
    with pytest.raises(ValueError):
        A.iqm([])


def test_probability_of_improvement_and_agreement():
    assert A.probability_of_improvement([2, 3], [0, 1]) == 1.0
    assert A.probability_of_improvement([1, 1], [1, 1]) == 0.5
    rng = np.random.default_rng(4)
    x, y = rng.normal(size=8), rng.normal(size=9)
    u = stats.mannwhitneyu(x, y).statistic
    assert A.probability_of_improvement(x, y) == pytest.approx(u / (8 * 9))
    agree = A.agreement([np.full(5, 1.0), np.full(5, 2.0), np.full(5, -0.5)])
    assert agree == {"agree": 2, "policies": 3, "sign": 1}


def test_statistics_helpers():
    x = np.arange(1.0, 22.0)  # median 11
    s = A.bootstrap_median_ci(x, seed=1)
    assert s.median == 11.0 and s.mean == 11.0 and s.n == 21
    assert s.ci_low < 11.0 < s.ci_high and s.ci_low >= 6 and s.ci_high <= 16
    u, p = A.mann_whitney([1, 2, 3, 4], [5, 6, 7, 8])
    assert u == 0.0 and p == pytest.approx(stats.mannwhitneyu([1, 2, 3, 4], [5, 6, 7, 8]).pvalue)
    assert p < 0.05
    with pytest.raises(ValueError, match="no finite samples"):
        A.bootstrap_median_ci([np.nan])


def test_hodges_lehmann_ci_inverts_the_signed_rank_test():
    from scipy import stats

    d = np.arange(1.0, 11.0)
    est, lo, hi, n = A.hodges_lehmann_paired(d, np.zeros(10))
    i, j = np.triu_indices(10)
    walsh = np.sort((d[i] + d[j]) / 2)
    assert n == 10 and est == np.median(walsh) and (lo, hi) == (walsh[8], walsh[46])  # C = 8 for n = 10
    rng = np.random.default_rng(0)
    for _ in range(40):  # the CI excludes 0 exactly when the exact two-sided test rejects at 5 %
        a, b = rng.normal(0.5, 1, 10), rng.normal(0, 1, 10)
        est, lo, hi, _ = A.hodges_lehmann_paired(a, b)
        p = stats.wilcoxon(a, b, method="exact").pvalue
        assert (lo > 0 or hi < 0) == (p < 0.05) and lo <= est <= hi
    assert np.isclose(A.signed_rank_null(10).sum(), 1) and np.isclose(np.cumsum(A.signed_rank_null(10))[8], 25 / 1024)
    with pytest.raises(ValueError, match="cannot give a 95% signed-rank CI"):
        A.hodges_lehmann_paired([1.0, 2, 3], [0.0, 0, 0])


def test_holm_and_sample_size():
    np.testing.assert_allclose(A.holm([0.01, 0.04, 0.03, np.nan, 0.2]), [0.04, 0.09, 0.09, np.nan, 0.2])
    assert A.holm([0.5])[0] == 0.5 and np.isnan(A.holm([np.nan])).all()
    assert A.paired_sample_size(1.0, 1.0) == 9 and A.paired_sample_size(1.0, 0.5) > 30
    with pytest.raises(ValueError, match="effect 0"):
        A.paired_sample_size(1.0, 0)


def test_random_effects_with_equal_variances_is_the_one_sample_t_test():
    """Equal within-policy variances below the spread: DerSimonian-Laird + Hartung-Knapp reduce to the
    one-sample t test on the per-policy effects (estimate, CI, p), and the prediction interval is
    mu +- t_(k-2) sqrt(tau^2 + se^2)."""
    y = np.array([-3.0, -1.0, -2.5, 0.5, -1.5])
    r = A.random_effects(y, np.full(5, 0.01))
    t = stats.ttest_1samp(y, 0.0)
    lo, hi = t.confidence_interval(0.95)
    assert r["effect"] == pytest.approx(y.mean()) and r["p"] == pytest.approx(t.pvalue)
    assert (r["effect_low"], r["effect_high"]) == pytest.approx((lo, hi)) and r["df"] == 4
    assert r["tau2"] == pytest.approx(y.var(ddof=1) - 0.01)
    half = stats.t.ppf(0.975, 3) * np.sqrt(r["tau2"] + r["se"] ** 2)
    assert (r["pi_low"], r["pi_high"]) == pytest.approx((y.mean() - half, y.mean() + half))
    assert 0.99 < r["i2"] <= 1 and r["smallest_p_sign_flip"] == 1 / 16


def test_random_effects_without_spread_has_no_tau_and_no_narrower_ci_than_the_trials_give():
    r = A.random_effects([2.0, 2.0, 2.0], [1.0, 1.0, 1.0])
    assert r["tau"] == 0 and r["i2"] == 0 and r["effect"] == 2.0
    assert r["se"] == pytest.approx(np.sqrt(1 / 3))  # q = max(1, 0): the trial-level s.e.
    two = A.random_effects([1.0, 3.0], [0.1, 0.1])
    assert np.isnan(two["pi_low"]) and two["df"] == 1
    with pytest.raises(ValueError, match=">= 2 finite effects"):
        A.random_effects([1.0], [1.0])
    with pytest.raises(ValueError, match="level"):
        A.random_effects([1.0, 2.0], [1.0, 1.0], level=1.5)


def test_the_seed_level_ci_covers_at_k_5():
    """Simulated policies (true mean 1, policy s.d. 2, trial variances 0.5-2): the 95 % Hartung-Knapp CI
    covers the mean in >= 93 % of 2000 studies of k = 5 policies (0.96; the old two-level bootstrap over
    3 policies: 0.73). The prediction interval covers a new policy's true effect in 92 %: a little below
    its nominal 95 % at k = 5 with this much spread, as Partlett & Riley (2017) report; >= 90 % here."""
    rng = np.random.default_rng(0)
    ci = pi = 0
    for _ in range(2000):
        v = rng.uniform(0.5, 2.0, 5)
        y = 1.0 + rng.normal(0, 2.0, 5) + rng.normal(0, np.sqrt(v))
        r = A.random_effects(y, v)
        ci += r["effect_low"] <= 1.0 <= r["effect_high"]
        pi += r["pi_low"] <= 1.0 + rng.normal(0, 2.0) <= r["pi_high"]
    assert ci / 2000 >= 0.93 and pi / 2000 >= 0.90


def test_sign_flip_p_is_exact():
    assert A.sign_flip_p([1.0, 2.0, 3.0]) == 0.25 and A.smallest_sign_flip_p(3) == 0.25
    assert A.sign_flip_p([1.0, 2.0, 3.0, 4.0, 5.0]) == pytest.approx(2 / 32)
    assert A.sign_flip_p([1.0, -1.0]) == 1.0
    # [3, 1, -1]: |sum| = 3 is reached by (3,1,-1), (3,-1,1), (3,1,1) = 5 and their negatives: 6 of 8
    assert A.sign_flip_p([3.0, 1.0, -1.0]) == pytest.approx(6 / 8)
    with pytest.raises(ValueError, match="1-20 finite"):
        A.sign_flip_p([])


def test_policies_needed_matches_the_t_test_tables():
    """One-sample t, two-sided 5 %, 80 % power: d = 1 needs 10, d = 0.5 needs 34 (Cohen's tables)."""
    assert A.policies_needed(1.0, 1.0) == 10 and A.policies_needed(2.0, -1.0) == 34
    assert A.policies_needed(1.0, 1e-4, cap=100) is None and A.policies_needed(0.0, 1.0) == 2
    # a large k where scipy's noncentral-t lower tail underflows to NaN (the power at 18 is 0.835)
    assert A.policies_needed(34.93, -36.95, 0.05 / 15) == 18
    with pytest.raises(ValueError, match="non-zero"):
        A.policies_needed(1.0, 0.0)


def test_a_policys_effect_ci_is_the_exact_hodges_lehmann_one():
    d = np.arange(-3.0, 9.0)
    r = A.policy_effect_ci(d)
    est, lo, hi, n = A.hodges_lehmann_paired(d, np.zeros_like(d))
    assert (r["effect"], r["low"], r["high"], r["n"]) == (est, lo, hi, n)
    assert r["variance"] == pytest.approx(((hi - lo) / (2 * 1.959964)) ** 2)
    few = A.policy_effect_ci([1.0, 3.0, np.nan])  # a quick look: no exact CI of 2 pairs
    assert few["n"] == 2 and np.isnan(few["low"]) and few["variance"] == pytest.approx(2.0 / 2)
    with pytest.raises(ValueError, match="at least one finite"):
        A.policy_effect_ci([np.nan])


def test_the_median_ci_is_the_order_statistic_one_and_covers():
    x = np.arange(1.0, 21.0)  # n = 20: ranks 6 and 15 (coverage 95.9 %)
    assert A.median_ci(x) == (10.5, 6.0, 15.0)
    assert A.median_ci([1, 2, 3, 4, 5, np.inf]) == (3.5, 1.0, np.inf)  # a censored value at its bound
    with pytest.raises(ValueError, match="5 values cannot give a 95% CI"):
        A.median_ci([1, 2, 3, 4, 5])
    rng = np.random.default_rng(1)
    hits = [lo <= 0 <= hi for lo, hi in (A.median_ci(rng.normal(size=20))[1:] for _ in range(2000))]
    assert 0.94 <= np.mean(hits) <= 0.975


def test_equivalence_needs_the_whole_90_percent_ci_inside_the_margin():
    rng = np.random.default_rng(2)
    same = A.equivalence_paired(rng.normal(0, 1, 20), 5.0)
    assert same["equivalent"] and same["p_tost"] < 0.05 and -5 < same["tost_low"] < same["tost_high"] < 5
    shifted = A.equivalence_paired(rng.normal(6, 1, 20), 5.0)
    assert not shifted["equivalent"] and shifted["p"] < 0.05 and shifted["tost_low"] > 5
    noisy = A.equivalence_paired(rng.normal(0, 30, 20), 5.0)  # no difference shown, no equivalence either
    assert not noisy["equivalent"] and noisy["p"] > 0.05
    with pytest.raises(ValueError, match="margin"):
        A.equivalence_paired(rng.normal(size=20), 0.0)


def test_logistic_fit_recovers_the_50_percent_point():
    rng = np.random.default_rng(0)
    levels = np.arange(0.0, 101.0, 10.0)
    p = 1.0 / (1.0 + np.exp(0.1 * (levels - 50.0)))
    survived = rng.random((len(levels), 200)) < p[:, None]
    fit = A.max_recoverable_impulse(levels, survived, n_boot=200)
    assert abs(fit["i50"] - 50.0) < 3.0 and abs(fit["slope"] - 0.1) < 0.03
    assert fit["ci_low"] < 50.0 < fit["ci_high"] and fit["ci_high"] - fit["ci_low"] < 8.0
    with pytest.raises(ValueError, match="every trial survived"):
        A.logistic_fit(levels, np.ones((len(levels), 5), bool))


def test_complete_separation_is_bracketed_not_fitted():
    levels = np.array([0.0, 40.0, 60.0, 80.0, 100.0])
    survived = np.array([[1] * 5, [1] * 5, [1] * 5, [0] * 5, [0] * 5], bool)
    assert A.separation(levels, survived) == (60.0, 80.0)
    with pytest.raises(ValueError, match="complete separation"):
        A.logistic_fit(levels, survived)
    fit = A.max_recoverable_impulse(levels, survived)
    assert fit["separated"] and (fit["ci_low"], fit["i50"], fit["ci_high"]) == (60.0, 70.0, 80.0)


def test_paired_difference_is_zero_for_identical_outcomes():
    sv = np.array([[True] * 10, [True] * 6 + [False] * 4, [False] * 10])
    d = A.paired_difference([0.0, 50.0, 100.0], sv, sv, n_boot=50)
    assert d["diff_n_s"] == pytest.approx(0.0) and d["diff_ci_low"] == pytest.approx(0.0)


def _per_seed(thresholds):
    return [{"low": t - 0.5, "high": t + 0.5, "threshold": t, "censored": None, "outcomes": [], "seed": s}
            for s, t in enumerate(thresholds)]


def test_the_threshold_search_brackets_a_known_threshold_and_censors_at_its_ends():
    search = A.ThresholdSearch(low=20.0, high=160.0, tolerance=1.0)
    hit = A.seed_threshold(lambda i: i < 63.3, search)
    assert hit["censored"] is None and hit["low"] < 63.3 <= hit["high"] and hit["high"] - hit["low"] <= 1.0
    assert hit["outcomes"][:2] == [[160.0, False], [20.0, True]] and len(hit["outcomes"]) <= 10
    low = A.seed_threshold(lambda i: i < 10.0, search)  # falls at 20, survives 0: searched in [0, 20]
    assert low["censored"] is None and low["low"] < 10.0 <= low["high"]
    assert A.seed_threshold(lambda i: True, search)["censored"] == "above"
    assert A.seed_threshold(lambda i: False, search)["censored"] == "below"
    with pytest.raises(ValueError, match="tolerance"):
        A.ThresholdSearch(tolerance=500.0).validated()


def test_thresholds_over_policies_pool_each_policys_paired_effect():
    """Three policies whose controller moves every seed's threshold by +2, +4, +6 N s: per-policy effects
    2 / 4 / 6, pooled 4, all of one sign (sign-flip p 0.25, the smallest 3 policies can give); a censored
    seed leaves its pair out; one policy is refused."""
    rng = np.random.default_rng(5)
    per = []
    for shift in (2.0, 4.0, 6.0):
        off = 80 + rng.normal(0, 10, 20)
        per.append({"off": _per_seed(off), "qp": _per_seed(off + shift)})
    per[0]["qp"][0] = dict(per[0]["qp"][0], censored="above", threshold=None, high=None)
    (row,) = A.thresholds_over_policies(per, ["off", "qp"])
    assert row["controller"] == "qp" and np.allclose(row["per_policy"], [2, 4, 6]) and row["pairs"] == [19, 20, 20]
    assert row["effect"] == pytest.approx(4.0) and row["effect_low"] < 4.0 < row["effect_high"]
    assert row["p_sign_flip"] == pytest.approx(0.25) == row["smallest_p_sign_flip"] and row["policies"] == 3
    assert row["reference_i50"][1] == pytest.approx(np.median([e["threshold"] for e in per[1]["off"]]))
    with pytest.raises(ValueError, match=">= 2 policies"):
        A.thresholds_over_policies(per[:1], ["off", "qp"])


def test_threshold_rows_give_the_median_the_paired_difference_and_the_equivalence_verdict():
    rng = np.random.default_rng(3)
    off = 80 + rng.normal(0, 10, 20)
    per = {"off": _per_seed(off), "thesis": _per_seed(off + rng.normal(0, 1, 20)),
           "qp": _per_seed(off - 12 + rng.normal(0, 1, 20)), "momentum": _per_seed(off + rng.normal(0, 20, 20))}
    rows = {r["controller"]: r for r in A.threshold_rows(per, list(per))}
    assert rows["off"]["i50"] == pytest.approx(np.median(off)) and rows["off"]["ci_low"] < rows["off"]["i50"]
    assert rows["thesis"]["verdict"] == "equivalent to off"
    assert rows["qp"]["verdict"] == "differs from off" and rows["qp"]["diff_effect"] == pytest.approx(-12, abs=1)
    assert rows["momentum"]["verdict"] == "inconclusive"
    per["thesis"][0] = dict(per["thesis"][0], censored="above", threshold=None, high=None)
    again = {r["controller"]: r for r in A.threshold_rows(per, list(per))}
    assert again["thesis"]["diff_n"] == 19 and again["thesis"]["censored_above"] == 1  # paired on closed brackets
