"""husls_lib.metrics on synthetic data with known answers."""
import numpy as np
import pytest

from husls_lib import metrics as M


def brute_force_dtw(a, b):
    n, m = len(a), len(b)
    D = np.full((n, m), np.inf)
    for i in range(n):
        for j in range(m):
            c = np.linalg.norm(a[i] - b[j])
            if i == 0 and j == 0:
                D[i, j] = c
                continue
            D[i, j] = c + min(D[i - 1, j] if i else np.inf, D[i, j - 1] if j else np.inf,
                              D[i - 1, j - 1] if i and j else np.inf)
    return D[-1, -1]


@pytest.mark.parametrize("seed", range(5))
def test_dtw_matches_brute_force(seed):
    rng = np.random.default_rng(seed)
    a, b = rng.normal(size=(7 + seed, 3)), rng.normal(size=(5 + 2 * seed, 3))
    res = M.dtw(a, b)
    assert res.distance == pytest.approx(brute_force_dtw(a, b), rel=1e-12)
    assert res.normalized == pytest.approx(res.distance / res.path_length)
    assert tuple(res.path[0]) == (0, 0) and tuple(res.path[-1]) == (len(a) - 1, len(b) - 1)


def test_dtw_of_a_time_warped_copy_is_zero():
    t = np.linspace(0, 1, 50)
    a = np.stack([t, np.sin(6 * t)], 1)
    b = a[np.sort(np.r_[np.arange(50), [10, 10, 20, 30]])]  # repeated samples
    assert M.dtw(a, b).distance == pytest.approx(0.0, abs=1e-12)
    line = np.stack([t, np.zeros_like(t)], 1)  # parallel lines 0.1 m apart: diagonal is optimal
    assert M.dtw(line, line + [0.0, 0.1]).distance == pytest.approx(5.0, rel=1e-9)


def test_dtw_bad_input():
    with pytest.raises(ValueError, match="dimensions"):
        M.dtw(np.zeros((3, 2)), np.zeros((3, 3)))
    with pytest.raises(ValueError, match="NaN"):
        M.dtw(np.array([[np.nan, 0.0]]), np.zeros((2, 2)))


def test_gcsm_on_a_signal_with_known_minima():
    dt = 0.01
    t = np.arange(0, 3.75, dt)
    minima = np.array([0.02, 0.05, 0.01, 0.04, 0.03, 0.06, 0.02, 0.03])
    # one cycle per 0.5 s: peaks of 0.2 m at k * 0.5 s, minimum mid-cycle
    d = np.zeros_like(t)
    for k, m in enumerate(minima):
        seg = (t >= k * 0.5) & (t < (k + 1) * 0.5)
        u = (t[seg] - k * 0.5) / 0.5
        d[seg] = m + (0.2 - m) * (2 * u - 1) ** 2
    peaks = M.cycle_peaks(d, dt)
    np.testing.assert_allclose(t[peaks], np.arange(1, 8) * 0.5, atol=0.021)
    g = M.gcsm(d, peaks)
    np.testing.assert_allclose(g, minima[1:7], atol=2e-3)
    cycles = M.recovery_cycles(d, peaks, n=51)
    assert cycles.shape == (len(peaks) - 1, 51)
    assert cycles[:, 0] == pytest.approx(cycles[:, -1], abs=0.02)  # peak to peak
    assert np.argmin(cycles.mean(0)) == pytest.approx(25, abs=2)


def test_com_cos_distance():
    d = M.com_cos_distance(np.array([[0.0, 0.0], [3.0, 4.0]]), np.zeros((2, 2)))
    np.testing.assert_allclose(d, [0.0, 5.0])
    with pytest.raises(ValueError, match="must both be"):
        M.com_cos_distance(np.zeros((3, 2)), np.zeros((3, 3)))


def _phase_plane(phase, n=2000, noise=0.02, seed=0):
    rng = np.random.default_rng(seed)
    s = np.sin(np.linspace(0, 20 * np.pi, n))
    left = 0.5 + 0.4 * s + noise * rng.normal(size=n)
    right = 0.5 + phase * 0.4 * s + noise * rng.normal(size=n)
    return left, right


def test_grf_pca_anti_phase_is_135_deg():
    left, right = _phase_plane(-1.0)
    res = M.grf_pca(left * 700, right * 700, body_weight=700)
    assert res.angle_deg == pytest.approx(135.0, abs=1.0)
    assert res.orientation_error_deg < 1.0 and res.eigen_ratio > 50
    np.testing.assert_allclose(res.centre, [0.5, 0.5], atol=0.01)


def test_grf_pca_in_phase_is_45_deg():
    res = M.grf_pca(*_phase_plane(+1.0))
    assert res.angle_deg == pytest.approx(45.0, abs=1.0)
    assert res.orientation_error_deg == pytest.approx(90.0, abs=1.0)


def test_grf_pca_round_cloud_has_ratio_near_one():
    rng = np.random.default_rng(3)
    res = M.grf_pca(rng.normal(size=5000), rng.normal(size=5000))
    assert res.eigen_ratio < 1.2


