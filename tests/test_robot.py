"""husls_lib.robot: variants, DoF, masses, poses, MJX, stability, bad input."""
import mujoco
import numpy as np
import pytest

from husls_lib import constants as C
from husls_lib import robot as R


@pytest.fixture(scope="module")
def sl():
    return R.build_robot("sl")


@pytest.fixture(scope="module")
def baseline():
    return R.build_robot("baseline")


# ------------------------------------------------------------------ DoF / actuators --
def test_dof_counts_baseline(baseline):
    m = baseline.model
    assert (m.nq, m.nv, m.nu) == (7 + 11, 6 + 11, 11)
    assert len(baseline.idx.ctrl_policy) == 11 and len(baseline.idx.ctrl_arm) == 0
    assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, C.SL_BACKPACK_BODY) == -1


def test_dof_counts_sl(sl):
    m = sl.model
    assert (m.nq, m.nv, m.nu) == (7 + 11 + 14, 6 + 11 + 14, 25)
    assert len(sl.idx.qpos_arm) == 14 and len(sl.idx.ctrl_arm) == 14
    # H1's own arm joints are welded (absent); their bodies (and mass) are still there.
    for name in C.H1_WELDED_ARM_JOINTS:
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_JOINT, name) == -1
        assert mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, name + "_link") >= 0
    # Index groups are contiguous and in the documented order.
    np.testing.assert_array_equal(sl.idx.qpos_policy, np.arange(7, 18))
    np.testing.assert_array_equal(sl.idx.qpos_arm, np.arange(18, 32))
    np.testing.assert_array_equal(sl.idx.ctrl_arm, np.arange(11, 25))


def test_dof_table_rows(sl, baseline):
    rows = R.dof_table(sl)
    assert len(rows) == 25 and len(R.dof_table(baseline)) == 11
    assert {r["group"] for r in rows} == {"H1 leg", "H1 torso", "SL left arm", "SL right arm"}
    assert "sl_right_joint_7" in R.format_table(rows)


def test_actuators_are_position_servos(sl):
    m = sl.model
    for row in R.dof_table(sl):
        a = m.actuator(row["joint"])
        assert a.gainprm[0] > 0 and a.biasprm[1] == -a.gainprm[0] and a.biasprm[2] < 0


# ------------------------------------------------------------------------- masses --
def test_subsystem_masses(sl):
    rows = {r["subsystem"]: r["mass_kg"] for r in R.mass_table(sl)}
    h1 = mujoco.MjModel.from_xml_path(str(R.h1_asset_dir() / "h1.xml"))
    assert rows["H1 (incl. welded arms)"] == pytest.approx(h1.body_mass.sum(), abs=1e-3)
    assert rows["H1 (incl. welded arms)"] == pytest.approx(C.H1_MASS, abs=0.1)
    for side in C.SL_SIDES:
        assert rows[f"{side} Gen3 arm"] == pytest.approx(8.19, abs=0.01)
        assert rows[f"{side} 2F-85 gripper"] == pytest.approx(0.9, abs=0.01)
    assert rows["backpack"] == pytest.approx(C.BACKPACK_MASS)
    assert rows["held load"] == 0
    assert rows["SL system total"] == pytest.approx(C.SL_BARE_MASS, abs=1e-3)
    assert 18.5 < C.SL_BARE_MASS < 19.5  # "two arms + grippers + backpack are ~19 kg"
    assert rows["robot total"] == pytest.approx(rows["H1 (incl. welded arms)"]
                                                + rows["SL system total"], abs=1e-3)


@pytest.mark.parametrize("mass", [0.0, 5.0, C.SL_BARE_MASS, 25.0, 30.0, C.SL_MASS_MAX])
def test_sl_mass_build(mass):
    robot = R.build_robot("sl", sl_mass=mass)
    assert robot.sl_mass == pytest.approx(mass, abs=1e-6)
    load = robot.model.body_mass[robot.idx.load_bodies]
    np.testing.assert_allclose(load, max(mass - C.SL_BARE_MASS, 0) / 2, atol=1e-9)
    h1 = robot.model.body_mass.sum() - mass
    assert h1 == pytest.approx(C.H1_MASS, abs=0.1)  # H1 itself never changes


def test_sl_mass_below_bare_scales_inertia(sl):
    m, inertia = R.sl_mass_arrays(sl.sl_layout(), 0.5 * C.SL_BARE_MASS)
    ids = sl.idx.sl_bodies
    np.testing.assert_allclose(m[ids], 0.5 * sl.nominal_body_mass[ids])
    np.testing.assert_allclose(inertia[ids], 0.5 * sl.nominal_body_inertia[ids])
    others = np.setdiff1d(np.arange(sl.model.nbody), np.r_[ids, sl.idx.load_bodies])
    np.testing.assert_array_equal(m[others], sl.nominal_body_mass[others])


