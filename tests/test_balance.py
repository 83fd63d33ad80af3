"""husls_lib.balance: CoP/CoS on synthetic wrenches, estimator vs MuJoCo, balancer sign."""
import mujoco
import numpy as np
import pytest

from husls_lib import balance as B
from husls_lib.robot import build_robot

I3 = np.eye(3)


def test_cop_from_a_synthetic_wrench():
    # 500 N at (0.03, -0.01) in the foot frame: T = r x F = (r_y F, -r_x F, 0)
    force = np.array([0.0, 0.0, 500.0])
    r = np.array([0.03, -0.01, 0.0])
    torque = np.cross(r, force)
    cop = B.foot_cop(force, torque, np.array([1.0, 2.0, 0.0]), I3)
    np.testing.assert_allclose(cop, [1.03, 1.99, 0.0], atol=1e-12)
    yaw = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # foot turned 90 deg
    np.testing.assert_allclose(B.foot_cop(force, torque, np.zeros(3), yaw), [0.01, 0.03, 0.0],
                               atol=1e-12)
    assert np.isnan(B.foot_cop(np.zeros(3), np.zeros(3), np.zeros(3), I3)).all()


def test_cos_single_double_and_unequal_support():
    cl, cr = np.array([0.1, 0.2, 0.0]), np.array([0.3, -0.2, 0.0])
    centre_l, centre_r = np.array([0.12, 0.2, 0.0]), np.array([0.28, -0.2, 0.0])
    single = B.centre_of_support(B.LEFT, cl, np.full(3, np.nan), 600.0, 0.0, centre_l, centre_r)
    np.testing.assert_allclose(single, centre_l)
    right = B.centre_of_support(B.RIGHT, np.full(3, np.nan), cr, 0.0, 600.0, centre_l, centre_r)
    np.testing.assert_allclose(right, centre_r)
    equal = B.centre_of_support(B.DOUBLE, cl, cr, 300.0, 300.0, centre_l, centre_r)
    np.testing.assert_allclose(equal, [0.2, 0.0, 0.0])
    unequal = B.centre_of_support(B.DOUBLE, cl, cr, 450.0, 150.0, centre_l, centre_r)
    np.testing.assert_allclose(unequal, [0.15, 0.1, 0.0])  # (3 cl + cr) / 4
    assert np.isnan(B.centre_of_support(B.FLIGHT, cl, cr, 0.0, 0.0, centre_l, centre_r)).all()


def test_contact_phase_threshold():
    bw = 700.0
    np.testing.assert_array_equal(
        B.contact_phase(np.array([0, 50, 0, 300]), np.array([0, 0, 40, 300]), bw),
        [B.FLIGHT, B.LEFT, B.RIGHT, B.DOUBLE])  # 35 N = 5 % of 700 N


def test_numpy_and_jax_agree():
    import jax.numpy as jnp

    rng = np.random.default_rng(0)
    f = np.abs(rng.normal(size=(4, 3))) + [0, 0, 100]
    t = rng.normal(size=(4, 3))
    o = rng.normal(size=(4, 3))
    R = np.stack([I3] * 4)
    np.testing.assert_allclose(B.foot_cop(jnp.asarray(f), jnp.asarray(t), jnp.asarray(o), jnp.asarray(R), xp=jnp),
                               B.foot_cop(f, t, o, R), rtol=1e-5)
    m, x = rng.uniform(1, 5, 6), rng.normal(size=(6, 3))
    np.testing.assert_allclose(B.whole_body_com(jnp.asarray(m), jnp.asarray(x), xp=jnp),
                               B.whole_body_com(m, x), rtol=1e-5)


@pytest.fixture(scope="module")
def standing():
    """The SL robot standing still: stiff leg servos (test only) so it does not tip."""
    robot = build_robot("sl", sl_mass=25.0)
    m = robot.model
    for a in robot.idx.ctrl_policy:
        m.actuator_gainprm[a, 0] *= 20
        m.actuator_biasprm[a, 1] *= 20
        m.actuator_biasprm[a, 2] = -200.0
    data = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, data, m.key("stand").id)
    for _ in range(int(1.5 / m.opt.timestep)):
        mujoco.mj_step(m, data)
    return robot, data


def test_estimator_on_a_standing_robot(standing):
    robot, data = standing
    m = robot.model
    assert np.abs(data.qvel).max() < 0.05  # settled
    bw = B.body_weight(m)
    est = B.estimate(m, data, robot.idx, bw)
    assert est["phase"] == B.DOUBLE
    assert est["fz"].sum() == pytest.approx(bw, rel=0.01)  # total F_z = m g
    np.testing.assert_allclose(est["com"], data.subtree_com[0], atol=1e-9)
    # statics: the net CoP (= CoS in double support) lies under the CoM
    assert np.linalg.norm(est["cos"][:2] - est["com"][:2]) < 0.005
    avg = B.average_estimates([est, est])
    np.testing.assert_allclose(avg.d_xy, est["com"][:2] - est["cos"][:2])


