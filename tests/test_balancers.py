"""husls_lib.balancers: one arm-controller interface; each law's sign and limits; hardware limits."""
import mujoco
import numpy as np
import pytest

from husls_lib import balance as B
from husls_lib import balancers as BL
from husls_lib import constants as C
from husls_lib import scenarios as S
from husls_lib.robot import build_robot


@pytest.fixture(scope="module")
def robot():
    r = build_robot("sl", pose="neutral")
    r.set_sl_mass(25.0)
    return r


def _state(robot, qpos=None, qvel=None, d=(0.0, 0.0)):
    data = mujoco.MjData(robot.model)
    data.qpos[:] = robot.stand_qpos() if qpos is None else qpos
    if qvel is not None:
        data.qvel[:] = qvel
    mujoco.mj_forward(robot.model, data)
    return BL.ArmState(time=0.0, d_cmd=np.asarray(d, float), com=data.subtree_com[0].copy(), com_vel=np.zeros(3),
                       phase=B.DOUBLE, model=robot.model, data=data)


def test_arm_momentum_matrix_is_mujocos_angular_momentum(robot):
    m, idx = robot.model, robot.idx
    q = robot.stand_qpos()
    A = BL.centroidal_arm_momentum_matrix(m, q, idx)
    qdot = np.random.default_rng(0).uniform(-1, 1, len(idx.qvel_arm))
    data = mujoco.MjData(m)
    data.qpos[:] = q
    data.qvel[idx.qvel_arm] = qdot
    mujoco.mj_forward(m, data)
    mujoco.mj_subtreeVel(m, data)
    np.testing.assert_allclose(A @ qdot, data.subtree_angmom[0], atol=1e-6)
    assert np.abs(A @ qdot).max() > 0.1  # arms at 1 rad/s carry real momentum


def test_the_thesis_controller_is_the_balancer_law_and_zero_gain_holds_the_pose(robot):
    d = np.array([0.03, -0.05])
    law = B.make_balancer(robot, B.BalanceConfig())
    ctl = BL.make_controller(robot, B.BalanceConfig(), BL.ArmControlConfig("thesis"))
    np.testing.assert_allclose(ctl.targets(_state(robot, d=d)), law.targets(d))
    for name in BL.CONTROLLERS:  # every d-driven law at g = 0 / no tilt rests at the base pose
        if name in ("trim", "thesis+trim"):
            continue
        ctl = BL.make_controller(robot, B.BalanceConfig(gain=0.0), BL.ArmControlConfig(name))
        np.testing.assert_allclose(ctl.targets(_state(robot, d=d)), law.q_base, atol=1e-6, err_msg=name)


def test_momentum_law_adds_trunk_inertia_with_the_right_sign(robot):
    ctl = BL.make_controller(robot, arm=BL.ArmControlConfig("momentum", momentum_gain=5.0))
    qvel = np.zeros(robot.model.nv)
    qvel[3] = 0.8  # pelvis rolling at 0.8 rad/s (pelvis upright: local = world)
    q0 = ctl.targets(_state(robot, qvel=qvel * 0))
    q1 = ctl.targets(_state(robot, qvel=qvel))
    A = BL.centroidal_arm_momentum_matrix(robot.model, robot.stand_qpos(), robot.idx)[:2]
    h = A @ (q1 - q0) / C.CONTROL_DT  # the arm momentum the servo targets ask for
    assert h[0] > 0 and abs(h[0]) > 5 * abs(h[1])  # along +roll: h = k w, the trunk is harder to turn
    assert h[0] == pytest.approx(5.0 * 0.8, rel=0.05)
    ctl.reset()
    np.testing.assert_allclose(ctl.targets(_state(robot)), q0)


def test_trim_settles_on_a_full_cancel_of_a_constant_offset(robot):
    ctl = BL.make_controller(robot, arm=BL.ArmControlConfig("trim", trim_tau=0.2))
    d = np.array([0.01, 0.0])
    for _ in range(200):
        q = ctl.targets(_state(robot, d=d))
    law = B.make_balancer(robot)
    np.testing.assert_allclose(law.J_xy @ (q - law.q_base), -d, atol=1e-4)  # asks for a CoM shift of -d