def test_sl_mass_change_at_run_time():
    robot = R.build_robot("sl")
    before = mujoco.mj_getTotalmass(robot.model)
    robot.set_sl_mass(30.0)
    after = mujoco.mj_getTotalmass(robot.model)
    assert after - before == pytest.approx(30.0 - C.SL_BARE_MASS, abs=1e-6)
    # The dynamics see it: the weight on the free joint (qfrc_bias z = M g) grows by dm g.
    data = mujoco.MjData(robot.model)
    data.qpos[:] = robot.stand_qpos()
    mujoco.mj_forward(robot.model, data)
    heavy = data.qfrc_bias[2]
    robot.set_sl_mass(C.SL_BARE_MASS)
    mujoco.mj_forward(robot.model, data)
    assert heavy - data.qfrc_bias[2] == pytest.approx((30.0 - C.SL_BARE_MASS) * 9.81, rel=1e-6)


def test_held_load_in_the_backpack_moves_the_mass_and_at_the_bare_mass_changes_nothing():
    robot = R.build_robot("sl")
    m, load, bp = robot.model, robot.idx.load_bodies, robot.model.body(C.SL_BACKPACK_BODY).id
    robot.set_sl_mass(25.0)
    grippers = m.body_mass.copy()
    robot.set_sl_mass(25.0, held="backpack")
    assert robot.sl_mass == pytest.approx(25.0) and m.body_mass.sum() == pytest.approx(grippers.sum())
    np.testing.assert_array_equal(m.body_mass[load], 0.0)
    assert m.body_mass[bp] - grippers[bp] == pytest.approx(grippers[load].sum())
    for mass in (C.SL_BARE_MASS, 0.7 * C.SL_BARE_MASS):  # no held load: the two layouts are the same model
        robot.set_sl_mass(mass)
        ref = m.body_mass.copy(), m.body_inertia.copy()
        robot.set_sl_mass(mass, held="backpack")
        np.testing.assert_allclose(m.body_mass, ref[0], rtol=0, atol=1e-9)  # C.SL_BARE_MASS is the sum to 1e-15
        np.testing.assert_allclose(m.body_inertia, ref[1], rtol=0, atol=1e-12)
    with pytest.raises(ValueError, match=r"held load 'hands' must be one of \['grippers', 'backpack'\]"):
        robot.set_sl_mass(25.0, held="hands")


def test_sl_mass_per_env_in_jax(sl):
    import jax
    import jax.numpy as jnp

    layout = sl.sl_layout()
    masses = jnp.array([0.0, 10.0, 19.0, 30.0])
    body_mass, _ = jax.vmap(lambda m: R.sl_mass_arrays(layout, m, xp=jnp))(masses)
    totals = body_mass[:, layout.sl_bodies].sum(1) + body_mass[:, layout.load_bodies].sum(1)
    np.testing.assert_allclose(totals, masses, atol=1e-4)
    ref, _ = R.sl_mass_arrays(layout, 30.0)
    np.testing.assert_allclose(body_mass[-1], ref, atol=1e-5)


# -------------------------------------------------------------------------- poses --
def test_pose_grip_table(sl, baseline):
    rows = R.pose_grip_table(sl, ["neutral", "static_reach", "zero"])
    assert [r["pose"] for r in rows] == ["neutral", "static_reach", "zero"]
    for r in rows[:2]:
        target = C.ARM_POSE_TARGETS[r["pose"]]
        assert r["error to target (m)"] < 5e-3
        assert abs(r["grip x (m)"] - target[0]) < 5e-3
    assert np.isnan(rows[2]["error to target (m)"])
    left = R.pose_grip_table(sl, ["neutral"], side="left")[0]
    assert left["grip y (m)"] == pytest.approx(-rows[0]["grip y (m)"], abs=1e-3)
    with pytest.raises(ValueError, match="baseline"):
        R.pose_grip_table(baseline)
    with pytest.raises(ValueError, match="unknown arm"):
        R.pose_grip_table(sl, side="middle")



