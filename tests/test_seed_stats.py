"""husls_lib.seed_stats: policy-level effects, the two-level bootstrap, IQM, P(improvement), agreement."""
import numpy as np
import pytest
from scipy import stats

from husls_lib import metrics as M
from husls_lib import seed_stats as SS


def test_one_policy_effect_is_the_studys_hodges_lehmann():
    rng = np.random.default_rng(0)
    a, b = rng.normal(1.0, 1.0, 30), rng.normal(0.0, 1.0, 30)
    assert SS.policy_effects([a - b])[0] == pytest.approx(M.hodges_lehmann_paired(a, b)[0])
    assert SS.policy_effects([a - b], "median")[0] == pytest.approx(np.median(a - b))


def test_the_hierarchical_ci_sees_policy_to_policy_variance():
    """Same trial noise; policies that disagree widen the CI beyond the trial-only one, and the
    CI covers the pooled effect."""
    rng = np.random.default_rng(1)
    alike = [rng.normal(1.0, 1.0, 30) for _ in range(5)]
    spread = [rng.normal(mu, 1.0, 30) for mu in (-1.0, 0.0, 1.0, 2.0, 3.0)]
    a, s = SS.hierarchical_bootstrap(alike, n_boot=500), SS.hierarchical_bootstrap(spread, n_boot=500)
    assert a["low"] < a["effect"] < a["high"] and s["low"] < s["effect"] < s["high"]
    assert (s["high"] - s["low"]) > 2 * (a["high"] - a["low"])
    assert a["policies"] == 5 and a["trials"] == 150
    assert a["p"] < 0.01 and SS.hierarchical_bootstrap([rng.normal(0, 1, 30) for _ in range(5)], n_boot=500)["p"] > 0.05
    assert SS.hierarchical_bootstrap(alike, n_boot=500, seed=3) == SS.hierarchical_bootstrap(alike, n_boot=500, seed=3)
    with pytest.raises(ValueError, match="policy 1"):
        SS.hierarchical_bootstrap([np.ones(3), np.array([1.0, np.nan])])
    with pytest.raises(ValueError, match="unknown estimator"):
        SS.policy_effects([np.ones(3)], "mode")


def test_iqm_is_the_mean_of_the_middle_half():
    assert SS.iqm([1, 2, 3, 4]) == pytest.approx(2.5) and SS.iqm([0, 0, 1, 100]) == pytest.approx(0.5)
    assert SS.iqm([1, 2, 3, 4, 5, 6, 7, 1000]) == pytest.approx(4.5)  # the outlier is trimmed
    assert SS.iqm([5.0]) == 5.0
    with pytest.raises(ValueError):
        SS.iqm([])


def test_probability_of_improvement_and_agreement():
    assert SS.probability_of_improvement([2, 3], [0, 1]) == 1.0
    assert SS.probability_of_improvement([1, 1], [1, 1]) == 0.5
    rng = np.random.default_rng(4)
    x, y = rng.normal(size=8), rng.normal(size=9)
    u = stats.mannwhitneyu(x, y).statistic
    assert SS.probability_of_improvement(x, y) == pytest.approx(u / (8 * 9))
    agree = SS.agreement([np.full(5, 1.0), np.full(5, 2.0), np.full(5, -0.5)])
    assert agree == {"agree": 2, "policies": 3, "sign": 1}
