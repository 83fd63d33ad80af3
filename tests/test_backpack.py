"""husls_lib.backpack: the arms are declared once; a 4-arm backpack builds, stands, renders, balances."""
import mujoco
import numpy as np
import pytest

from husls_lib import balance as B
from husls_lib import constants as C
from husls_lib import robot as R
from husls_lib.backpack import BACKPACKS, FOUR_ARMS, TWO_ARMS, get_backpack


@pytest.fixture(scope="module")
def four():
    return R.build_robot("sl", backpack="four_arms")


def test_the_thesis_backpack_is_the_default_and_names_follow_the_rows():
    assert C.SL_ARM_JOINTS == TWO_ARMS.arm_joints and C.SL_SIDES == ("left", "right")
    assert TWO_ARMS.arm_joints[0] == "sl_left_joint_1" and len(FOUR_ARMS.arm_joints) == 28
    robot = R.build_robot("sl")
    assert robot.backpack is TWO_ARMS and robot.model.nu == 11 + 14
    with pytest.raises(ValueError, match="unknown backpack 'six'.*two_arms"):
        get_backpack("six")
    with pytest.raises(ValueError, match="needs variant 'sl'"):
        R.build_robot("baseline", backpack="four_arms")
    with pytest.raises(ValueError, match="unknown arm 'middle'"):
        R.pose_grip_table(robot, side="middle")


def test_four_arms_build_with_their_index_groups_masses_and_mirrored_poses(four):
    idx = four.idx
    assert len(idx.qpos_arm) == len(idx.qvel_arm) == len(idx.ctrl_arm) == 28 and len(idx.load_bodies) == 4
    assert four.model.nu == 11 + 28
    rows = {r["subsystem"]: r["mass_kg"] for r in R.mass_table(four)}
    for arm in FOUR_ARMS.arm_names:
        assert rows[f"{arm} Gen3 arm"] == pytest.approx(C.GEN3_ARM_MASS, abs=0.01)
    bare = C.BACKPACK_MASS + 4 * (C.GEN3_ARM_MASS + C.GRIPPER_MASS)
    assert rows["SL system total"] == pytest.approx(bare, abs=1e-3)
    four_loaded = R.build_robot("sl", backpack="four_arms", sl_mass=39.0)  # the load split over 4 grippers
    np.testing.assert_allclose(four_loaded.model.body_mass[four_loaded.idx.load_bodies], (39.0 - bare) / 4)
    assert four_loaded.sl_mass == pytest.approx(39.0)
    # one Gen3 vector on every arm; mirrored arms are the images of the others (y flipped)
    np.testing.assert_array_equal(R.arm_pose("neutral", FOUR_ARMS), np.tile(C.arm_pose("neutral"), 4))
    data = mujoco.MjData(four.model)
    data.qpos[:] = four.stand_qpos("static_reach")
    mujoco.mj_kinematics(four.model, data)
    for left, right in (("left", "right"), ("lower_left", "lower_right")):
        np.testing.assert_allclose(R.grip_in_torso(four.model, data, left),
                                   R.grip_in_torso(four.model, data, right) * [1, -1, 1], atol=1e-9)
    lower = R.grip_in_torso(four.model, data, "lower_right")
    assert lower[2] == pytest.approx(R.grip_in_torso(four.model, data, "right")[2] - 0.22, abs=1e-6)
    assert [r["group"] for r in R.dof_table(four)][-1] == "SL lower_right arm"


def test_four_arms_stand_under_the_pd_hold_and_render(four):
    """As the two-arm robot's hold test: no policy acts, so it sags and later tips (H1's ankle
    gain); it must stay above the episode's fall height (0.6 m) for 1 s with every arm holding."""
    run = R.hold_rollout(four, 1.0)
    assert not run["unstable"] and np.isfinite(run["qpos"]).all()
    assert run["qpos"][:, 2].min() > 0.6  # standing through the first second (37 kg on the back)
    err = run["qpos"][-1, four.idx.qpos_arm] - R.arm_pose("neutral", FOUR_ARMS)
    assert np.abs(err).max() < 0.5  # every arm holds its pose
    img = R.render(four, width=96, height=96)
    assert img.shape == (96, 96, 3) and img.std() > 0


def test_the_balancer_runs_on_four_arms(four):
    """K = g pinv(J_xy) over the 28 joints; its targets shift the CoM by -g d (first order)."""
    bal = B.make_balancer(four, B.BalanceConfig(gain=0.02))
    assert bal.K.shape == (28, 2) and bal.kp.shape == bal.kd.shape == (28,)
    np.testing.assert_allclose(bal.J_xy @ bal.K, 0.02 * np.eye(2), atol=1e-9)
    d = np.array([0.05, -0.03])
    q = bal.targets(d)
    base = four.stand_qpos("neutral")
    moved = base.copy()
    moved[four.idx.qpos_arm] = q
    shift = B.com_xy(four.model, moved) - B.com_xy(four.model, base)
    np.testing.assert_allclose(shift, -0.02 * d, atol=2e-5)
    two = B.make_balancer(R.build_robot("sl"), B.BalanceConfig(gain=0.02))
    # twice the arms: each joint's share of the same CoM shift is smaller
    assert np.linalg.norm(bal.K) < np.linalg.norm(two.K)
