"""husls_lib.physics: native-MuJoCo and MJX backends agree; the native host side."""
import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from husls_lib import native as NA
from husls_lib import physics as PH
from husls_lib.env import EnvConfig, WalkEnv
from husls_lib.native import readings
from husls_lib.reference import relative_site_features
from husls_lib.robot import build_robot

STEPS = 10  # control steps (0.2 s)
QPOS_TOL = 2e-3  # rad / m: MJX (float32, warm-started solver) vs native (float64, cold start)


def _run(backend):
    env = WalkEnv(EnvConfig(variant="sl", sl_mass_range=(19.0, 30.0), backend=backend))
    keys = jnp.stack([jax.random.PRNGKey(3), jax.random.PRNGKey(4)])
    reset, step = jax.jit(jax.vmap(env.reset)), jax.jit(jax.vmap(env.step))
    s = reset(keys)
    actions = 0.5 * jax.random.uniform(jax.random.PRNGKey(0), (STEPS, 2, 11), minval=-1, maxval=1)
    qpos, reward = [], []
    for a in actions:
        s = step(s, a)
        qpos.append(np.asarray(s.pipeline_state.qpos))
        reward.append(np.asarray(s.reward))
    return np.asarray(s.info["sl_mass"]), np.array(qpos), np.array(reward)


def test_backends_agree_over_random_actions():
    mass_n, q_n, r_n = _run("native")
    mass_m, q_m, r_m = _run("mjx")
    np.testing.assert_array_equal(mass_n, mass_m)
    assert abs(mass_n[0] - mass_n[1]) > 0.1  # two different per-env SL masses
    assert np.abs(q_n - q_m).max() < QPOS_TOL
    np.testing.assert_allclose(r_n, r_m, atol=1e-2)
    assert np.abs(q_n[-1] - q_n[0]).max() > 0.05  # the robots did move


def test_native_host_batched_equals_single_and_tracks_masses():
    robot = build_robot("sl", training=True, site_sensors=True)
    host = PH.NativeRollout(robot, substeps=5, nthread=2)
    m = robot.model
    q = np.tile(robot.stand_qpos(), (3, 1))
    q[1, 7] += 0.2
    v = np.zeros((3, m.nv))
    ctrl = np.tile(robot.stand_ctrl(), (3, 1))
    mass = np.array([10.0, 25.0, 30.0])
    out = host(q, v, ctrl, mass)
    assert [o.shape for o in out] == [(3, m.nq), (3, m.nv), (3, 8, 3), (3, 8, 4)]
    np.testing.assert_allclose(host._masses[:3], mass)  # one model copy per env, at its mass
    single = host(q[1], v[1], ctrl[1], mass[1])  # unbatched call: env slot 0 takes 25 kg
    for a, b in zip(out, single):
        np.testing.assert_allclose(a[1], b, atol=1e-6)
    assert host.calls == 2
    # the same step with native mj_step at that mass
    robot.set_sl_mass(25.0)
    data = mujoco.MjData(robot.model)
    data.qpos[:], data.ctrl[:] = q[1], ctrl[1]
    for _ in range(5):
        mujoco.mj_step(robot.model, data)
    np.testing.assert_allclose(out[0][1], data.qpos, atol=1e-4)


def test_native_needs_site_sensors_and_known_backend():
    with pytest.raises(ValueError, match="site_sensors"):
        PH.NativeRollout(build_robot("baseline", training=True), 5)
    with pytest.raises(ValueError, match="unknown physics backend 'cuda'"):
        EnvConfig(backend="cuda").validated()


def test_reset_site_features_are_the_reference_frames():
    """Reset takes prev site features from the reference: check them against FK."""
    env = WalkEnv(EnvConfig(variant="sl", pose="static_reach"))
    for seed in range(3):
        s = jax.jit(env.reset)(jax.random.PRNGKey(seed))
        data = mujoco.MjData(env.robot.model)
        data.qpos[:] = np.asarray(s.pipeline_state.qpos, dtype=float)
        mujoco.mj_kinematics(env.robot.model, data)
        r = readings(env.robot.model, data)
        pos, _ = relative_site_features(r["site_xpos"], r["site_xquat"], env.task.ref_site, np)
        ref = env.reference.frame(int(s.info["frame0"]))
        np.testing.assert_allclose(pos, ref["site_pos"], atol=1e-4)


