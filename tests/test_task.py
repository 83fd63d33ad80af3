"""husls_lib.task: the walking task shared by the env, the evaluation and the scenario trials.

``tests/data/rollout_fixture.npz`` was recorded by ``tools/record_rollout_fixture.py`` before
the task was shared (git 9c23fda): the shipped policies' actions on a fixed observation batch,
and a fixed seed's trajectory through each former rollout loop (the env rollout, evaluate's
episode loop, the scenario trial loop). The refactored code must give the same.
"""
import jax
import numpy as np
import pytest

from husls_lib import constants as C
from husls_lib import evaluate as E
from husls_lib import walking_bar as WB
from husls_lib import paths as P
from husls_lib import scenarios as S
from husls_lib import task as TK
from husls_lib.env import EnvConfig, WalkEnv, make_batched_rollout
from husls_lib.reference import load_default
from husls_lib.policy_files import load_policy

FIXTURE = P.ROOT / "tests" / "data" / "rollout_fixture.npz"
CASES = {"baseline": ("baseline", "baseline", "baseline"),  # policy -> (variant, condition, scenario)
         "curriculum": ("sl", "static_reach", "static_reach_balanced")}


@pytest.fixture(scope="module")
def fixture():
    with np.load(FIXTURE, allow_pickle=False) as z:
        return {k: z[k] for k in z.files}


@pytest.fixture(scope="module")
def sl():
    from husls_lib.robot import build_robot

    return build_robot("sl")


@pytest.fixture(scope="module")
def policies():
    return {name: load_policy(P.POLICIES_DIR / name) for name in CASES}


def test_observation_size_comes_from_the_block_table():
    assert TK.observation_size("baseline") == 59 and TK.observation_size("sl") == 88
    assert TK.observation_size("sl") - TK.observation_size("baseline") == sum(
        b.size for b in TK.OBSERVATION_BLOCKS if b.sl_only)
    for b in TK.OBSERVATION_BLOCKS:  # the module docstring is generated from the table
        assert b.name in TK.__doc__
    with pytest.raises(ValueError, match="unknown variant 'hexapod'"):
        TK.observation_size("hexapod")


@pytest.mark.parametrize("name", list(CASES))
def test_shipped_policies_act_as_before(name, fixture, policies):
    """Identical actions on the recorded observation batch (float32 network)."""
    actions = np.asarray(policies[name](fixture[f"{name}/obs"]))
    np.testing.assert_array_equal(actions, fixture[f"{name}/actions"])


@pytest.mark.parametrize("name", list(CASES))
def test_shared_rollout_gives_the_former_loops_trajectories(name, fixture, policies):
    variant, condition, scenario = CASES[name]
    steps = int(fixture["steps"])
    pose = WB.condition_spec(condition)[1]
    # the env rollout (observations included) ...
    run = make_batched_rollout(WalkEnv(EnvConfig(variant=variant, pose=pose)), policies[name], steps)
    r = run(jax.random.PRNGKey(0)[None])
    np.testing.assert_allclose(r["qpos"][0], fixture[f"{name}/env_qpos"], atol=1e-5)
    np.testing.assert_allclose(r["obs"][0], fixture[f"{name}/obs"], atol=1e-4)
    np.testing.assert_allclose(r["reward"][0], fixture[f"{name}/env_reward"], atol=1e-5)
    # ... evaluate's episodes, now on the same rollout ...
    ev = E.run_env_episodes(policies[name], condition, WB.EvalConfig(episodes=1, duration=steps * C.CONTROL_DT,
                                                                     cross_physics=(), trial_scheme="draw"), batch=1)
    np.testing.assert_allclose(ev["qpos"][0], fixture[f"{name}/evaluate_qpos"], atol=1e-5)
    # ... and the scenario trial, on the task
    tr = S.run_trial(scenario, policies[name], 0, S.ScenarioConfig(duration=steps * C.CONTROL_DT))
    np.testing.assert_allclose(tr["qpos"], fixture[f"{name}/trial_qpos"], atol=1e-9)
    np.testing.assert_allclose(tr["sl_target"], fixture[f"{name}/trial_sl_target"], atol=1e-9)


def test_numpy_and_jax_task_agree(sl):
    import jax.numpy as jnp

    task = TK.WalkTask(sl, load_default())
    arm = np.linspace(-0.2, 0.2, 14)
    qn, vn = task.initial_state(7, arm, np)
    qj, vj = task.initial_state(7, jnp.asarray(arm), jnp)
    np.testing.assert_allclose(qn, qj, atol=1e-6)
    np.testing.assert_allclose(vn, vj, atol=1e-6)
    a = np.full(11, 0.5)
    cn = task.ctrl(7, a, arm, np)
    np.testing.assert_allclose(cn, task.ctrl(7, jnp.asarray(a), jnp.asarray(arm), jnp), atol=1e-6)
    # the control law: reference of the next frame plus the scaled residual; the arms from the hook
    np.testing.assert_allclose(cn[sl.idx.ctrl_policy], load_default().frame(8)["qpos"][7:] + 0.3 * a)
    np.testing.assert_array_equal(cn[sl.idx.ctrl_arm], arm)
    r = {"qpos": qn, "qvel": vn}
    on = task.observe(r, 7, a, 25.0, np)
    assert on.shape == (task.observation_size,) and on[-1] == pytest.approx(25.0 / TK.SL_MASS_OBS_SCALE)
    np.testing.assert_allclose(on, task.observe({"qpos": jnp.asarray(qn), "qvel": jnp.asarray(vn)}, 7,
                                                jnp.asarray(a), 25.0, jnp), atol=1e-5)


def test_observe_concatenates_the_block_rows(sl):
    """Each row's read gives its size, observe() is their concatenation in table order, and a
    new row (one entry) reaches the observation and its size."""
    task = TK.WalkTask(sl, load_default())
    qpos, qvel = task.initial_state(3, np.linspace(-0.2, 0.2, 14), np)
    s = TK.ObsInputs(qpos, qvel, 3, np.full(11, 0.1), 22.0)
    parts = [b.read(task, s, np) for b in TK.observation_blocks("sl")]
    assert [len(p) for p in parts] == [b.size for b in TK.observation_blocks("sl")]
    np.testing.assert_array_equal(task.observe({"qpos": qpos, "qvel": qvel}, 3, np.full(11, 0.1), 22.0, np),
                                  np.concatenate(parts))
    extra = TK.ObsBlock("pelvis height twice", 1, "m", lambda t, s, xp: 2 * s.qpos[2:3])
    old = TK.OBSERVATION_BLOCKS
    try:
        TK.OBSERVATION_BLOCKS = old + (extra,)
        assert TK.observation_size("baseline") == 60
        on = task.observe({"qpos": qpos, "qvel": qvel}, 3, np.full(11, 0.1), 22.0, np)
        assert len(on) == 89 and on[-1] == 2 * qpos[2]
    finally:
        TK.OBSERVATION_BLOCKS = old


def test_trial_arm_hook_sets_the_arm_targets():
    """Any arm-target source plugs into the trial loop; its targets reach the servos."""
    target = S.arm_pose("neutral") + 0.1
    policy = lambda obs: np.zeros(11)  # noqa: E731
    trial = S.Trial("neutral", policy, 0, S.ScenarioConfig(duration=0.1), arm_hook=lambda tr: target)
    trial.step()
    np.testing.assert_array_equal(trial.data.ctrl[trial.robot.idx.ctrl_arm], target)
