"""Model facts in one place: names, index groups, nominal numbers.

Every other module asks this one (or :mod:`husls_lib.robot`, which checks a compiled
model against it) for names and indices; nothing else hard-codes an index.

Layout of the composite model (thesis §2.1.1), in MuJoCo's tree order:

* qpos = [free joint (7: x y z, qw qx qy qz), H1 legs (10), torso (1), SL arms (14)]
* qvel = [free joint (6), H1 legs (10), torso (1), SL arms (14)]
* ctrl = [H1 legs (10), torso (1), SL arms (14)]  -- position targets (rad)

The ``baseline`` variant has no SL block. H1's own 8 arm joints (shoulder pitch/roll/yaw,
elbow, per side) are *welded* at 0 rad: the bodies and their 7.4 kg stay, the joints and
their actuators are removed.  The thesis's "12 DoF" for H1's legs and torso cannot be
matched by Menagerie's H1, whose legs have 5 joints each (no ankle roll): the composite
has 11 + 14 = 25 actuated joints (the thesis states 26).  See docs/methods.md, "The robot".
"""
from __future__ import annotations

import numpy as np

from husls_lib.backpack import GEN3_JOINTS as _GEN3_JOINTS
from husls_lib.backpack import TWO_ARMS

# ----------------------------------------------------------------------------- H1 --
H1_LEG_JOINTS: tuple[str, ...] = (
    "left_hip_yaw", "left_hip_roll", "left_hip_pitch", "left_knee", "left_ankle",
    "right_hip_yaw", "right_hip_roll", "right_hip_pitch", "right_knee", "right_ankle",
)
H1_TORSO_JOINTS: tuple[str, ...] = ("torso",)
H1_POLICY_JOINTS: tuple[str, ...] = H1_LEG_JOINTS + H1_TORSO_JOINTS  # controlled by the policy
H1_WELDED_ARM_JOINTS: tuple[str, ...] = (
    "left_shoulder_pitch", "left_shoulder_roll", "left_shoulder_yaw", "left_elbow",
    "right_shoulder_pitch", "right_shoulder_roll", "right_shoulder_yaw", "right_elbow",
)
H1_MASS = 51.5  # kg, Menagerie unitree_h1 total (checked against the compiled model in tests)

# Position-actuator gains for legs and torso (N m/rad, N m s/rad): the Unitree H1 values
# used by unitree_rl_gym (stiffness hip 150, knee 200, ankle 40, torso 300; damping 2/4/2/6).
H1_KP: dict[str, float] = {"hip_yaw": 150.0, "hip_roll": 150.0, "hip_pitch": 150.0,
                           "knee": 200.0, "ankle": 40.0, "torso": 300.0}
H1_KD: dict[str, float] = {"hip_yaw": 2.0, "hip_roll": 2.0, "hip_pitch": 2.0,
                           "knee": 4.0, "ankle": 2.0, "torso": 6.0}
# Real H1 torque limits (N m), Menagerie actuator ctrlrange.
H1_TORQUE_LIMIT: dict[str, float] = {"hip_yaw": 200.0, "hip_roll": 200.0, "hip_pitch": 200.0,
                                     "knee": 300.0, "ankle": 40.0, "torso": 200.0}

# Standing posture (rad) of the "stand" keyframe: knees bent, shins leaning forward so the
# CoM sits over the middle of the feet (hip + knee + ankle = 0 keeps the pelvis upright).
H1_STAND_POSE: dict[str, float] = {"hip_pitch": -0.3, "knee": 0.8, "ankle": -0.5}