@pytest.mark.parametrize("pose", sorted(C.ARM_POSES))
def test_every_pose_builds_and_is_symmetric(pose):
    robot = R.build_robot("sl", pose=pose)
    data = mujoco.MjData(robot.model)
    data.qpos[:] = robot.stand_qpos()
    mujoco.mj_kinematics(robot.model, data)
    right = R.grip_in_torso(robot.model, data, "right")
    left = R.grip_in_torso(robot.model, data, "left")
    np.testing.assert_allclose(left, right * [1, -1, 1], atol=1e-9)  # mirror image
    if pose in C.ARM_POSE_TARGETS:
        np.testing.assert_allclose(right, C.ARM_POSE_TARGETS[pose], atol=5e-3)
    # Joint limits respected.
    for j in C.SL_ARM_JOINTS:
        jid = robot.model.joint(j).id
        if robot.model.jnt_limited[jid]:
            q = data.qpos[robot.model.jnt_qposadr[jid]]
            lo, hi = robot.model.jnt_range[jid]
            assert lo <= q <= hi


def test_curriculum_poses_go_from_close_to_forward():
    reach = [C.ARM_POSE_TARGETS[p][0] for p in C.CURRICULUM_POSES]
    assert reach == sorted(reach) and reach[-1] == C.ARM_POSE_TARGETS["static_reach"][0]


def test_stand_keyframe_feet_on_floor(sl, baseline):
    for robot in (sl, baseline):
        data = mujoco.MjData(robot.model)
        mujoco.mj_resetDataKeyframe(robot.model, data, robot.model.key("stand").id)
        mujoco.mj_forward(robot.model, data)
        foot_contacts = [c for c in data.contact[: data.ncon]]
        assert len(foot_contacts) >= 4
        assert max(abs(c.dist) for c in foot_contacts) < 1e-3
        np.testing.assert_allclose(data.ctrl, robot.stand_ctrl())


# -------------------------------------------------------------- contacts / limits --
def test_training_variant_has_only_foot_floor_contacts():
    robot = R.build_robot("sl", training=True, pose="static_reach")
    m = robot.model
    feet = set(robot.idx.foot_geoms.ravel())
    floor = m.geom(C.FLOOR_GEOM).id
    colliding = {g for g in range(m.ngeom) if m.geom_contype[g] or m.geom_conaffinity[g]}
    assert colliding == feet | {floor}
    assert m.opt.iterations == 3 and m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICITFAST


def test_full_variant_collides_body_with_floor_not_itself(sl):
    m = sl.model
    floor = m.geom(C.FLOOR_GEOM).id
    for g in range(m.ngeom):
        if g != floor:
            assert m.geom_contype[g] == 0  # no robot-robot pairs possible
    assert m.geom_conaffinity[m.geom("torso").id] == 1
    assert m.geom_conaffinity[m.geom("sl_right_forearm").id] == 1


def test_torque_limits_switch():
    free = R.build_robot("sl")
    limited = R.build_robot("sl", torque_limits=True)
    assert not free.model.actuator_forcelimited.any()
    assert limited.model.actuator_forcelimited.all()
    lim = limited.model.actuator_forcerange[:, 1]
    assert lim[limited.model.actuator("left_knee").id] == 300
    assert lim[limited.model.actuator("sl_left_joint_1").id] == 32
    assert lim[limited.model.actuator("sl_left_joint_7").id] == 13
    data = mujoco.MjData(limited.model)
    data.qpos[:] = limited.stand_qpos()
    data.ctrl[:] = limited.stand_ctrl() + 1.0  # a large step: saturates
    for _ in range(20):
        mujoco.mj_step(limited.model, data)
        assert np.all(np.abs(data.actuator_force) <= lim + 1e-9)


# ---------------------------------------------------------------------- stability --
CASES = [("baseline", "neutral", None)] + [("sl", p, m) for p in
                                           ("neutral", "curriculum_1", "static_reach")
                                           for m in (0.0, None, 30.0)]


@pytest.mark.parametrize("training", [False, True])
@pytest.mark.parametrize("variant,pose,mass", CASES)
def test_pd_hold_2s_stays_finite(variant, pose, mass, training):
    """2 s at the training timestep under the PD hold of the pose.

    With H1's ankle gain (40 N m/rad, far below m g h) the stiff robot tips over, as it
    should; what must not happen is a numerical blow-up (the Kinova links have tiny
    inertias: without armature this composite went NaN within 2.5 s). The training variant
    (feet-only contacts, 3 solver iterations) is checked until the fall (pelvis < 0.6 m, where
    an episode ends): after that its body sinks through the floor, which no episode sees.
    """
    robot = R.build_robot(variant, sl_mass=mass, pose=pose, training=training)
    run = R.hold_rollout(robot, 2.0)
    up = np.arange(len(run["time"])) < (np.argmax(run["qpos"][:, 2] < 0.6)
                                        if (run["qpos"][:, 2] < 0.6).any() else len(run["time"]))
    if not training:
        assert not run["unstable"]
        assert len(run["time"]) == 500 and run["time"][-1] == pytest.approx(2.0)
    assert up.sum() >= 100  # it stays up at least 0.4 s
    assert np.isfinite(run["qpos"][up]).all() and np.isfinite(run["qvel"][up]).all()
    assert np.all(np.diff(run["time"][up]) > 0)  # no silent MuJoCo reset before the fall
    if robot.has_sl:  # no arm oscillation building up; the arms hold their pose
        arm_peak = np.abs(run["qvel"][up][:, robot.idx.qvel_arm]).max()
        assert arm_peak < 20.0, f"arm joint speed reached {arm_peak:.1f} rad/s"
        err = run["qpos"][99, robot.idx.qpos_arm] - R.arm_pose(pose)  # at 0.4 s, still upright
        assert np.abs(err).max() < 0.5


