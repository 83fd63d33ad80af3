"""SL arm poses: the grip site in the torso frame and the arm inverse kinematics.

The IK made ``constants.ARM_POSES`` (``python -m husls_lib.robot --solve-poses``)."""
from __future__ import annotations

import mujoco
import numpy as np

from husls_lib import constants as C
from husls_lib.robot.assembly import build_robot


# ---------------------------------------------------------------------- arm poses --
def grip_in_torso(model: mujoco.MjModel, data: mujoco.MjData, side: str = "right") -> np.ndarray:
    """Grip-site position (3,) in m of arm ``side`` (a backpack arm name), in the torso_link
    frame (kinematics must be current)."""
    torso = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, C.TORSO_BODY)
    site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, f"sl_{side}_grip")
    if site < 0:
        raise ValueError(f"the model has no arm {side!r} (no site sl_{side}_grip)")
    rot = data.xmat[torso].reshape(3, 3)
    return rot.T @ (data.site_xpos[site] - data.xpos[torso])


def solve_arm_pose(target, seeds: int = 24, rng_seed: int = 0) -> tuple[np.ndarray, float]:
    """Gen3 joint angles (7,) putting the right grip site at ``target`` (torso frame, m).

    Least squares over joint limits, from several random seeds; among the solutions that
    reach the target, prefers arms kept outside the torso's width and elbows out.
    Returns (angles, position error in m). Used to make ``constants.ARM_POSES``.
    """
    from scipy.optimize import least_squares

    robot = build_robot("sl", pose="zero")
    model, data = robot.model, mujoco.MjData(robot.model)
    right = C.SL_BACKPACK.arm_names.index("right")
    qadr = robot.idx.qpos_arm.reshape(-1, len(C.GEN3_JOINTS))[right]  # right arm
    jids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, C.SL_PREFIX["right"] + j)
            for j in C.GEN3_JOINTS]
    lo = np.where(model.jnt_limited[jids], model.jnt_range[jids, 0], -np.pi)
    hi = np.where(model.jnt_limited[jids], model.jnt_range[jids, 1], np.pi)
    arm_bodies = [i for i in range(model.nbody) if model.body(i).name.startswith("sl_right_")]
    target = np.asarray(target, float)

    def fk(q):
        data.qpos[:] = model.qpos0
        data.qpos[qadr] = q
        mujoco.mj_kinematics(model, data)

    def residual(q):
        fk(q)
        rot = data.xmat[robot.idx.torso_body].reshape(3, 3)
        rel = (data.xpos[arm_bodies] - data.xpos[robot.idx.torso_body]) @ rot
        inside = np.maximum(0.0, rel[:, 1] + 0.16)  # right arm links should stay at y < -0.16
        return np.concatenate([grip_in_torso(model, data) - target, 0.3 * inside,
                               0.01 * (q - 0.5 * (lo + hi))])

    rng = np.random.default_rng(rng_seed)
    best = None
    for _ in range(seeds):
        q0 = rng.uniform(0.7 * lo, 0.7 * hi)
        sol = least_squares(residual, q0, bounds=(lo, hi))
        if best is None or sol.cost < best.cost:
            best = sol
    fk(best.x)
    return best.x, float(np.linalg.norm(grip_in_torso(model, data) - target))


