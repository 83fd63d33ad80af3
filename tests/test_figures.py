"""husls_lib.figures: each figure renders from a small synthetic input."""
import matplotlib

matplotlib.use("Agg")
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from husls_lib import figures  # noqa: E402


def test_training_curves_from_a_synthetic_log(tmp_path):
    steps = np.arange(1, 11) * 1000.0
    log = {"env_steps": steps, "mean_episode_return": np.log(steps), "mean_episode_length": steps / 100}
    fig = figures.training_curves({"run": log}, boundaries=[4000, 8000], path=tmp_path / "tc")
    assert (tmp_path / "tc.png").stat().st_size > 1000 and (tmp_path / "tc.pdf").exists()
    ax = fig.axes[0]
    np.testing.assert_allclose(ax.lines[0].get_ydata(), np.log(steps))
    assert sum(1 for line in ax.lines if line.get_linestyle() == "--") == 2
    with pytest.raises(ValueError, match="at least one log"):
        figures.training_curves({})


def synthetic_result(name: str, seeds: int = 2, seconds: float = 4.0, dt: float = 0.02,
                     wobble: float = 0.0, grf_phase: float = -1.0, seed: int = 0) -> dict:
    """A walking-like recording in the layout of husls_lib.scenarios (no simulation)."""
    rng = np.random.default_rng(seed)
    n = int(seconds / dt)
    t = np.arange(1, n + 1) * dt
    bw = 700.0
    out = {k: [] for k in ("time", "com", "cos", "d_xy", "phase", "contact", "grf_z", "base_pos",
                           "base_quat", "sl_q", "sl_tau", "tau", "qpos", "valid")}
    for s in range(seeds):
        step = np.floor(t / 0.4).astype(int)
        side = np.where(step % 2 == 0, 1.0, -1.0)
        com = np.stack([t, 0.03 * np.sin(np.pi * t / 0.4) + wobble * rng.normal(size=n),
                        np.full(n, 0.9)], 1)
        cos = np.stack([0.4 * step + 0.2, 0.2 * side, np.zeros(n)], 1)
        s_ = np.sin(np.pi * t / 0.4)
        grf = bw * np.stack([0.5 + 0.5 * s_, 0.5 + grf_phase * 0.5 * s_], 1) + rng.normal(0, 5, (n, 2))
        phase = np.where((grf > 35).all(1), 3, np.where(grf[:, 0] > 35, 1, 2))
        out["time"].append(t)
        out["com"].append(com)
        out["cos"].append(cos)
        out["d_xy"].append(com[:, :2] - cos[:, :2])
        out["phase"].append(phase)
        out["contact"].append(np.stack([phase % 2 == 1, phase >= 2], 1))
        out["grf_z"].append(grf)
        out["base_pos"].append(com)
        out["base_quat"].append(np.tile([1.0, 0, 0, 0], (n, 1)))
        sl = np.full((n, 14), np.nan) if name == "baseline" else 0.3 * np.sin(np.pi * t / 0.4)[:, None] * np.ones(14)
        out["sl_q"].append(sl)
        out["sl_tau"].append(sl * 10)
        out["tau"].append(rng.normal(0, 20, (n, 3)))
        out["qpos"].append(np.zeros((n, 4)))
        out["valid"].append(np.ones(n, bool))
    res = {k: np.stack(v) for k, v in out.items()}
    res.update(body_weight=np.asarray(bw), fell=np.zeros(seeds, bool),
               meta={"scenario": name, "actuators": ["left_knee", "torso", "sl_left_joint_1"]})
    return res


@pytest.fixture(scope="module")
def results():
    return {"baseline": synthetic_result("baseline"),
            "static_reach": synthetic_result("static_reach", wobble=0.02, grf_phase=-0.8, seed=1),
            "neutral_balanced": synthetic_result("neutral_balanced", wobble=0.005, grf_phase=-0.95, seed=2)}


def test_com_trajectories_show_dtw(results, tmp_path):
    fig = figures.com_trajectories(results, path=tmp_path / "com")
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels[0] == "Baseline walking" and "DTW" in labels[1] and "DTW" in labels[2]
    static, dynamic = (float(lbl.split("DTW ")[1].rstrip(")")) for lbl in labels[1:])
    assert static > dynamic > 0  # more wobble, larger DTW
    assert (tmp_path / "com.png").exists()


def test_com_cos_and_stability_figures(results, tmp_path):
    fig = figures.com_cos_distance_time(results, path=tmp_path / "d")
    assert len(fig.axes) == 3
    shaded = [any(c.get_label() == "double support" for c in ax.collections) for ax in fig.axes]
    assert shaded == [True] * 3  # every cell's double support, not the baseline's alone
    fig = figures.stability_analysis(results, path=tmp_path / "gcsm")
    assert len(fig.axes[1].lines) == 3 and (tmp_path / "gcsm.pdf").exists()


def test_grf_phase_plane_titles_the_orientation_error(results):
    fig = figures.grf_phase_plane(results)
    titles = [ax.get_title() for ax in fig.axes]
    errors = [float(t.split("error ")[1].split("°")[0]) for t in titles]
    assert errors[0] < 1.0  # perfect anti-phase baseline
    assert errors[1] > errors[2]  # less anti-phase, larger error


def test_sl_joints_and_torque_demand(results):
    fig = figures.sl_joint_angles(results["neutral_balanced"])
    assert len(fig.axes[0].lines) == 4
    with pytest.raises(ValueError, match="no SL joints"):
        figures.sl_joint_angles(results["baseline"])
    fig = figures.torque_demand(results, {"left_knee": 300.0, "torso": 200.0, "sl_left_joint_1": 32.0})
    heights = [p.get_height() for p in fig.axes[0].patches]
    assert len(heights) == 9 and max(heights) > 1.0  # the 32 N m Kinova joint exceeds its limit
    with pytest.raises(ValueError, match="lack scenario 'baseline'"):
        figures.com_trajectories({"static_reach": results["static_reach"]})


def test_factorial_figure_draws_each_cell_with_its_ci(tmp_path):
    table = {"dtw": {"static_reach": {"median": 2.0, "ci_low": 1.5, "ci_high": 2.5},
                     "neutral": {"median": 1.0, "ci_low": 0.8, "ci_high": 1.3}},
             "gcsm": {"baseline": {"median": 0.03, "ci_low": float("nan"), "ci_high": float("nan")}}}
    fig = figures.factorial(table, path=tmp_path / "fac")
    assert (tmp_path / "fac.png").stat().st_size > 1000
    ys = [c.lines[0].get_ydata()[0] for c in fig.axes[0].containers]
    assert sorted(ys) == [1.0, 2.0]
    with pytest.raises(ValueError, match="at least one metric"):
        figures.factorial({})
