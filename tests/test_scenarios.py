"""husls_lib.scenarios: trials record every field; falls are kept and flagged; files."""
import jax
import mujoco
import numpy as np
import pytest

from husls_lib import recording as R
from husls_lib import scenarios as S
from husls_lib import feasible as FE
from husls_lib import task as TK
from husls_lib.env import EnvConfig, WalkEnv
from husls_lib.native import readings

CFG = S.ScenarioConfig(duration=0.4, seeds=(0, 3))


@pytest.fixture(scope="module")
def results():
    return {name: S.run_scenario(name, lambda obs: np.zeros(11), CFG, progress=False)
            for name in S.SCENARIOS}


def test_every_field_is_recorded(results):
    for name, res in results.items():
        n = int(round(CFG.duration / 0.02))
        assert set(R.FIELDS) <= set(res)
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
    assert len(set(frames)) == 1 and frames[0] == tuple(TK.start_frame(s, 40) for s in CFG.seeds)


def test_grf_supports_the_robot_at_the_start(results):
    res = results["static_reach"]
    early = res["grf_z"][:, 2:12].sum(-1) / res["body_weight"]  # 40-240 ms, still upright
    assert np.all(early.mean(1) > 0.6) and np.all(early.mean(1) < 1.4)


def test_save_and_load(tmp_path, results):
    path = R.save_results(results["neutral_balanced"], tmp_path / "nb.npz", policy="zero-action")
    back = R.load_results(path)
    assert back["meta"]["scenario"] == "neutral_balanced" and back["meta"]["policy"] == "zero-action"
    assert back["meta"]["thesis_name"] == "dynamic" and back["meta"]["balancer"]["gain"] == CFG.balance.gain
    np.testing.assert_array_equal(back["d_xy"], R.as_stored(results["neutral_balanced"])["d_xy"])
    with np.load(path, allow_pickle=False) as z:
        assert "meta" in z.files
    np.savez(tmp_path / "bad.npz", x=np.zeros(2))
    with pytest.raises(ValueError, match="lacks fields"):
        R.load_results(tmp_path / "bad.npz")
    with pytest.raises(FileNotFoundError, match="husls_lib.scenarios"):
        R.load_results(tmp_path / "none.npz")


def test_bad_scenario():
    with pytest.raises(ValueError, match="unknown scenario 'flying'"):
        S.run_trial("flying", lambda o: np.zeros(11), 0, CFG)
    with pytest.raises(ValueError, match="the thesis's 'dynamic' is 'neutral_balanced'"):
        S.get_scenario("dynamic")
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
    ours = env.task.observe(r, int(state.info["frame0"]), np.zeros(11), float(state.info["sl_mass"]), np)
    np.testing.assert_allclose(ours, np.asarray(state.obs), atol=2e-5)


def test_table_is_a_factorial_with_the_thesis_cells():
    t = S.SCENARIO_TABLE
    assert S.THESIS_SCENARIOS == {"baseline": "baseline", "static": "static_reach", "dynamic": "neutral_balanced"}
    cells = {(t[c].pose, t[c].balancer) for c in S.SCENARIOS if t[c].variant == "sl"}
    assert cells == {("static_reach", False), ("static_reach", True), ("neutral", False), ("neutral", True)}
    assert all(t[c].policy == "curriculum" for c in S.SCENARIOS if t[c].variant == "sl")


def test_balancer_only_in_balanced_cells_and_around_their_pose(results):
    for name, res in results.items():
        moved = np.nanmax(np.abs(res["sl_target"] - res["sl_target"][:, :1]), initial=0.0)
        if S.SCENARIO_TABLE[name].balancer:
            assert res["meta"]["balancer"] is not None
        else:
            assert res["meta"]["balancer"] is None and (name == "baseline" or moved == 0.0)


def test_nan_policy_output_ends_the_trial_like_a_fall():
    out = S.run_trial("neutral", lambda obs: np.full(11, np.nan), 0, CFG)
    assert out["fell"] and out["fall_step"] == 0 and not out["valid"].any()


