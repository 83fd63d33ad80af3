"""husls_lib.scenarios: trials record every field; falls are kept and flagged; files."""
import jax
import mujoco
import numpy as np
import pytest

from husls_lib import scenarios as S
from husls_lib.env import EnvConfig, WalkEnv, observation, readings

CFG = S.ScenarioConfig(duration=0.4, seeds=(0, 3))


@pytest.fixture(scope="module")
def results():
    return {name: S.run_scenario(name, lambda obs: np.zeros(11), CFG, progress=False)
            for name in S.SCENARIOS}


def test_every_field_is_recorded(results):
    for name, res in results.items():
        n = int(round(CFG.duration / 0.02))
        assert set(S.FIELDS) <= set(res)
        assert res["com"].shape == (2, n, 3) and res["d_xy"].shape == (2, n, 2)
        assert res["grf_z"].shape == (2, n, 2) and res["sl_q"].shape == (2, n, 14)
        assert res["tau"].shape[:2] == (2, n)
        v = res["valid"]
        assert v[:, 0].all()
        assert np.isfinite(res["com"][v]).all() and np.isfinite(res["tau"][v]).all()
        # invalid samples (after a fall) are NaN, never silently filled
        assert np.isnan(res["com"][~v]).all()
        assert (res["fell"] == (res["fall_step"] >= 0)).all()
        if name == "baseline":
            assert np.isnan(res["sl_q"]).all()
        else:
            assert np.isfinite(res["sl_tau"][v]).all()


def test_same_start_phase_per_seed_across_scenarios(results):
    frames = [tuple(r["start_frame"]) for r in results.values()]
    assert len(set(frames)) == 1 and frames[0] == tuple(S.start_frame(s, 40) for s in CFG.seeds)


def test_grf_supports_the_robot_at_the_start(results):
    res = results["static"]
    early = res["grf_z"][:, 2:12].sum(-1) / res["body_weight"]  # 40-240 ms, still upright
    assert np.all(early.mean(1) > 0.6) and np.all(early.mean(1) < 1.4)


def test_save_and_load(tmp_path, results):
    path = S.save_results(results["dynamic"], tmp_path / "dynamic.npz", policy="zero-action")
    back = S.load_results(path)
    assert back["meta"]["scenario"] == "dynamic" and back["meta"]["policy"] == "zero-action"
    assert back["meta"]["balancer"]["gain"] == CFG.balance.gain
    np.testing.assert_array_equal(back["d_xy"], results["dynamic"]["d_xy"])
    with np.load(path, allow_pickle=False) as z:
        assert "meta" in z.files
    np.savez(tmp_path / "bad.npz", x=np.zeros(2))
    with pytest.raises(ValueError, match="lacks fields"):
        S.load_results(tmp_path / "bad.npz")
    with pytest.raises(FileNotFoundError, match="husls_lib.scenarios"):
        S.load_results(tmp_path / "none.npz")


def test_bad_scenario():
    with pytest.raises(ValueError, match="unknown scenario 'flying'"):
        S.run_trial("flying", lambda o: np.zeros(11), 0, CFG)
    with pytest.raises(ValueError, match="duration"):
        S.ScenarioConfig(duration=0).validated()


def test_native_observation_equals_the_mjx_env():
    """The scenarios' native-MuJoCo observation is the training env's observation."""
    env = WalkEnv(EnvConfig(variant="sl", sl_mass=22.0, pose="neutral"))
    state = jax.jit(env.reset)(jax.random.PRNGKey(5))
    d = state.pipeline_state
    data = mujoco.MjData(env.robot.model)
    data.qpos[:], data.qvel[:] = np.asarray(d.qpos), np.asarray(d.qvel)
    mujoco.mj_forward(env.robot.model, data)
    r = readings(env.robot.model, data)
    ours = observation(env, r, int(state.info["frame0"]), np.zeros(11), float(state.info["sl_mass"]), np)
    np.testing.assert_allclose(ours, np.asarray(state.obs), atol=2e-5)


def test_gain_sweep_states_its_objective_and_picks_the_lowest_mean_d():
    zero = lambda obs: np.zeros(11)  # noqa: E731
    out = S.gain_sweep(zero, gains=(0.0, 1.0), cfg=S.ScenarioConfig(duration=0.3, seeds=(0,)),
                       progress=False)
    assert "CoM-CoS" in out["objective"] and [r["gain"] for r in out["rows"]] == [0.0, 1.0]
    ok = [r for r in out["rows"] if r["falls"] == 0]
    if ok:
        assert out["best_gain"] == min(ok, key=lambda r: r["mean_d_m"])["gain"]
    assert all(np.isfinite(r["mean_d_m"]) for r in out["rows"])
    with pytest.raises(ValueError, match="gains"):
        S.gain_sweep(zero, gains=(-1.0,))


def test_write_gain_sweep_json(tmp_path):
    import json

    zero = lambda obs: np.zeros(11)  # noqa: E731
    cfg = S.ScenarioConfig(duration=0.2, seeds=(0,))
    out = S.write_gain_sweep(zero, (0.0, 0.5), cfg, tmp_path / S.SWEEP_FILE, policy_path="zero", progress=False)
    back = json.loads((tmp_path / S.SWEEP_FILE).read_text())
    assert back["rows"] == out["rows"] and back["policy"] == "zero" and back["seeds"] == [0]
    assert back["command"].startswith("python -m husls_lib.scenarios --sweep") and "--gains 0 0.5" in back["command"]
    assert back["default_gain"] == cfg.balance.gain and back["best_gain"] in (0.0, 0.5, None)