FEET_BODIES: tuple[str, str] = ("left_ankle_link", "right_ankle_link")  # (left, right)
FOOT_GEOM_CLASSES: tuple[str, ...] = ("foot1", "foot2", "foot3")  # Menagerie foot capsules
# Our names for the 3 foot capsules of each foot, set by the builder.
FOOT_GEOMS: dict[str, tuple[str, ...]] = {
    side: tuple(f"{side}_foot{i}" for i in (1, 2, 3)) for side in ("left", "right")
}
FLOOR_GEOM = "floor"
# The place/pick props (build_robot(props=True)): a table top and a free box, welded to the right
# gripper's load body while held (this model's 2F-85 has no finger joints: the grasp is a weld)
PROP_TABLE_BODY = "prop_table"          # world-fixed; its position is set per trial (model.body_pos)
PROP_BOX_BODY = "prop_box"              # a free body; collides with the table and floor, not the robot
PROP_GRASP = "prop_grasp"               # the weld equality (load body -> box), off until a grasp
PROP_GRASP_BODY = "sl_right_load"       # the body that holds the box
PROP_TABLE_GEOM = "prop_table"          # the table top's box geom
# the holding (right) hand's collision geoms: wrist bracelet, 2F-85 base and fingers
PROP_HAND_GEOMS = ("sl_right_bracelet", "sl_right_gripper_base", "sl_right_finger_left", "sl_right_finger_right")
BOX_SIZE = 0.08                         # m, the box's edge
TABLE_HALF = (0.15, 0.08, 0.01)         # m, the table top's half-extents (x along the path, y, z)
TORSO_BODY = "torso_link"
PELVIS_BODY = "pelvis"

# Sites added by the builder for imitation and estimation: name -> (body, pos in body frame).
# Foot sites sit under the ankle at sole height, in the middle of the foot's contact area.
IMITATION_SITES: dict[str, tuple[str, tuple[float, float, float]]] = {
    "pelvis": ("pelvis", (0.0, 0.0, 0.0)),
    "torso": ("torso_link", (0.0, 0.0, 0.30)),
    "left_hip": ("left_hip_pitch_link", (0.0, 0.0, 0.0)),
    "left_knee": ("left_knee_link", (0.0, 0.0, 0.0)),
    "left_foot": ("left_ankle_link", (0.05, 0.0, -0.07)),
    "right_hip": ("right_hip_pitch_link", (0.0, 0.0, 0.0)),
    "right_knee": ("right_knee_link", (0.0, 0.0, 0.0)),
    "right_foot": ("right_ankle_link", (0.05, 0.0, -0.07)),
}
SITE_PREFIX = "site_"  # model site name = SITE_PREFIX + key above
# The foot sites double as the centre of each foot's contact area (heel capsule end
# x = -0.035 to toe bar x = 0.14 in the ankle frame, midpoint ~0.05) at sole height
# (capsule bottom -0.056 - 0.014 = -0.07): the CoS estimator uses them in single support.

# ----------------------------------------------------------------------------- SLs --
# The arms and their mounts are declared in husls_lib.backpack; these names are the thesis
# backpack's (TWO_ARMS, the trained variant's). Code that may see another backpack asks the robot.
SL_BACKPACK = TWO_ARMS
SL_SIDES: tuple[str, ...] = TWO_ARMS.arm_names                       # ("left", "right")
SL_PREFIX: dict[str, str] = {m.name: m.prefix for m in TWO_ARMS.mounts}
GEN3_JOINTS: tuple[str, ...] = _GEN3_JOINTS
SL_ARM_JOINTS: tuple[str, ...] = TWO_ARMS.arm_joints                  # 14, left arm first
SL_BACKPACK_BODY = "sl_backpack"
SL_GRIPPER_BODIES: dict[str, str] = TWO_ARMS.bodies("gripper")
SL_LOAD_BODIES: dict[str, str] = TWO_ARMS.bodies("load")
SL_GRIP_SITES: dict[str, str] = TWO_ARMS.bodies("grip")
# Gen3 joint limits (hardware-limit option of the scenarios): torques as the model's actuator
# forcerange carries them (32 N m joints 1-4, 13 N m joints 5-7, Kinova's continuous figures; the
# kortex_description URDF lists peak efforts 39 / 9), speeds from kortex_description's gen3 URDF
GEN3_SPEED_LIMITS = (1.3963,) * 4 + (1.2218,) * 3  # rad/s, joints 1-7 (80 / 70 deg/s)
GEN3_ARM_MASS = 8.1879  # kg, sum of Gen3 link masses in assets/kinova_gen3_2f85.xml
GRIPPER_MASS = 0.897    # kg, 2F-85 base + two fingers
GEN3_PAYLOAD = 4.0      # kg, Gen3's rated continuous payload at mid reach (2 kg at full reach; Kinova spec)
BACKPACK_MASS = 1.0     # kg, assets/sl_backpack.xml
SL_BARE_MASS = BACKPACK_MASS + TWO_ARMS.n_arms * (GEN3_ARM_MASS + GRIPPER_MASS)  # kg, ~19.2 (no held load)
SL_MASS_MAX = 40.0      # kg, largest supported backpack-system mass (curriculum tops out at 30)
LOAD_RADIUS = 0.035     # m, radius of the held-load sphere (its inertia is 2/5 m r^2)