def test_sweep_states_its_objective_and_tests_against_off():
    zero = lambda obs: np.zeros(11)  # noqa: E731
    out = S.gain_sweep(zero, variants=["thesis", "lateral"], gains=(1.0,),
                       cfg=S.ScenarioConfig(duration=0.6, seeds=(100, 101)), progress=False)
    assert "stated before the sweep" in out["objective"] and "Wilcoxon" in out["objective"]
    assert [(r["variant"], r["gain"]) for r in out["rows"]] == [("off", 0.0), ("thesis", 1.0), ("lateral", 1.0)]
    assert all(len(r["gcsm_per_trial"]) == 2 for r in out["rows"])
    if out["best"] is not None:
        assert out["best"]["helps"] in (True, False)
    with pytest.raises(ValueError, match="gains"):
        S.sweep_settings(gains=(-1.0,))
    with pytest.raises(ValueError, match="unknown balancer variants"):
        S.sweep_settings(["magic"])


def test_write_gain_sweep_json(tmp_path):
    import json

    zero = lambda obs: np.zeros(11)  # noqa: E731
    cfg = S.ScenarioConfig(duration=0.2, seeds=(100,))
    out = S.write_gain_sweep(zero, ["thesis"], (0.5,), cfg, tmp_path / S.SWEEP_FILE, policy_path="zero",
                             progress=False)
    back = json.loads((tmp_path / S.SWEEP_FILE).read_text())
    assert len(back["rows"]) == len(out["rows"]) == 2 and back["policy"] == "zero" and back["seeds"] == [100]
    assert back["command"].startswith("python -m husls_lib.scenarios ") and " --sweep" in back["command"] and "--gains 0.5" in back["command"]


def test_a_policy_of_the_other_variant_is_named():
    from husls_lib.policy_files import load_policy

    baseline = load_policy(S.P.POLICIES_DIR / "baseline")
    with pytest.raises(ValueError, match="does not take the 'sl' observation \\(88 values"):
        S.Trial("neutral", baseline, 0, S.ScenarioConfig(duration=0.1))
    with pytest.raises(ValueError, match="actions of shape \\(3,\\)"):
        S.Trial("baseline", lambda obs: np.zeros(3), 0, S.ScenarioConfig(duration=0.1))


def test_a_failing_later_scenario_leaves_earlier_files_alone(tmp_path, monkeypatch):
    import argparse

    (tmp_path / "baseline.npz").write_bytes(b"old")
    calls = []

    def fake_run(name, policy, cfg, **kw):
        calls.append(name)
        if len(calls) == 2:
            raise RuntimeError("the second scenario fails")
        return {"fell": np.zeros(1, bool), "meta": {}}

    monkeypatch.setattr(S, "run_scenario", fake_run)
    monkeypatch.setattr("husls_lib.policy_files.load_any", lambda path: None)
    args = S.ScenariosCommand(seeds=1, duration=0.2, workers=1)
    with pytest.raises(RuntimeError, match="second scenario"):
        S.run_scenarios(["baseline", "neutral"], args, S.ScenarioConfig(duration=0.2, seeds=(0,)), tmp_path)
    assert (tmp_path / "baseline.npz").read_bytes() == b"old"  # not replaced by the half-finished run
    assert sorted(p.name for p in tmp_path.iterdir()) == ["baseline.npz"]  # no staging folder left
    monkeypatch.setattr(S, "run_scenario", lambda name, policy, cfg, **kw: {"fell": np.zeros(1, bool), "meta": {}})
    S.run_scenarios(["baseline", "neutral"], args, S.ScenarioConfig(duration=0.2, seeds=(0,)), tmp_path)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["baseline.npz", "neutral.npz"]
    assert (tmp_path / "baseline.npz").read_bytes() != b"old"


