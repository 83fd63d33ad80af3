"""husls_lib.evaluate: per-episode numbers on known paths, conditions, end to end."""
import json

import numpy as np
import pytest

from husls_lib import constants as C
from husls_lib import evaluate as EV
from husls_lib import quat as Q
from husls_lib import train as T

CFG = EV.EvalConfig(episodes=3, duration=0.4)


def _path(yaw_rate=0.0, lateral=0.0, speed=1.0, n=501):
    """A synthetic root path: reference along +x at 1 m/s, robot at ``speed`` with drift."""
    t = np.arange(n) * C.CONTROL_DT
    ref = np.zeros((1, n, 18))
    ref[0, :, 0] = t
    ref[0, :, 3] = 1.0
    qpos = np.zeros((1, n, 32))
    qpos[0, :, 0] = speed * t
    qpos[0, :, 1] = lateral * t / t[-1]
    qpos[0, :, 3:7] = Q.from_euler_xyz(0.0 * t, 0.0 * t, yaw_rate * t)
    return {"qpos": qpos, "ref_qpos": ref, "alive": np.ones((1, n), bool), "qadr": np.arange(18)}


def test_straight_path_at_reference_speed_passes():
    s = EV.episode_stats(_path())
    row = EV.summarize(s, "baseline")
    assert row["speed_error"] == pytest.approx(0.0, abs=1e-9)
    assert row["max_heading_change_deg"] == pytest.approx(0.0, abs=1e-6)
    assert row["max_lateral_drift_m"] == pytest.approx(0.0, abs=1e-9)
    assert row["meets_bar"]


def test_turning_drifting_slow_path_fails_each_bar():
    s = EV.episode_stats(_path(yaw_rate=np.radians(3.0), lateral=2.0, speed=0.5))
    row = EV.summarize(s, "baseline")
    assert row["max_heading_change_deg"] == pytest.approx(30.0, rel=1e-3)
    assert row["max_lateral_drift_m"] == pytest.approx(2.0, rel=1e-6)
    assert row["speed_error"] == pytest.approx(0.5, rel=1e-6)
    assert not any(row["pass"][k] for k in ("speed", "heading", "drift"))


def test_fallen_episode_counts_against_survival():
    run = _path()
    run["alive"][0, 100:] = False
    s = EV.episode_stats(run)
    assert not s["completed"][0] and s["fall_time_s"][0] == pytest.approx(2.0)
    row = EV.summarize(s, "baseline")
    assert row["completed_fraction"] == 0.0 and not row["meets_bar"]


def test_bad_condition_and_config():
    with pytest.raises(ValueError, match="unknown condition 'moon'"):
        EV.run_episodes(lambda o: o[..., :11] * 0, "moon", CFG)
    with pytest.raises(ValueError, match="episodes"):
        EV.EvalConfig(episodes=0).validated()
    with pytest.raises(FileNotFoundError, match="run.json"):
        EV.policy_variant("/nonexistent/policy")


def test_zero_policy_episodes_have_the_right_shapes():
    run = EV.run_episodes(lambda o: o[..., :11] * 0.0, "static_reach", CFG)
    assert run["qpos"].shape == (3, 21, 32) and run["alive"].shape == (3, 21)
    assert ((run["sl_mass"] >= 19.0) & (run["sl_mass"] <= 30.0)).all()
    assert len(set(run["frame0"].tolist())) > 1  # random reference phases
    np.testing.assert_allclose(run["qpos"][:, 0, :2], run["ref_qpos"][:, 0, :2], atol=1e-5)


def test_evaluate_end_to_end_on_a_smoke_policy(tmp_path):
    T.train("smoke", "baseline", tmp_path, progress=False)
    result = EV.evaluate(tmp_path, CFG, progress=False)
    saved = json.loads((tmp_path / EV.EVAL_NAME).read_text())
    assert saved["variant"] == "baseline" and [r["condition"] for r in saved["conditions"]] == ["baseline"]
    assert 0 <= result["conditions"][0]["completed_fraction"] <= 1
    assert (tmp_path / EV.VIDEO_NAME).stat().st_size > 1000
    assert "baseline" in EV.format_table(result["conditions"])
