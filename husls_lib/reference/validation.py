"""Validation of a generated walk and its periodic cycle: kinematic sanity, rates, slip,
seam closure, inverse-dynamics torques and a PD replay (dynamic plausibility).

Each check returns a number and, where a bound applies, whether it passes. The bounds are
stated in :data:`BOUNDS`.
"""
from __future__ import annotations

import mujoco
import numpy as np

from husls_lib import constants as C
from husls_lib import quat as Q
from husls_lib.reference.generator import TOE, GeneratedWalk
from husls_lib.reference.motion import Reference
from husls_lib.robot import arm_pose
from husls_lib.robot import build_robot

BOUNDS = {
    "joint_limit_violation_rad": 1e-6,   # IK solutions stay inside joint ranges
    "max_joint_rate_rad_s": 10.0,        # after resampling to the control rate
    "max_root_rate_rad_s": 10.0,         # root angular speed after resampling
    "touchdown_jump_rad": 0.1,           # largest per-frame change (20 ms) at a touchdown
    "stance_slip_m": 0.005,              # stance-foot drift while in contact
    "floor_penetration_m": 0.001,        # feet never more than this below the floor
    "seam_joint_rad": 0.01,              # cycle closure before blending
    "seam_root_m": 0.005,
}


def _fk(model, data, qpos_adr, q):
    data.qpos[:] = model.qpos0
    data.qpos[qpos_adr] = q
    mujoco.mj_kinematics(model, data)


def foot_checks(walk: GeneratedWalk, robot) -> dict:
    """Stance slip (m) of the contact point and the lowest foot point (m) over the walk."""
    model, data = robot.model, mujoco.MjData(robot.model)
    adr = np.r_[0:7, robot.idx.qpos_policy]
    sites = [robot.idx.sites["left_foot"], robot.idx.sites["right_foot"]]
    n = len(walk.qpos)
    point = np.empty((n, 2, 3))
    lowest = np.inf
    for k in range(n):
        _fk(model, data, adr, walk.qpos[k])
        for f, sid in enumerate(sites):
            local = np.array([TOE, 0, 0]) if walk.plan.pitch[k, f] > 1e-9 else np.zeros(3)
            point[k, f] = data.site_xpos[sid] + data.site_xmat[sid].reshape(3, 3) @ local
        for gid in robot.idx.foot_geoms.ravel():
            axis = data.geom_xmat[gid].reshape(3, 3)[:, 2]
            half, radius = model.geom_size[gid, 1], model.geom_size[gid, 0]
            lowest = min(lowest, data.geom_xpos[gid, 2] - abs(half * axis[2]) - radius)
    slip = 0.0
    for f in range(2):
        # segments of stance with one contact point (flat or toe)
        key = np.where(walk.plan.contact[:, f], 1 + (walk.plan.pitch[:, f] > 1e-9), 0)
        start = 0
        for k in range(1, n + 1):
            if k == n or key[k] != key[start]:
                if key[start]:
                    seg = point[start:k, f, :2]
                    slip = max(slip, float(np.linalg.norm(seg - seg[0], axis=1).max()))
                start = k
    return {"stance_slip_m": slip, "floor_penetration_m": float(max(0.0, -lowest)),
            "lowest_foot_point_m": float(lowest)}


def rate_checks(ref: Reference, touchdowns: np.ndarray | None = None) -> dict:
    """Joint/root rates (rad/s) and the per-frame jump at touchdown frames (rad)."""
    out = {"max_joint_rate_rad_s": float(np.abs(ref.joint_vel).max()),
           "max_root_rate_rad_s": float(np.linalg.norm(ref.qvel[:, 3:6], axis=1).max())}
    roll = np.asarray(Q.to_euler_xyz(ref.qpos[:, 3:7])[0])[:, None]
    angles = np.concatenate([ref.joint_pos, roll], axis=1)
    step = np.abs(np.diff(angles, axis=0)).max(axis=1)
    if ref.loop:
        step = np.append(step, np.abs(angles[0] - angles[-1]).max())
    td = np.flatnonzero(np.diff(ref.contact.astype(int), axis=0).max(axis=1) > 0) if touchdowns is None else touchdowns
    window = np.unique(np.clip(np.concatenate([td - 1, td, td + 1]), 0, len(step) - 1)) if len(td) else []
    out["touchdown_jump_rad"] = float(step[window].max()) if len(window) else 0.0
    out["max_frame_change_rad"] = float(step.max())
    return out