# ------------------------------------------------------------------------ gait --
def _gait(kind: str, seconds: float = 8.0, dt: float = 0.02) -> np.ndarray:
    """Synthetic foot contact (T, 2): a walk (0.8 s cycle, 60 % stance per foot, feet half a
    cycle apart), a hop (both feet together, 0.4 s cycle, half of it airborne), a shuffle
    (both feet always loaded)."""
    i = np.arange(int(round(seconds / dt)))          # samples; 40 per 0.8 s cycle at 50 Hz
    if kind == "walk":
        return np.stack([i % 40 < 24, (i + 20) % 40 < 24], axis=1)
    if kind == "hop":
        on = i % 20 < 10
        return np.stack([on, on], axis=1)
    if kind == "shuffle":
        return np.ones((len(i), 2), bool)
    raise ValueError(kind)


@pytest.mark.parametrize("kind, flight, double, rate", [
    ("walk", 0.0, 0.2, 1.25), ("hop", 0.5, 0.5, 2.5), ("shuffle", 0.0, 1.0, 0.0)])
def test_gait_figures_on_synthetic_contact(kind, flight, double, rate):
    c = _gait(kind)
    assert M.flight_fraction(c) == pytest.approx(flight, abs=1e-9)
    assert M.double_support_fraction(c) == pytest.approx(double, abs=1e-9)
    assert M.touchdown_rate(c, 0.02, periodic=True) == pytest.approx(rate, abs=1e-9)


def test_touchdowns_ignore_one_sample_chatter_but_count_short_hops():
    c = _gait("walk")
    chatter = c.copy()
    chatter[np.flatnonzero(c[:, 0])[5::24], 0] = False  # a one-sample dropout in each stance
    assert M.touchdown_rate(chatter, 0.02) == pytest.approx(M.touchdown_rate(c, 0.02))
    hop = c.copy()
    first = np.flatnonzero(c[:, 0])[5::24]
    hop[first, 0] = hop[first + 1, 0] = False      # a 40 ms lift: a landing of its own
    assert M.touchdowns(hop)[0] > M.touchdowns(c)[0]
    with pytest.raises(ValueError, match="min_off"):
        M.touchdowns(c, min_off=0)


def test_foot_contact_threshold_and_nan():
    c = M.foot_contact(np.array([[10.0, 100.0], [np.nan, 60.0]]), body_weight=1000.0)
    np.testing.assert_array_equal(c, [[False, True], [False, True]])


def test_grf_pca_drops_flight_samples():
    """Anti-phase loads plus flight samples at (0, 0): kept, they tilt the ellipse toward
    the in-phase diagonal; dropped, the 135 deg axis is found (the old behaviour kept them)."""
    s = np.linspace(0, 1, 400)
    loads = np.stack([s, 1 - s], axis=1) * 700 + np.random.default_rng(0).normal(0, 5, (400, 2))
    grf = np.vstack([loads, np.zeros((300, 2))])
    kept = M.grf_pca(grf[:, 0], grf[:, 1], 700.0)
    pca, dropped = M.grf_pca_contact(grf, 700.0)
    assert dropped == 300
    assert pca.orientation_error_deg < 2.0 < 20.0 < kept.orientation_error_deg
    result = {"valid": np.ones((1, 700), bool), "grf_z": grf[None], "body_weight": np.asarray(700.0)}
    assert M.scenario_grf_pca(result).orientation_error_deg == pytest.approx(pca.orientation_error_deg)
    assert M.scenario_grf_pca_dropped(result)[1] == 300




def test_acceleration_is_exact_on_a_parabola():
    """x = 1.5 t^2, y = 3 t (sampled at 50 Hz): the second difference gives 3 and 0 m/s^2 exactly, two samples fewer."""
    t = np.arange(50) * 0.02
    acc = M.acceleration(np.stack([1.5 * t ** 2, 3 * t], axis=1), 0.02)
    assert acc.shape == (48, 2)
    np.testing.assert_allclose(acc, np.tile([3.0, 0.0], (48, 1)), atol=1e-9)


def test_band_power_splits_known_sines_by_their_power():
    """2 Hz at amplitude 1 and 6 Hz at 0.5 (whole cycles in 10 s at 50 Hz): power 1 : 0.25, so 0.8 and
    0.2 of it in the bands around them, none elsewhere; columns add; a constant is removed first."""
    dt, t = 0.02, np.arange(500) * 0.02
    x = 3.0 + np.sin(2 * np.pi * 2 * t) + 0.5 * np.sin(2 * np.pi * 6 * t)
    share = M.band_power(x, dt, [0, 1, 4, 8, 25.1])
    assert np.allclose(share, [0, 0.8, 0.2, 0], atol=1e-12)
    both = M.band_power(np.stack([np.sin(2 * np.pi * 2 * t), np.sin(2 * np.pi * 6 * t)], axis=1), dt, [0, 4, 25.1])
    assert np.allclose(both, [0.5, 0.5], atol=1e-12)
    assert np.isnan(M.band_power(np.ones(10), dt, [0, 25])).all()  # no power at all
    for bad in ([1], [2, 1], [-1, 2]):
        with pytest.raises(ValueError, match="edges"):
            M.band_power(x, dt, bad)
    with pytest.raises(ValueError, match="dt > 0"):
        M.band_power(x, 0.0, [0, 1])