def test_a_diverged_state_is_reported_not_reset():
    """MuJoCo resets a NaN/huge state to the model defaults and goes on; the native backend
    returns NaN for that env instead, and ``diverged`` flags such an ``MjData``."""
    robot = build_robot("baseline", training=True, site_sensors=True)
    m = robot.model
    host = PH.NativeRollout(robot, substeps=5, nthread=2)
    q = np.tile(robot.stand_qpos(), (2, 1))
    v = np.zeros((2, m.nv))
    v[1, 0] = np.nan
    qpos, qvel, xpos, _ = host(q, v, np.tile(robot.stand_ctrl(), (2, 1)), np.zeros(2))
    assert np.isfinite(qpos[0]).all() and np.isfinite(qvel[0]).all()
    assert np.isnan(qpos[1]).all() and np.isnan(qvel[1]).all() and np.isnan(xpos[1]).all()
    assert np.isfinite(xpos[0]).all()
    data = mujoco.MjData(m)
    mujoco.mj_step(m, data)
    assert not NA.diverged(data)
    data.qvel[0] = np.nan
    mujoco.mj_step(m, data)
    assert np.isfinite(data.qvel).all() and NA.diverged(data)  # reset, but flagged


def test_native_push_is_the_pelvis_force_of_mj_step_and_zero_changes_nothing():
    robot = build_robot("sl", training=True, site_sensors=True)
    m = robot.model
    plain, pushed = PH.NativeRollout(robot, 5, 1), PH.NativeRollout(robot, 5, 1, pushes=True)
    q, v, ctrl = robot.stand_qpos(), np.zeros(m.nv), robot.stand_ctrl()
    for a, b in zip(plain(q, v, ctrl, 25.0), pushed(q, v, ctrl, 25.0, np.zeros(3))):
        np.testing.assert_array_equal(a, b)  # a zero push is no push
    force = np.array([0.0, 300.0, 0.0])  # N, sideways
    out = pushed(q, v, ctrl, 25.0, force)
    robot.set_sl_mass(25.0)
    data = mujoco.MjData(m)
    data.qpos[:], data.ctrl[:] = q, ctrl
    data.xfrc_applied[m.body("pelvis").id, :3] = force
    for _ in range(5):
        mujoco.mj_step(m, data)
    np.testing.assert_allclose(out[1], data.qvel, atol=1e-3)
    assert out[1][1] > 0.05  # the pelvis was pushed toward +y
    with pytest.raises(ValueError, match="pelvis_force"):
        PH.NativePhysics(robot, 5, 1).step(PH.NativeState(qpos=q, qvel=v), ctrl, 25.0, np.zeros(3))


def test_env_pushes_move_the_robot_on_both_backends():
    from husls_lib import curriculum as CU

    push = CU.PushRandomization(impulse_range=(60.0, 60.0), window=(0.1, 0.1), probability=1.0,
                                directions=CU.SIDEWAYS)
    vy = {}
    for backend in ("native", "mjx"):
        env = WalkEnv(EnvConfig(variant="sl", push=push, backend=backend))
        s = env.reset(jax.random.PRNGKey(1))
        assert int(s.info["push_start"]) == 5 and abs(float(s.info["push_force"][1])) == pytest.approx(300.0)
        step = jax.jit(env.step)
        for _ in range(15):
            s = step(s, jnp.zeros(env.action_size))
        vy[backend] = float(s.pipeline_state.qvel[1]) * np.sign(float(s.info["push_force"][1]))
    assert vy["native"] > 0.3 and vy["mjx"] > 0.3  # ~60 N s / ~72 kg, less friction
    assert abs(vy["native"] - vy["mjx"]) < 0.1