def limit_checks(qpos_h1: np.ndarray, robot) -> dict:
    """Largest joint-range violation (rad) of legs and torso over (T, 18) qpos."""
    model = robot.model
    jids = [model.joint(n).id for n in C.H1_POLICY_JOINTS]
    lo, hi = model.jnt_range[jids, 0], model.jnt_range[jids, 1]
    q = qpos_h1[:, 7:]
    viol = np.maximum(lo - q, 0) + np.maximum(q - hi, 0)
    margin = np.minimum(q - lo, hi - q).min(axis=0)
    return {"joint_limit_violation_rad": float(viol.max()),
            "min_limit_margin_rad": dict(zip(C.H1_POLICY_JOINTS, np.round(margin, 4).tolist()))}


def seam_checks(walk: GeneratedWalk) -> dict:
    """How well the extracted cycle closes by itself (before the seam blend)."""
    s = walk.cycle_frames(closing=True)
    a, b = walk.qpos[s.start], walk.qpos[s.stop - 1]
    return {"seam_joint_rad": float(np.abs(a[7:] - b[7:]).max()),
            "seam_root_m": float(np.abs(b[:3] - a[:3] - walk.cycle_shift).max()),
            "seam_root_rad": float(Q.angle_between(a[3:7], b[3:7]))}


def inverse_dynamics(ref: Reference, robot) -> dict:
    """Joint torques (N m) by inverse dynamics with constraints (contacts) disabled.

    The free joint then takes the residual wrench that the ground would have to supply, so
    these torques are an indication only. Compared with H1's real limits.
    """
    model = robot.model
    disable = model.opt.disableflags
    model.opt.disableflags = disable | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    data = mujoco.MjData(model)
    adr = np.r_[0:7, robot.idx.qpos_policy]
    vadr = np.r_[0:6, robot.idx.qvel_policy]
    n = ref.n_frames
    if ref.loop:
        qacc = (np.roll(ref.qvel, -1, axis=0) - np.roll(ref.qvel, 1, axis=0)) / (2 * ref.dt)
    else:
        qacc = np.gradient(ref.qvel, ref.dt, axis=0)
    tau = np.empty((n, len(C.H1_POLICY_JOINTS)))
    try:
        for k in range(n):
            data.qpos[:] = model.qpos0
            data.qpos[adr] = ref.qpos[k]
            data.qvel[:] = 0
            data.qvel[vadr] = ref.qvel[k]
            data.qacc[:] = 0
            data.qacc[vadr] = qacc[k]
            mujoco.mj_inverse(model, data)
            tau[k] = data.qfrc_inverse[robot.idx.qvel_policy]
    finally:
        model.opt.disableflags = disable
    peak = np.abs(tau).max(axis=0)
    limits = np.array([model.actuator(n).forcerange[1] for n in C.H1_POLICY_JOINTS])
    return {"peak_torque_Nm": dict(zip(C.H1_POLICY_JOINTS, np.round(peak, 1).tolist())),
            "peak_torque_over_limit": dict(zip(C.H1_POLICY_JOINTS, np.round(peak / limits, 3).tolist())),
            "within_h1_limits": bool(np.all(peak <= limits)), "torque": tau}


