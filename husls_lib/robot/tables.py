"""Tables and checks of a built robot: the PD hold, DoF, masses, arm-pose grips."""
from __future__ import annotations

import mujoco
import numpy as np

from husls_lib import constants as C
from husls_lib.robot.model import Robot
from husls_lib.robot.poses import grip_in_torso


# ------------------------------------------------------------------------ PD hold --
def hold_rollout(robot: Robot, duration: float = 2.0, ctrl: np.ndarray | None = None) -> dict:
    """Simulate ``duration`` s from the standing keyframe with the actuators holding ``ctrl``
    (default :meth:`Robot.stand_ctrl`), native MuJoCo at the model's timestep.

    Returns arrays: ``time`` (T,) s, ``qpos`` (T, nq), ``qvel`` (T, nv), ``actuator_force``
    (T, nu) N m, ``ncon`` (T,), and ``unstable`` (bool): MuJoCo flagged a bad acceleration
    (it then resets the state). No policy acts, so the robot tips over after a while: H1's
    ankle gain (40 N m/rad) is far below the m g h (~450 N m/rad) a stiff stand needs. In the
    training variant only the feet touch the floor, so a fallen body sinks through it: only
    the time before the fall is meaningful there.
    """
    if not duration > 0:
        raise ValueError(f"duration {duration!r} s must be > 0")
    model = robot.model
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    if ctrl is not None:
        data.ctrl[:] = ctrl
    n = int(round(duration / model.opt.timestep))
    out = {"time": np.zeros(n), "qpos": np.zeros((n, model.nq)), "qvel": np.zeros((n, model.nv)),
           "actuator_force": np.zeros((n, model.nu)), "ncon": np.zeros(n, dtype=int)}
    for i in range(n):
        mujoco.mj_step(model, data)
        out["time"][i] = data.time
        out["qpos"][i] = data.qpos
        out["qvel"][i] = data.qvel
        out["actuator_force"][i] = data.actuator_force
        out["ncon"][i] = data.ncon
    out["unstable"] = bool(data.warning[mujoco.mjtWarning.mjWARN_BADQACC].number > 0)
    return out


# ------------------------------------------------------------------------- tables --
def dof_table(robot: Robot) -> list[dict]:
    """One row per actuated joint: group, joint, actuator, qpos index, range (rad),
    kp (N m/rad), kv (N m s/rad), torque limit (N m) and whether it is enforced."""
    model = robot.model
    rows = []
    groups = [("H1 leg", n) for n in C.H1_LEG_JOINTS] + [("H1 torso", n) for n in C.H1_TORSO_JOINTS]
    if robot.has_sl:
        groups += [(f"SL {m.name} arm", m.prefix + j) for m in robot.backpack.mounts for j in C.GEN3_JOINTS]
    for group, name in groups:
        j = model.joint(name)
        a = model.actuator(name)
        rows.append({
            "group": group, "joint": name, "qpos": int(j.qposadr[0]),
            "range_rad": (f"{j.range[0]:+.2f}..{j.range[1]:+.2f}" if model.jnt_limited[j.id]
                          else "unlimited"),
            "kp": float(a.gainprm[0]), "kv": float(-a.biasprm[2]),
            "torque_limit_Nm": float(a.forcerange[1]),
            "limit_on": bool(model.actuator_forcelimited[a.id]),
        })
    return rows


def _subtree_mass(model: mujoco.MjModel, body_ids) -> float:
    return float(model.body_mass[np.asarray(body_ids, int)].sum()) if len(body_ids) else 0.0


def mass_table(robot: Robot) -> list[dict]:
    """Subsystem masses in kg: H1, backpack, each arm, each gripper, held load, total."""
    model = robot.model
    names = [model.body(i).name for i in range(model.nbody)]
    pick = lambda pred: [i for i, n in enumerate(names) if pred(n)]  # noqa: E731
    rows = [("H1 (incl. welded arms)", pick(lambda n: n and not n.startswith("sl_")
                                            and n != "world"))]
    if robot.has_sl:
        rows.append(("backpack", pick(lambda n: n == C.SL_BACKPACK_BODY)))
        for side, pre in ((m.name, m.prefix) for m in robot.backpack.mounts):
            grip = {pre + "gripper", pre + "finger_left", pre + "finger_right"}
            rows.append((f"{side} Gen3 arm", pick(lambda n: n.startswith(pre) and n not in grip
                                                  and n != pre + "load")))
            rows.append((f"{side} 2F-85 gripper", pick(lambda n: n in grip)))
        rows.append(("held load", list(robot.idx.load_bodies)))
        rows.append(("SL system total", list(robot.idx.sl_bodies) + list(robot.idx.load_bodies)))
    out = [{"subsystem": label, "mass_kg": round(_subtree_mass(model, ids), 4)}
           for label, ids in rows]
    out.append({"subsystem": "robot total", "mass_kg": round(float(model.body_mass.sum()), 4)})
    return out


def pose_grip_table(robot: Robot, poses=None, side: str = "right") -> list[dict]:
    """One row per named arm pose: the ``side`` grip site's position (m) in the torso_link
    frame, standing, and its distance to the pose's target (NaN for a pose without one). ``poses``
    defaults to every name in ``constants.ARM_POSE_TARGETS``; needs the ``sl`` variant."""
    if not robot.has_sl:
        raise ValueError("pose_grip_table needs variant 'sl' (baseline has no SLs)")
    mount = robot.backpack.mount(side)  # ValueError naming the arms
    poses = list(C.ARM_POSE_TARGETS) if poses is None else list(poses)
    data = mujoco.MjData(robot.model)
    rows = []
    for pose in poses:
        data.qpos[:] = robot.stand_qpos(pose)  # arm_pose raises on unknown names
        mujoco.mj_kinematics(robot.model, data)
        grip = grip_in_torso(robot.model, data, side)
        target = np.asarray(C.ARM_POSE_TARGETS.get(pose, (np.nan,) * 3))  # "zero" has none
        if mount.mirrored:  # targets are given for the right arm; a mirrored arm mirrors y
            target = target * np.array([1.0, -1.0, 1.0])
        rows.append({"pose": pose, **{f"grip {a} (m)": round(float(g), 3) for a, g in zip("xyz", grip)},
                     "error to target (m)": round(float(np.linalg.norm(grip - target)), 4)})
    return rows


def format_table(rows: list[dict]) -> str:
    """Plain-text table of a list of equal-keyed dicts (for printing in notebooks/CLI)."""
    if not rows:
        return "(empty)"
    keys = list(rows[0])
    cells = [[f"{r[k]:.4g}" if isinstance(r[k], float) else str(r[k]) for k in keys] for r in rows]
    widths = [max(len(k), *(len(c[i]) for c in cells)) for i, k in enumerate(keys)]
    line = lambda vals: "  ".join(v.ljust(w) for v, w in zip(vals, widths))  # noqa: E731
    return "\n".join([line(keys), line(["-" * w for w in widths])] + [line(c) for c in cells])


