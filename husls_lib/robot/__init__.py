"""The composite robot of thesis §2.1.1: Unitree H1 + backpack + 2 Kinova Gen3 + 2F-85.

One builder, :func:`build_robot`, makes every variant:

* ``baseline``: H1 alone (no backpack), for the baseline-walking scenario;
* ``sl``: H1 with the supernumerary-limb (SL) backpack, a total SL mass (kg) and a named
  arm pose.

SL mass means the *total mass carried by the backpack system* (backpack + arms +
grippers + held load; the thesis's "payload mass" goes from negligible to 19-30 kg while
the bare hardware is already ~19 kg). Below the bare mass every SL body is scaled down
(mass and inertia, i.e. lighter material); above it the extra mass is a held load split
between the two grippers. :func:`sl_mass_arrays` does this on arrays, so the curriculum
can change it per environment at run time without rebuilding the model.

All actuators are MuJoCo position actuators (ctrl = target angle, rad): the PD law
``tau = kp (q_target - q) - kv qdot`` lives in the model, where the ``implicitfast``
integrator treats its damping implicitly. Torques are *not* saturated by default (as in
the thesis); ``torque_limits=True`` clamps them to H1's and Kinova's real limits.

Names and index groups come from :mod:`husls_lib.constants`; :class:`RobotIndex` checks
them against the compiled model.

The package is split by concept: :mod:`~husls_lib.robot.assembly` (MjSpec assembly and
:func:`build_robot`), :mod:`~husls_lib.robot.model` (index groups, :class:`Robot`, SL mass
layout), :mod:`~husls_lib.robot.poses` (arm IK), :mod:`~husls_lib.robot.tables` (PD hold,
DoF/mass/grip tables) and :mod:`~husls_lib.robot.rendering`; every public name is importable
from ``husls_lib.robot``.
"""
from husls_lib.robot.assembly import (ASSETS_DIR, H1_DIR_ENV, build_robot, build_spec, h1_asset_dir,
                                      mirror_spec, site_sensor_slices)
from husls_lib.robot.model import (HELD_LOADS, Robot, RobotConfig, RobotIndex, SLMassLayout, arm_pose, check_sl_mass,
                                   import_mjx, joint_key, sl_mass_arrays, stand_qpos_of)
from husls_lib.robot.poses import grip_in_torso, solve_arm_pose
from husls_lib.robot.rendering import VIEWS, render, render_frames
from husls_lib.robot.tables import dof_table, format_table, hold_rollout, mass_table, pose_grip_table

__all__ = ["ASSETS_DIR", "H1_DIR_ENV", "RobotConfig", "build_robot", "build_spec", "h1_asset_dir",
           "mirror_spec", "site_sensor_slices", "HELD_LOADS", "Robot", "RobotIndex", "SLMassLayout", "arm_pose",
           "check_sl_mass", "import_mjx", "joint_key", "sl_mass_arrays", "stand_qpos_of", "grip_in_torso",
           "solve_arm_pose", "VIEWS", "render", "render_frames", "dof_table", "format_table", "hold_rollout",
           "mass_table", "pose_grip_table"]
