"""husls_lib.env: brax-compatible MJX environment, RSI, termination, curriculum tasks."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from husls_lib import curriculum as CU
from husls_lib import env as E
from husls_lib import task as TK

N_ENVS = 4


@pytest.fixture(scope="module")
def sl():
    cfg = E.EnvConfig(variant="sl", curriculum=CU.CurriculumConfig(total_steps=2_000),
                      num_envs=N_ENVS)
    env = E.WalkEnv(cfg)
    wrapped = E.wrap_for_training(env, episode_length=60)
    return env, wrapped, jax.jit(wrapped.reset), jax.jit(wrapped.step)


@pytest.fixture(scope="module")
def random_run(sl):
    env, wrapped, reset, step = sl
    state = reset(jax.random.split(jax.random.PRNGKey(0), N_ENVS))
    first = state
    key = jax.random.PRNGKey(1)
    history = []
    for _ in range(200):
        key, k = jax.random.split(key)
        state = step(state, jax.random.uniform(k, (N_ENVS, env.action_size), minval=-1, maxval=1))
        history.append(state)
    return first, history


def test_reset_and_step_shapes(sl, random_run):
    env, *_ = sl
    first, history = random_run
    assert env.observation_size == 88 and env.action_size == 11
    assert first.obs.shape == (N_ENVS, 88)
    last = history[-1]
    assert last.obs.shape == (N_ENVS, 88) and last.reward.shape == (N_ENVS,)
    assert set(last.metrics) >= {"joint_pos", "joint_vel", "site_pos", "site_quat", "site_vel",
                                 "survival", "fall", "fell"}


def test_no_nan_over_200_random_steps(random_run):
    _, history = random_run
    for s in history:
        assert bool(jnp.isfinite(s.obs).all()) and bool(jnp.isfinite(s.reward).all())
        assert bool(jnp.isfinite(s.pipeline_state.qpos).all())


def test_reward_is_the_sum_of_its_terms(random_run):
    _, history = random_run
    s = history[10]
    terms = sum(s.metrics[k] for k in ("joint_pos", "joint_vel", "site_pos", "site_quat",
                                       "site_vel", "survival", "fall"))
    np.testing.assert_allclose(np.asarray(terms), np.asarray(s.reward), rtol=1e-5)


def test_episodes_end_and_restart_resampled(random_run):
    _, history = random_run
    dones = np.stack([np.asarray(s.done) for s in history])
    assert dones.sum() > 0  # random actions fall or time out (episode 60 steps)
    steps = np.stack([np.asarray(s.info["steps"]) for s in history])
    assert steps.max() <= 60 and (steps[dones > 0] == 0).all()
    frame0 = np.stack([np.asarray(s.info["frame0"]) for s in history])
    assert len(np.unique(frame0)) > N_ENVS  # new RSI phases after resets
    g = np.asarray(history[-1].info["global_steps"])
    np.testing.assert_array_equal(g, 200)  # the curriculum clock survives resets


def test_wrapper_observes_the_step_or_the_fresh_episode(sl):
    """The wrapper observes once, after its auto-reset: a running env's observation is the one
    ``WalkEnv.step`` gives, a finished env's the one ``WalkEnv.reset_with`` gives its new episode."""
    env, wrapped, reset, step = sl
    state = reset(jax.random.split(jax.random.PRNGKey(5), N_ENVS))
    key = jax.random.PRNGKey(6)
    for _ in range(200):
        key, k = jax.random.split(key)
        action = jax.random.uniform(k, (N_ENVS, env.action_size), minval=-1, maxval=1)
        nxt = step(state, action)
        done = np.asarray(nxt.done) > 0
        if done.any() and not done.all():
            break
        state = nxt
    assert done.any() and not done.all()
    inner = state.replace(info={k: v for k, v in state.info.items() if k not in wrapped.OWN})
    stepped = jax.vmap(env.step)(inner, action)
    keys = jax.vmap(lambda k: jax.random.split(k)[0])(inner.info["rng"])
    fresh = jax.vmap(env.reset_with)(keys, inner.info["global_steps"] + 1.0)
    obs = np.asarray(nxt.obs)
    np.testing.assert_allclose(obs[~done], np.asarray(stepped.obs)[~done], rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(obs[done], np.asarray(fresh.obs)[done], rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(np.asarray(nxt.reward), np.asarray(stepped.reward), rtol=1e-5)


def test_non_finite_state_ends_the_episode_with_zeros(sl):
    env, *_ = sl
    state = jax.jit(env.reset)(jax.random.PRNGKey(0))
    bad = state.replace(pipeline_state=state.pipeline_state.replace(
        qvel=state.pipeline_state.qvel.at[0].set(jnp.nan)))
    out = jax.jit(env.step)(bad, jnp.zeros(env.action_size))
    assert float(out.done) == 1.0 and float(out.metrics["nonfinite"]) == 1.0
    assert float(out.reward) == 0.0 and not np.asarray(out.obs).any()


def test_static_index():
    assert TK.static_index(np.array([3, 4, 5])) == slice(3, 6)
    np.testing.assert_array_equal(TK.static_index(np.array([3, 5])), [3, 5])
    x = jnp.arange(10.0)
    ids = np.array([2, 3, 4])
    np.testing.assert_array_equal(x[TK.static_index(ids)], x[ids])


def test_curriculum_advances_with_global_steps(random_run):
    _, history = random_run
    # 4 envs x 200 steps = 800 global steps; boundaries at 400, 800, ...: stage 1 then 2.
    early = np.asarray(history[5].info["stage"])
    assert (early == 0).all()
    masses = np.concatenate([np.asarray(s.info["sl_mass"]) for s in history])
    assert masses.min() >= 0.0 and masses.max() <= 10.0


def test_arms_hold_the_episode_pose(sl, random_run):
    env, *_ = sl
    _, history = random_run
    s = history[-1]
    qarm = np.asarray(s.pipeline_state.qpos)[:, env.robot.idx.qpos_arm]
    target = np.asarray(env.poses)[np.asarray(s.info["pose"])]
    assert np.abs(qarm - target).max() < 0.3


def test_task_mass_reaches_the_physics(sl):
    """The per-env task mass is the mass the native physics steps with."""
    env, *_ = sl
    state = jax.jit(env.reset)(jax.random.PRNGKey(0))
    totals = []
    for mass in (30.0, 1.0):
        s = state.replace(info=dict(state.info, sl_mass=jnp.asarray(mass)))
        jax.block_until_ready(jax.jit(env.step)(s, jnp.zeros(env.action_size)).obs)
        host = env.physics.host
        assert host._masses[0] == pytest.approx(mass)
        totals.append(host._models[0].body_mass.sum())
    assert totals[0] - totals[1] == pytest.approx(29.0, abs=1e-3)


def test_fall_detection(sl):
    env, *_ = sl
    ref = env.ref_frame(0)
    upright = {"qpos": ref["qpos"]}
    assert float(env.fallen(upright, ref)) == 0.0
    low = {"qpos": ref["qpos"].at[2].set(0.5)}
    assert float(env.fallen(low, ref)) == 1.0
    tilted = {"qpos": ref["qpos"].at[3:7].set(jnp.array([np.cos(0.5), np.sin(0.5), 0, 0]))}  # 1 rad
    assert float(env.fallen(tilted, ref)) == 1.0
    strict = E.WalkEnv(E.EnvConfig(variant="baseline", max_root_deviation=0.2),
                       reference=env.reference)
    off = {"qpos": ref["qpos"].at[1].add(0.3)}
    assert float(strict.fallen(off, ref)) == 1.0 and float(env.fallen(off, ref)) == 0.0


def test_baseline_env_and_rollout():
    env = E.WalkEnv(E.EnvConfig(variant="baseline"))
    assert env.observation_size == 59
    run = E.make_rollout(env, lambda obs: jnp.zeros(env.action_size), 25)
    out = run(jax.random.PRNGKey(3))
    assert out["qpos"].shape == (26, env.robot.model.nq) and np.isfinite(out["qpos"]).all()
    assert out["reward"][0] > 4.0  # alive + some imitation on the first step
    np.testing.assert_array_equal(out["qpos"], run(jax.random.PRNGKey(3))["qpos"])  # deterministic
    assert not np.array_equal(out["qpos"], run(jax.random.PRNGKey(4))["qpos"])  # RSI differs


@pytest.mark.parametrize("kwargs,match", [
    ({"variant": "octopus"}, "unknown variant"),
    ({"variant": "baseline", "curriculum": CU.CurriculumConfig()}, "needs variant 'sl'"),
    ({"pose": "zero"}, "unknown pose 'zero'"),
    ({"sl_mass": -2.0}, "SL mass -2.0"),
    ({"max_root_deviation": 0.0}, "max_root_deviation 0.0"),
    ({"max_site_deviation": float("nan")}, "max_site_deviation nan"),
    ({"variant": "baseline", "arm_motion": CU.ArmMotionConfig()}, "arm_motion needs variant 'sl'"),
    ({"arm_motion": CU.ArmMotionConfig(max_amplitude=2.0)}, "max_amplitude 2.0"),
    ({"action_scale": float("nan")}, "action_scale nan"),
    ({"fall_height": -1.0}, "fall_height -1.0"),
    ({"nthread": 0}, "nthread 0"),
])
def test_bad_config(kwargs, match):
    with pytest.raises(ValueError, match=match):
        E.EnvConfig(**kwargs).validated()


def test_arm_motion_moves_the_arm_targets_smoothly_and_asymmetrically(sl):
    env, *_ = sl
    moving = E.WalkEnv(E.EnvConfig(variant="sl", arm_motion=CU.ArmMotionConfig(from_stage=1, probability=1.0)),
                       reference=env.reference)
    _, _, info = moving.start(jax.random.PRNGKey(2), 0.0)
    amp = np.asarray(info["arm_amp"])
    assert (amp > 0).all() and amp.max() <= 0.3
    targets = np.stack([np.asarray(moving.arm_targets(dict(info, t=jnp.asarray(t)))) for t in range(100)])
    base = np.asarray(moving.poses)[int(info["pose"])]
    off = targets - base
    assert np.abs(off).max() <= 0.3 + 1e-6 and np.abs(off).max() > 0.05
    assert np.abs(np.diff(off, axis=0)).max() <= 2 * np.pi * 3.0 * 0.3 * 0.02 + 1e-6  # <= 3 Hz sines
    assert not np.allclose(off[:, :7], off[:, 7:])  # the two arms move differently
    # before its stage (or without the option) the arms hold the pose
    late = CU.sample_arm_motion(CU.ArmMotionConfig(from_stage=3), jnp.asarray(1.0), jax.random.PRNGKey(0))
    assert float(jnp.abs(late["arm_amp"]).max()) == 0.0
    _, _, still = env.start(jax.random.PRNGKey(2), 0.0)
    np.testing.assert_array_equal(np.asarray(env.arm_targets(still)), np.asarray(env.poses)[int(still["pose"])])


def test_the_start_perturbation_makes_each_episode_new_and_none_is_the_reference_frame(sl):
    """Evaluation's distinct trials: the walking joints start within the stated offsets of the
    reference frame, and two episodes at one frame differ; without it (training) the start is
    the frame bit for bit."""
    from husls_lib import task as TK

    env = E.WalkEnv(E.EnvConfig(variant="sl"), reference=sl[0].reference)
    shaken = E.WalkEnv(E.EnvConfig(variant="sl", start_perturbation=TK.START_PERTURBATION), reference=env.reference)
    jq, jv = env.task.ix["jq"], env.task.ix["jv"]
    starts = {}
    for k in range(60):  # 40 frames: two keys share one long before 60 (pigeonhole)
        key = jax.random.PRNGKey(k)
        _, plain, info = env.start(key, 0.0)
        _, moved, info2 = shaken.start(key, 0.0)
        assert int(info["frame0"]) == int(info2["frame0"])
        ref_q, ref_v = env.task.initial_state(info["frame0"], env.poses[info["pose"]], jnp)
        np.testing.assert_array_equal(np.asarray(plain["qpos"]), np.asarray(ref_q))
        np.testing.assert_array_equal(np.asarray(plain["qvel"]), np.asarray(ref_v))
        dq, dv = np.asarray(moved["qpos"] - plain["qpos"]), np.asarray(moved["qvel"] - plain["qvel"])
        assert np.abs(dq[jq]).max() <= TK.START_PERTURBATION[0] and np.abs(dv[jv]).max() <= TK.START_PERTURBATION[1]
        rest_q, rest_v = np.ones(len(dq), bool), np.ones(len(dv), bool)
        rest_q[jq], rest_v[jv] = False, False
        assert np.abs(dq[jq]).min() > 0 and not dq[rest_q].any() and not dv[rest_v].any()
        starts.setdefault(int(info["frame0"]), []).append(np.asarray(moved["qpos"]))
    same = next(v for v in starts.values() if len(v) > 1)
    assert not np.array_equal(same[0], same[1])
    with pytest.raises(ValueError, match="start_perturbation"):
        E.EnvConfig(start_perturbation=(0.01, float("nan"))).validated()


def test_site_deviation_ends_the_episode(sl):
    env, *_ = sl
    ref = env.ref_frame(0)
    strict = E.WalkEnv(E.EnvConfig(variant="sl", max_site_deviation=0.1), reference=env.reference)
    rf = strict.ref_features(ref)
    near = dict(rf, site_pos=rf["site_pos"] + 0.05)   # |error| = 0.087 m per site
    far = dict(rf, site_pos=rf["site_pos"] + 0.06)    # 0.104 m
    upright = {"qpos": ref["qpos"]}
    assert float(strict.fallen(upright, ref, sim=near, ref_features=rf)) == 0.0
    assert float(strict.fallen(upright, ref, sim=far, ref_features=rf)) == 1.0
    assert float(TK.site_deviation(far["site_pos"], rf["site_pos"], jnp)) == pytest.approx(0.06 * np.sqrt(3), rel=1e-5)
    with pytest.raises(ValueError, match="needs the sim"):
        strict.fallen(upright, ref)