def test_balancer_sign_moves_the_com_back():
    robot = build_robot("sl")
    bal = B.make_balancer(robot, B.BalanceConfig(gain=0.05))  # asks for a 2.5 mm shift back
    ahead = np.array([0.05, 0.0])  # CoM 5 cm ahead of the CoS
    q_t = bal.targets(ahead)
    data = mujoco.MjData(robot.model)
    data.qpos[:] = robot.stand_qpos("neutral")
    mujoco.mj_forward(robot.model, data)
    before = data.subtree_com[0].copy()
    data.qpos[robot.idx.qpos_arm] = q_t
    mujoco.mj_forward(robot.model, data)
    shift = data.subtree_com[0] - before
    assert shift[0] < -0.002 and abs(shift[1]) < abs(shift[0])  # moved back, not sideways
    np.testing.assert_allclose(bal.targets(np.array([np.nan, np.nan])), bal.q_base)
    assert np.abs(bal.targets(np.array([10.0, 0.0])) - bal.q_base).max() <= bal.max_offset + 1e-12


def test_balancer_torques_finite_and_critically_damped():
    robot = build_robot("sl")
    bal = B.make_balancer(robot)
    tau = bal.torques(bal.targets(np.array([0.02, -0.01])), bal.q_base, np.zeros(14))
    assert np.isfinite(tau).all() and np.abs(tau).max() > 0
    assert (bal.kd > 0).all() and np.isfinite(bal.kd).all()
    B.apply_gains(robot, bal)
    a = robot.idx.ctrl_arm[0]
    assert robot.model.actuator_biasprm[a, 2] == pytest.approx(-bal.kd[0])
    with pytest.raises(ValueError, match="needs the 'sl' variant"):
        B.make_balancer(build_robot("baseline"))


def test_balancer_variants_mask_filter_and_capture_point():
    from husls_lib import balance as BB

    d = np.array([0.1, -0.2])
    np.testing.assert_allclose(BB.command_error(BB.BalanceConfig(), d, np.zeros(2), 0.02), d)
    np.testing.assert_allclose(BB.command_error(BB.BalanceConfig(axes="x"), d, np.zeros(2), 0.02), [0.1, 0.0])
    np.testing.assert_allclose(BB.command_error(BB.BalanceConfig(axes="y"), d, np.zeros(2), 0.02), [0.0, -0.2])
    lp = BB.BalanceConfig(filter_tau=0.8)
    one = BB.command_error(lp, d, np.zeros(2), 0.02)
    np.testing.assert_allclose(one, d * 0.02 / 0.82)          # first-order step response
    x = np.zeros(2)
    for _ in range(2000):                                   # converges to a constant error
        x = BB.command_error(lp, d, x, 0.02)
    np.testing.assert_allclose(x, d, atol=1e-6)
    held = BB.command_error(lp, np.array([np.nan, np.nan]), one, 0.02)
    np.testing.assert_allclose(held, one)                   # flight holds the filtered command
    np.testing.assert_allclose(BB.command_error(BB.BalanceConfig(), np.array([np.nan, 0.1]), d, 0.02), [0.0, 0.1])
    com, vel, cos = np.array([0.1, 0.0, 0.981]), np.array([0.5, 0.0, 0.0]), np.zeros(3)
    np.testing.assert_allclose(BB.balance_error(com, vel, cos), [0.1, 0.0])
    np.testing.assert_allclose(BB.balance_error(com, vel, cos, "capture_point"), [0.1 + 0.5 / np.sqrt(10.0), 0.0],
                               rtol=1e-6)
    for bad, match in (({"axes": "z"}, "unknown axes"), ({"error": "zmp"}, "unknown error"),
                       ({"filter_tau": -1.0}, "filter_tau"), ({"gain": float("nan")}, "gain")):
        with pytest.raises(ValueError, match=match):
            BB.BalanceConfig(**bad).validated()


def test_authority_requested_realised_reachable():
    from husls_lib import balance as BB

    robot = build_robot("sl", pose="neutral")
    bal = BB.make_balancer(robot, BB.BalanceConfig(gain=0.1))
    d = np.array([0.05, -0.02])
    target = bal.targets(d)
    np.testing.assert_allclose(BB.requested_shift(bal, target), -0.1 * d, atol=1e-9)  # -g d, no clipping
    q = robot.stand_qpos("neutral")
    q[robot.idx.qpos_arm] = target
    real = BB.realised_shift(robot.model, q[None], robot.idx.qpos_arm, bal.q_base)[0]
    np.testing.assert_allclose(real, -0.1 * d, atol=2e-3)  # first order holds for small shifts
    reach = BB.reachable_shift(robot, "neutral", 0.5)
    assert set(reach) == {"+x", "-x", "+y", "-y"} and all(0.0 < v < 0.2 for v in reach.values())
    res = {"d_xy": np.array([[[0.1, 0.2], [0.0, -0.1], [np.nan, np.nan]]]),
           "phase": np.array([[B.LEFT, B.DOUBLE, B.FLIGHT]]), "valid": np.ones((1, 3), bool)}
    split = BB.d_by_phase(res)
    assert split["left"] == {"steps": 1, "sagittal_m": 0.1, "lateral_m": 0.2}
    assert split["double"]["lateral_m"] == pytest.approx(0.1) and split["right"]["steps"] == 0