def test_qp_targets_satisfy_their_limits_on_random_states(robot):
    m, idx = robot.model, robot.idx
    ctl = BL.make_controller(robot, B.BalanceConfig(gain=0.5), BL.ArmControlConfig("qp"))
    law = B.make_balancer(robot)
    rng = np.random.default_rng(1)
    speed = np.tile(C.GEN3_SPEED_LIMITS, 2)
    jnt = [m.joint(n) for n in C.SL_ARM_JOINTS]
    moved = 0.0
    for _ in range(15):
        q = robot.stand_qpos()
        q[idx.qpos_arm] = law.q_base + rng.uniform(-0.3, 0.3, 14)
        before = ctl.q_cmd.copy()
        t = ctl.targets(_state(robot, qpos=q, d=rng.uniform(-0.1, 0.1, 2)))
        assert np.all(np.abs(t - before) <= speed * C.CONTROL_DT + 1e-6)  # Gen3 speed limits
        assert np.all(np.abs(t - law.q_base) <= law.max_offset + 1e-9)
        for k, j in enumerate(jnt):
            if m.jnt_limited[j.id]:
                lo, hi = m.jnt_range[j.id]
                assert lo - 1e-6 <= t[k] <= hi + 1e-6
        moved = max(moved, np.abs(t - before).max())
    assert moved > 0.01  # it did act


def test_unknown_controller_is_refused():
    with pytest.raises(ValueError, match="unknown arm controller 'pid'"):
        BL.ArmControlConfig("pid").validated()
    with pytest.raises(ValueError, match="washout 0"):
        BL.ArmControlConfig(washout=0.0).validated()


@pytest.fixture(scope="module")
def policy():
    from husls_lib.policy_files import POLICIES_DIR, load_any

    return load_any(POLICIES_DIR / "curriculum")


def test_hardware_limits_clip_torques_and_the_report_counts_violations(policy):
    runs = {}
    for limits in (False, True):
        cfg = S.ScenarioConfig(duration=1.0, seeds=(0,), hardware_limits=limits)
        cell = S.setup("static_reach", cfg)
        runs[limits] = (S.run_trial("static_reach", policy, 0, cfg, cell), cell.robot.model)
    free, model = runs[False]
    capped, _ = runs[True]
    limit = np.abs(model.actuator_forcerange[:, 1])
    assert (np.nanmax(np.abs(free["tau"]), axis=0) > limit).any()  # unlimited: some servo exceeds it
    assert free["torque_ratio_peak"].max() > 1 and free["torque_violation_steps"].sum() > 0
    assert np.all(np.nanmax(np.abs(capped["tau"]), axis=0) <= limit + 1e-6)  # limited: clipped
    assert capped["torque_violation_steps"].sum() > 0  # ... and the request is still reported
    assert free["speed_ratio_peak"].shape == (14,)


def test_a_balanced_cell_runs_any_controller(policy):
    for name in ("momentum", "qp"):
        cfg = S.ScenarioConfig(duration=0.6, seeds=(0,), controller=BL.ArmControlConfig(name))
        res = S.run_scenario("neutral_balanced", policy, cfg, progress=False)
        assert res["meta"]["controller"]["name"] == name and not res["fell"].any()
    off = S.run_scenario("neutral", policy, S.ScenarioConfig(duration=0.6, seeds=(0,)), progress=False)
    assert "controller" not in off["meta"]


def test_the_qp_solves_at_every_step_of_a_walking_trial(policy, monkeypatch):
    """A walking leg may sit a hair past a joint limit; frozen there, the QP had no solution and held
    its command on about half of the steps. The IK's configuration holds those joints in range."""
    import mink

    calls, failures, solve = [0], [0], mink.solve_ik

    def counted(*a, **k):
        calls[0] += 1
        try:
            return solve(*a, **k)
        except mink.NoSolutionFound:
            failures[0] += 1
            raise
    monkeypatch.setattr(mink, "solve_ik", counted)
    cfg = S.ScenarioConfig(duration=2.0, seeds=(0,), controller=BL.ArmControlConfig("qp"))
    S.run_trial("neutral_balanced", policy, 0, cfg, S.setup("neutral_balanced", cfg))
    assert calls[0] == 100 and failures[0] == 0
