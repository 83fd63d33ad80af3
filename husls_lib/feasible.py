"""Arm motions the hardware can make: one filter between any SL arm target stream and the servos.

A target stream (a curriculum's random sines, a bar condition, a scenario's arm hook, a balancer,
a manipulation task) asks for joint angles each 20 ms control step; a Gen3 joint moves at most
1.3963 rad/s (joints 1-4) or 1.2218 rad/s (joints 5-7) (kortex_description). The filter starts
from the arms' current pose and moves the command toward each new target by at most
``speed x dt`` per joint (a rate limit) and changes that speed by at most ``ACCEL x dt`` (so the
servos, which lag the command, do not overshoot the limit when a stream is ramped in or
saturates), braking to stop at a still target. A stream that starts away from the pose (a sine
at a random phase) is ramped in rather than jumped to; one faster than the joints becomes the
fastest smooth motion toward it; one within the limits passes unchanged, bit for bit
(``limit_step`` returns the target itself wherever it is reachable). Torques are limited by the
model's force ranges under ``--hardware-limits`` (``scenarios.ScenarioConfig.hardware_limits``).

    v_des = clip((q_target - q_cmd) / dt, +-min(v_max, sqrt(2 a |q_target - q_cmd|)))
    v_cmd += clip(v_des - v_cmd, +-a dt);  q_cmd += v_cmd dt       (q_cmd = q(0), v_cmd = 0 at the start)
"""
from __future__ import annotations

import mujoco
import numpy as np

from husls_lib import constants as C


def joint_speeds(n_arms: int = 2, scale: float = 1.0) -> np.ndarray:
    """(7 n_arms,) rad/s: Gen3's joint speed limits, arm by arm, times ``scale``."""
    if not (np.isfinite(scale) and 0 < scale <= 10):
        raise ValueError(f"speed scale {scale!r} must be in (0, 10] x Gen3's joint speeds")
    return np.tile(np.asarray(C.GEN3_SPEED_LIMITS, float), n_arms) * scale


# rad/s^2 the command may change its speed by: a smoothing choice (not a Gen3 figure) that keeps
# the servos' lag from overshooting the speed limit when a stream is ramped in or saturates. The
# torque limits bound the realised acceleration either way (the walking trunk shakes even held
# arm joints by more: the manipulation rows' arm_acc_p95). A task that follows a world-fixed point
# against the trunk's bob needs a larger one: ScenarioConfig.arm_accel.
ACCEL = 6.0
ACCEL_MAX = 1000.0  # rad/s^2, the largest filter acceleration accepted (in effect: speed limits only)


def check_accel(accel: float) -> float:
    """``accel`` (rad/s^2) if it is a usable filter acceleration, else ``ValueError``."""
    if not (np.isfinite(accel) and 0 < accel <= ACCEL_MAX):
        raise ValueError(f"arm acceleration {accel!r} rad/s^2 must be in (0, {ACCEL_MAX:g}]")
    return float(accel)


def limit_step(q_prev, v_prev, q_target, speed, dt: float = C.CONTROL_DT, accel: float = ACCEL, xp=np):
    """(q (n,) rad, v (n,) rad/s): the next feasible command from the previous one (``q_prev``,
    ``v_prev``) toward ``q_target`` (n,), at most ``speed`` (n,) rad/s and ``accel`` rad/s^2
    (braking so as to stop at a still target); exactly ``q_target`` wherever that is reachable
    within both limits (numpy or jax via ``xp``)."""
    err = q_target - q_prev
    v_want = err / dt
    brake = xp.sqrt(2.0 * accel * xp.abs(err))  # the fastest speed that can still stop at the target
    v_des = xp.clip(v_want, -xp.minimum(speed, brake), xp.minimum(speed, brake))
    v_new = v_prev + xp.clip(v_des - v_prev, -accel * dt, accel * dt)
    reach = (xp.abs(v_want) <= speed) & (xp.abs(v_want - v_prev) <= accel * dt)
    return xp.where(reach, q_target, q_prev + v_new * dt), xp.where(reach, v_want, v_new)


def limit_stream(q0, targets, speed, dt: float = C.CONTROL_DT, accel: float = ACCEL) -> np.ndarray:
    """(T, n) rad: a whole target stream ``targets`` (T, n) made feasible from pose ``q0`` (n,), at rest."""
    out, q = np.empty_like(np.asarray(targets, float)), np.asarray(q0, float)
    v = np.zeros_like(q)
    for t, target in enumerate(np.asarray(targets, float)):
        q, v = limit_step(q, v, target, speed, dt, accel)
        out[t] = q
    return out


