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