def pd_replay(ref: Reference, robot=None, seconds: float = 10.0, fall_height: float = 0.6,
              fall_tilt: float = 0.8) -> dict:
    """Replay the reference on the robot's PD servos (zero policy action) from frame 0.

    Each control step sets the servo targets to the reference joint angles and runs the
    physics substeps. Returns the control steps (and seconds) until a fall (pelvis below
    ``fall_height`` m or roll/pitch beyond ``fall_tilt`` rad), capped at ``seconds``.
    """
    robot = robot or build_robot("baseline", training=True)
    model = robot.model
    data = mujoco.MjData(model)
    substeps = int(round(ref.dt / model.opt.timestep))
    mujoco.mj_resetData(model, data)
    frame = ref.frame(0)
    data.qpos[np.r_[0:7, robot.idx.qpos_policy]] = frame["qpos"]
    data.qvel[np.r_[0:6, robot.idx.qvel_policy]] = frame["qvel"]
    if robot.has_sl:
        data.qpos[robot.idx.qpos_arm] = arm_pose(robot.config.pose)
        data.ctrl[robot.idx.ctrl_arm] = arm_pose(robot.config.pose)
    n_steps = int(round(seconds / ref.dt))
    survived = n_steps
    height = np.empty(n_steps)
    for i in range(n_steps):
        data.ctrl[robot.idx.ctrl_policy] = ref.frame(i + 1)["qpos"][7:]
        for _ in range(substeps):
            mujoco.mj_step(model, data)
        height[i] = data.qpos[2]
        roll, pitch, _ = Q.to_euler_xyz(data.qpos[3:7])
        if data.qpos[2] < fall_height or abs(roll) > fall_tilt or abs(pitch) > fall_tilt:
            survived = i + 1
            height = height[:i + 1]
            break
    return {"pd_replay_steps": int(survived), "pd_replay_seconds": survived * ref.dt,
            "pd_replay_fell": survived < n_steps, "pelvis_height": height}


def validate(walk: GeneratedWalk, cycle: Reference, full: Reference, robot=None,
             replay_seconds: float = 10.0) -> dict:
    """Every check on a generated walk: a flat report (numbers) plus ``passed`` per bound."""
    robot = robot or build_robot("baseline")
    report = {}
    report.update(limit_checks(walk.qpos, robot))
    report.update(foot_checks(walk, robot))
    rates_full = rate_checks(full)
    rates_cycle = rate_checks(cycle)
    report.update({k: max(rates_full[k], rates_cycle[k]) for k in rates_full})
    report.update(seam_checks(walk))
    inv = inverse_dynamics(cycle, robot)
    report.update({k: v for k, v in inv.items() if k != "torque"})
    replay = pd_replay(cycle, seconds=replay_seconds)
    report.update({k: v for k, v in replay.items() if k != "pelvis_height"})
    walk_replay = pd_replay(full, seconds=min(replay_seconds, full.duration))
    report["pd_replay_walk_seconds"] = walk_replay["pd_replay_seconds"]
    report["pd_replay_walk_fell"] = walk_replay["pd_replay_fell"]
    report["passed"] = {k: bool(report[k] <= b) for k, b in BOUNDS.items()}
    report["bounds"] = dict(BOUNDS)
    return report


def format_report(report: dict) -> str:
    """Human-readable validation report."""
    lines = ["check                         value        bound      ok"]
    for key, bound in BOUNDS.items():
        ok = "yes" if report["passed"][key] else "NO"
        lines.append(f"{key:<29} {report[key]:<12.5g} {bound:<10g} {ok}")
    lines.append(f"{'lowest_foot_point_m':<29} {report['lowest_foot_point_m']:.5g}")
    lines.append(f"{'seam_root_rad':<29} {report['seam_root_rad']:.5g}")
    lines.append("inverse-dynamics peak torque / H1 limit: " + ", ".join(
        f"{k} {v:.2f}" for k, v in report["peak_torque_over_limit"].items()))
    lines.append(f"PD replay of the cycle (zero policy action, from mid-stride): stayed up "
                 f"{report['pd_replay_steps']} control steps = {report['pd_replay_seconds']:.2f} s"
                 + (" (fell)" if report["pd_replay_fell"] else " (did not fall)"))
    lines.append(f"PD replay of the whole walk (from standing): stayed up "
                 f"{report['pd_replay_walk_seconds']:.2f} s"
                 + (" (fell)" if report["pd_replay_walk_fell"] else " (did not fall)"))
    return "\n".join(lines)