def speed_ratio(q, dt: float = C.CONTROL_DT, speed=None) -> np.ndarray:
    """(T-1, n): |dq/dt| of a joint path ``q`` (T, n) rad over the joints' limits (1: at the limit)."""
    q = np.asarray(q, float)
    speed = joint_speeds(q.shape[1] // 7) if speed is None else np.asarray(speed, float)
    return np.abs(np.diff(q, axis=0)) / dt / speed


def acceleration_p95(qvel, dt: float = C.CONTROL_DT) -> float:
    """rad/s^2: over a joint velocity path ``qvel`` (T, n) rad/s, the worst joint's realised acceleration
    per step, its 95th percentile (NaN for fewer than two steps)."""
    qvel = np.asarray(qvel, float)
    return float(np.percentile(np.abs(np.diff(qvel, axis=0)).max(axis=1), 95)) / dt if len(qvel) > 1 else np.nan


def gravity_ratio(robot, qpos) -> np.ndarray:
    """(7 n_arms,): each arm joint's gravity torque at rest in ``qpos`` (nq,) over its actuator's torque
    limit, absolute (1 = the servo holds the pose at its limit; Gen3 32 / 13 N m)."""
    m, idx = robot.model, robot.idx
    data = mujoco.MjData(m)
    data.qpos[:] = qpos
    mujoco.mj_forward(m, data)  # zero velocity: qfrc_bias is gravity alone
    return np.abs(data.qfrc_bias[idx.qvel_arm] / m.actuator_forcerange[idx.ctrl_arm, 1])


def servo_modes(model, qpos, dofs, kp) -> np.ndarray:
    """(n,) Hz, ascending: the natural frequencies of position servos of stiffness ``kp`` (n,) N m/rad
    on joints ``dofs`` (n,) in ``qpos`` (nq,), the rest of the body held: sqrt(eig(M_dd^-1 K_p)) / 2 pi,
    M_dd those joints' block of the mass matrix (armature included). A servo follows a command well
    below its lowest mode and lags it by about 90 degrees at it (critically damped)."""
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    dofs, M = np.asarray(dofs), np.zeros((len(dofs), len(dofs)))
    for j, dof in enumerate(dofs):  # the block, column by column (M e_j)
        e, col = np.zeros(model.nv), np.zeros(model.nv)
        e[dof] = 1.0
        mujoco.mj_mulM(model, data, col, e)
        M[:, j] = col[dofs]
    return np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(M, np.diag(np.asarray(kp, float)))).real)) / (2 * np.pi)


class Limiter:
    """The filter with its state, for step-by-step callers (the scenario runner, the viewer):
    ``reset(q)`` at the arms' current pose, then ``__call__(target)`` each control step."""

    def __init__(self, n_arms: int = 2, scale: float = 1.0, dt: float = C.CONTROL_DT, accel: float = ACCEL):
        self.speed, self.dt, self.q, self.v = joint_speeds(n_arms, scale), float(dt), None, None
        self.accel = check_accel(accel)

    def reset(self, q) -> None:
        self.q = np.array(q, float)
        self.v = np.zeros_like(self.q)

    def __call__(self, target) -> np.ndarray:
        if self.q is None:
            raise ValueError("Limiter: call reset(q) with the arms' current pose first")
        self.q, self.v = limit_step(self.q, self.v, np.asarray(target, float), self.speed, self.dt, self.accel)
        return self.q.copy()


def speed_along(jac: np.ndarray, direction, speeds) -> float:
    """m/s: the fastest a point whose velocity is ``jac`` (3, n) m/rad @ qdot can move along ``direction``
    (3,) with every joint within ``speeds`` (n,) rad/s, nothing else moving (0 if it cannot move that way):

        max s  s.t.  J qdot = s u / |u|,  |qdot_i| <= speeds_i              (a linear program)"""
    from scipy.optimize import linprog

    J, u, w = np.asarray(jac, float), np.asarray(direction, float), np.asarray(speeds, float)
    if J.ndim != 2 or J.shape[0] != 3 or u.shape != (3,) or w.shape != (J.shape[1],) or not np.linalg.norm(u) > 0:
        raise ValueError(f"jac {J.shape} must be (3, n), direction {u.shape} a nonzero (3,), speeds {w.shape} (n,)")
    n = J.shape[1]
    res = linprog(np.r_[np.zeros(n), -1.0], A_eq=np.hstack([J, -(u / np.linalg.norm(u))[:, None]]), b_eq=np.zeros(3),
                  bounds=[(-v, v) for v in w] + [(0, None)], method="highs")
    return float(res.x[-1]) if res.success else 0.0


LIMIT_FIELDS = ("torque_ratio_peak", "torque_violation_steps", "speed_ratio_peak", "speed_violation_steps")


class LimitMonitor:
    """Per-trial hardware-limit report: every actuator's *requested* servo torque (before any
    clipping: ``K_p ctrl - K_p q - K_d qdot``) against its forcerange (Gen3 32 / 13 N m, H1's
    motors), and the SL arm joint speeds against Gen3's (constants.GEN3_SPEED_LIMITS); peak ratios
    (1 = at the limit) and the number of control steps above 1 (checked at the step's end)."""
    def __init__(self, robot):
        m = robot.model
        self.model, self.arm = m, robot.idx.qvel_arm
        self.torque_limit = np.abs(m.actuator_forcerange[:, 1])
        self.speed_limit = joint_speeds(robot.backpack.n_arms) if robot.has_sl else np.zeros(0)
        self.report = {"torque_ratio_peak": np.zeros(m.nu), "torque_violation_steps": np.zeros(m.nu, int),
                       "speed_ratio_peak": np.zeros(len(self.arm)),
                       "speed_violation_steps": np.zeros(len(self.arm), int)}

    def update(self, data) -> None:
        m, r = self.model, self.report
        request = (m.actuator_gainprm[:, 0] * data.ctrl + m.actuator_biasprm[:, 1] * data.actuator_length
                   + m.actuator_biasprm[:, 2] * data.actuator_velocity)
        tr = np.abs(request) / self.torque_limit
        r["torque_ratio_peak"] = np.maximum(r["torque_ratio_peak"], tr)
        r["torque_violation_steps"] += tr > 1
        if len(self.arm):
            sr = np.abs(data.qvel[self.arm]) / self.speed_limit
            r["speed_ratio_peak"] = np.maximum(r["speed_ratio_peak"], sr)
            r["speed_violation_steps"] += sr > 1