@pytest.mark.parametrize("servo", S.SERVO_GAINS)
def test_balancer_at_zero_gain_is_balancer_off(servo):
    """A contrast changes one thing: every laden cell has the same arm servos, so the balanced
    cell at g = 0 gives the unbalanced cell's trajectories exactly (the shipped curriculum policy)."""
    import dataclasses

    from husls_lib.policy_files import POLICIES_DIR, load_policy

    policy = load_policy(POLICIES_DIR / "curriculum")
    cfg = S.ScenarioConfig(duration=1.0, seeds=(0, 5), servo_gains=servo)
    zero = dataclasses.replace(cfg, balance=dataclasses.replace(cfg.balance, gain=0.0))
    for pose in ("neutral", "static_reach"):
        off = S.run_scenario(pose, policy, cfg, progress=False)
        on0 = S.run_scenario(f"{pose}_balanced", policy, zero, progress=False)
        for k in ("com", "qpos", "tau", "sl_q", "grf_z"):
            np.testing.assert_array_equal(on0[k], off[k], err_msg=f"{pose} {k} ({servo})")
        assert off["meta"]["arm_servo_kp_kd"] == on0["meta"]["arm_servo_kp_kd"]
        assert off["meta"]["servo_gains"] == on0["meta"]["servo_gains"] == servo
        on = S.run_scenario(f"{pose}_balanced", policy, cfg, progress=False)  # the law does act
        assert not np.array_equal(on["sl_q"], off["sl_q"])
    kd = np.asarray(off["meta"]["arm_servo_kp_kd"][1])
    assert (np.allclose(kd[:4], 50.0) if servo == "model" else not np.allclose(kd[:4], 50.0))
    with pytest.raises(ValueError, match="servo_gains 'soft'"):
        S.ScenarioConfig(servo_gains="soft").validated()


def test_an_arm_hook_is_public_api():
    """A custom arm motion through run_scenario: holding the arms in the balanced cell gives the
    unbalanced cell exactly (the same servos); another hook moves them."""
    from husls_lib.policy_files import POLICIES_DIR, load_policy

    policy = load_policy(POLICIES_DIR / "curriculum")
    cfg = S.ScenarioConfig(duration=0.6, seeds=(1,))
    off = S.run_scenario("neutral", policy, cfg, progress=False)

    def hold(trial):
        return trial.data.ctrl[trial.robot.idx.ctrl_arm].copy()
    held = S.run_scenario("neutral_balanced", policy, cfg, progress=False, arm_hook=hold)
    np.testing.assert_array_equal(held["sl_q"], off["sl_q"])
    np.testing.assert_array_equal(held["com"], off["com"])

    def wave(trial):
        return hold(trial) + 0.05 * np.sin(trial.i * 0.2)
    moved = S.run_trial("neutral", policy, 1, cfg, arm_hook=wave)
    assert not np.allclose(moved["sl_q"][moved["valid"]], off["sl_q"][0][off["valid"][0]])


def test_trials_in_worker_processes_give_the_same_numbers():
    from husls_lib.policy_files import POLICIES_DIR

    cfg = S.ScenarioConfig(duration=0.4, seeds=(0, 1, 2))
    one = S.run_scenario("neutral", POLICIES_DIR / "curriculum", cfg, progress=False)
    two = S.run_scenario("neutral", POLICIES_DIR / "curriculum", cfg, progress=False, workers=2)
    for k in R.FIELDS + R.OPTIONAL_FIELDS + FE.LIMIT_FIELDS + ("fell", "start_frame"):
        np.testing.assert_array_equal(one[k], two[k], err_msg=k)
    assert one["meta"] == two["meta"]
    with pytest.raises(ValueError, match="workers > 1 or ray needs the policy as a folder"):
        S.run_scenario("neutral", lambda o: o, cfg, workers=2)


def test_the_scenarios_command_round_trips():
    from husls_lib import commands as CM

    cmd = S.ScenariosCommand(seeds=3, duration=2.5, scenarios=("neutral", "neutral_balanced"), controller="momentum",
                             hardware_limits=True, gain=0.05, workers=1, out="runs/results_x").validated()
    assert CM.parse_command(S.ScenariosCommand, cmd.command()) == cmd
    assert "--controller momentum" in cmd.command() and "--hardware-limits" in cmd.command()
    sweep = S.ScenariosCommand(sweep=True, gains=(0.02, 0.5), variants=("thesis",), workers=1)
    assert CM.parse_command(S.ScenariosCommand, sweep.command()) == sweep
    with pytest.raises(ValueError, match="gain nan"):
        S.ScenariosCommand(gain=float("nan")).validated()