# Arm poses (rad), Gen3 joints 1..7. The same vector is applied to both arms; the left arm
# is the mirror image of the right one, so the pose is exactly symmetric.  The grip-site
# target each pose was solved for (torso frame, right arm; m) is listed beside it and is
# checked in tests/test_robot.py.  Regenerate with `python -m husls_lib.robot --solve-poses`.
ARM_POSES: dict[str, tuple[float, ...]] = {
    "zero": (0.0,) * 7,  # all joints at 0: arms stretched out sideways (frame check)
    "neutral": (0.4365, 0.5944, 0.2698, 1.5240, 0.0643, 0.8860, 0.0000),
    "curriculum_1": (0.7233, 0.4427, 0.5432, 1.8573, 0.1522, 1.0239, 0.0000),
    "curriculum_2": (0.4885, 0.4538, 0.3530, 1.7421, 0.0922, 1.0129, 0.0000),
    "curriculum_3": (0.2975, 0.6449, 0.1680, 1.4756, 0.0370, 0.8585, 0.0000),
    # the curriculum's fourth and final phase *is* the static-payload scenario's pose
    "static_reach": (0.1598, 0.9675, 0.0553, 1.0830, 0.0112, 0.5825, 0.0000),
}
ARM_POSE_TARGETS: dict[str, tuple[float, float, float]] = {
    # balancer's neutral base pose: arms slightly forward and down
    "neutral": (0.25, -0.32, 0.05),
    # curriculum poses, close-to-body -> forward-reaching; the last is the static-payload
    # scenario's pose: grip 0.60 m ahead of the torso and 0.25 m *up* (it raises the whole-body
    # CoM by ~3 cm over neutral, unlike the thesis's "sloping downward" description)
    "curriculum_1": (-0.10, -0.33, 0.05),
    "curriculum_2": (0.10, -0.33, 0.08),
    "curriculum_3": (0.35, -0.30, 0.15),
    "static_reach": (0.60, -0.25, 0.25),
}
CURRICULUM_POSES: tuple[str, ...] = ("curriculum_1", "curriculum_2", "curriculum_3",
                                     "static_reach")  # phases 1-4; phase 4 = the static pose
POSE_NAMES: tuple[str, ...] = ("neutral",) + CURRICULUM_POSES  # the task poses (env, curriculum,
                                                               # scenarios, evaluation)
VARIANTS: tuple[str, ...] = ("baseline", "sl")

# ----------------------------------------------------------------------------- sim --
TIMESTEP = 0.004      # s, physics step (training and scenarios)
CONTROL_DT = 0.02     # s, policy/balancer step (5 physics steps)
GRAVITY = 9.81        # m/s^2


def arm_pose(name: str) -> np.ndarray:
    """Joint angles (7,) in rad of a named SL arm pose; ``ValueError`` for unknown names."""
    if name not in ARM_POSES:
        raise ValueError(f"unknown arm pose {name!r}; allowed: {sorted(ARM_POSES)}")
    return np.asarray(ARM_POSES[name], dtype=float)