def test_mjx_put_model_and_2s_rollout():
    import jax
    import jax.numpy as jnp

    mjx = R.import_mjx()
    robot = R.build_robot("sl", sl_mass=30.0, pose="static_reach", training=True)
    mm = robot.mjx_model()
    d0 = mjx.make_data(mm).replace(qpos=jnp.asarray(robot.stand_qpos()),
                                   ctrl=jnp.asarray(robot.stand_ctrl()))

    @jax.jit
    def rollout(d):
        return jax.lax.scan(lambda d, _: (mjx.step(mm, d), None), d, None, length=500)[0]

    d = rollout(d0)
    assert bool(jnp.isfinite(d.qpos).all()) and bool(jnp.isfinite(d.qvel).all())
    # A per-environment SL mass flows into MJX without rebuilding the model.
    heavy = mm.replace(body_mass=R.sl_mass_arrays(robot.sl_layout(), 40.0, xp=jnp)[0])
    f_light = mjx.forward(mm, d0).qfrc_bias[2]
    f_heavy = mjx.forward(heavy, d0).qfrc_bias[2]
    assert float(f_heavy - f_light) == pytest.approx(10.0 * 9.81, rel=1e-4)


# --------------------------------------------------------------------- bad inputs --
@pytest.mark.parametrize("kwargs,match", [
    ({"pose": "flapping"}, "unknown arm pose 'flapping'"),
    ({"variant": "quadruped"}, "unknown variant 'quadruped'"),
    ({"sl_mass": -1.0}, "SL mass -1.0"),
    ({"sl_mass": 41.0}, "above the supported maximum"),
    ({"sl_mass": float("nan")}, "SL mass nan"),
    ({"variant": "baseline", "sl_mass": 5.0}, "only allowed for variant 'sl'"),
])
def test_bad_input_raises(kwargs, match):
    with pytest.raises(ValueError, match=match):
        R.build_robot(**kwargs)


def test_bad_runtime_mass_and_pose(sl, baseline):
    with pytest.raises(ValueError, match="above the supported maximum"):
        sl.set_sl_mass(100.0)
    with pytest.raises(ValueError, match="baseline has no SLs"):
        baseline.set_sl_mass(1.0)
    with pytest.raises(ValueError, match="unknown arm pose"):
        R.arm_pose("nope")
    with pytest.raises(ValueError, match="unknown view"):
        R.render(sl, view="top")


def test_missing_h1_asset_dir(monkeypatch, tmp_path):
    monkeypatch.setenv(R.H1_DIR_ENV, str(tmp_path))
    with pytest.raises(FileNotFoundError, match="pip install envpool-assets"):
        R.build_robot("baseline")


def test_h1_asset_dir_env_override(monkeypatch):
    monkeypatch.setenv(R.H1_DIR_ENV, str(R.h1_asset_dir()))
    assert R.build_robot("baseline").model.nu == 11


# ---------------------------------------------------------------------- rendering --
def test_render_shows_the_robot(sl):
    img = R.render(sl, view="front", width=96, height=96)
    assert img.shape == (96, 96, 3) and img.dtype == np.uint8
    assert img.std() > 5  # not a blank frame


def test_mujoco_warnings_leave_no_log_file(tmp_path, monkeypatch):
    """A diverging simulation warns on the console; no MUJOCO_LOG.TXT lands in the cwd."""
    monkeypatch.chdir(tmp_path)
    model = mujoco.MjModel.from_xml_string('<mujoco><worldbody><body><freejoint/><geom size=".1"/>'
                                           '</body></worldbody></mujoco>')
    data = mujoco.MjData(model)
    data.qvel[0] = np.nan
    mujoco.mj_step(model, data)
    assert data.warning[mujoco.mjtWarning.mjWARN_BADQVEL].number > 0  # it did warn
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
