"""Offline H1 walking reference: LIPM + ZMP preview control, footsteps, swing feet, IK.

Pipeline (thesis §2.2.2 imitates a LAFAN1 walk; we make our own because LAFAN1 cannot be
shipped): footstep plan -> ZMP reference -> CoM by preview control of the cart-table
model (Kajita et al. 2003) -> swing-foot trajectories -> whole-body inverse kinematics
(mink) -> a :class:`~husls_lib.reference.lafan.Clip` plus one periodic gait cycle.

H1 has no ankle roll: with both feet flat the pelvis can only move sideways by rolling
(hip roll), so the IK leaves pelvis roll free instead of forcing an infeasible pose.
"""
from __future__ import annotations

import dataclasses

import numpy as np
from scipy.linalg import solve_discrete_are

from husls_lib import constants as C
from husls_lib import quat as Q
from husls_lib.reference.lafan import LAFAN_H1_JOINTS, Clip
from husls_lib.robot import build_robot


@dataclasses.dataclass(frozen=True)
class GaitConfig:
    """Straight-walking gait and generator settings. Units: m, s, m/s."""
    speed: float = 1.0            # m/s, mean forward speed
    cycle: float = 0.8            # s, gait cycle (two steps)
    double_support: float = 0.15  # fraction of the cycle with both feet down (two phases)
    swing_height: float = 0.08    # m, swing-foot apex above the floor
    toe_off: float = 0.3          # rad, foot pitch (heel up) at lift-off, rolling about the toe
    foot_y: float = 0.2029        # m, lateral foot-site position (under the hip-pitch joints)
    zmp_inset: float = 0.03       # m, ZMP lateral offset from the foot centre toward the midline
    com_height: float = 0.92      # m, LIPM CoM height z_c
    n_cycles: int = 5             # steady gait cycles walked (the extracted cycle is the middle one)
    start_shift: float = 0.2      # s, initial double support moving the ZMP onto the first stance foot
    preview: float = 1.6          # s, preview horizon (also the standing hold at start and end)
    rate: float = 150.0           # Hz, generator rate (a multiple of 30 fps and 50 Hz)
    qe: float = 1.0               # preview control: ZMP tracking-error weight
    r: float = 1e-6               # preview control: jerk weight
    ik_iterations: int = 30       # max IK iterations per frame
    ik_tol: float = 1e-5          # IK stop: task-error norm

    @property
    def step_time(self) -> float:
        return self.cycle / 2

    @property
    def ds_time(self) -> float:
        """s, one double-support phase."""
        return self.double_support * self.cycle / 2

    @property
    def ss_time(self) -> float:
        """s, one single-support (swing) phase."""
        return self.step_time - self.ds_time

    @property
    def step_length(self) -> float:
        """m, foot-to-foot distance along x at touchdown."""
        return self.speed * self.step_time

    def validated(self) -> "GaitConfig":
        if not 0 < self.double_support < 1:
            raise ValueError(f"double_support {self.double_support!r} must be in (0, 1)")
        for name in ("speed", "cycle", "swing_height", "com_height", "preview", "rate"):
            if not getattr(self, name) > 0:
                raise ValueError(f"{name} {getattr(self, name)!r} must be > 0")
        if self.n_cycles < 2:
            raise ValueError(f"n_cycles {self.n_cycles!r} must be >= 2 (lead-in + extracted cycle)")
        for name in ("cycle", "ds_time", "start_shift", "preview"):
            steps = getattr(self, name) * self.rate
            if abs(steps - round(steps)) > 1e-6:
                raise ValueError(f"{name} = {getattr(self, name)} s is not a whole number of "
                                 f"generator frames at {self.rate} Hz")
        return self


# --------------------------------------------------------------------- footsteps --
@dataclasses.dataclass(frozen=True)
class GaitPlan:
    """Time-indexed plan at the generator rate. N frames."""
    t: np.ndarray          # (N,) s
    zmp: np.ndarray        # (N, 2) m, ZMP reference (x, y)
    feet: np.ndarray       # (N, 2, 3) m, foot-site targets (left, right)
    pitch: np.ndarray      # (N, 2) rad, foot pitch targets (toe-off; 0 = flat)
    contact: np.ndarray    # (N, 2) bool, stance flags (toe-off counts as stance)
    cycle_start: int       # frame where the extracted cycle starts (a left-swing lift-off)
    cycle_frames: int      # frames in one cycle


TOE = 0.09  # m, bottom of the toe capsule ahead of the foot site (foot frame x); toe-off pivot


def _quintic(s):
    """Smooth 0 -> 1 with zero velocity and acceleration at both ends."""
    return s ** 3 * (10 - 15 * s + 6 * s ** 2)


def _add_toe_off(feet: np.ndarray, pitch: np.ndarray, swings, n_ds: int, n_ss: int,
                 angle: float) -> None:
    """Roll each foot about its toe before lift-off (heel up to ``angle`` over the preceding
    double support), then level it during the first half of the swing. In place."""
    for side, i0 in swings:  # i0: first swing frame
        ramp = [(i0 - n_ds + k, _quintic((k + 1) / n_ds)) for k in range(n_ds)]
        decay = [(i0 + k, 1 - _quintic((k + 1) / (n_ss // 2))) for k in range(n_ss // 2)]
        for i, a in ramp + decay:
            th = angle * a
            toe = feet[i, side] + np.array([TOE, 0.0, 0.0])  # toe point follows the nominal path
            feet[i, side] = toe + np.array([-TOE * np.cos(th), 0.0, TOE * np.sin(th)])
            pitch[i, side] = th


def plan_gait(cfg: GaitConfig) -> GaitPlan:
    """Footsteps, ZMP reference and swing-foot targets for straight walking along +x.

    Stand (preview horizon) -> shift ZMP onto the right foot -> left steps first: half a
    stride, then full strides for ``n_cycles`` cycles -> a closing step bringing the feet
    together -> shift ZMP to the middle -> stand (preview horizon).
    """
    cfg.validated()
    dt = 1.0 / cfg.rate
    n_ss = int(round(cfg.ss_time * cfg.rate))
    n_ds = int(round(cfg.ds_time * cfg.rate))
    L, w, h = cfg.step_length, cfg.foot_y, cfg.swing_height
    zy = w - cfg.zmp_inset  # ZMP lateral magnitude
    feet = np.array([[0.0, w, 0.0], [0.0, -w, 0.0]])
    zmp = [np.zeros(2)]
    foot_track = [feet.copy()]
    contact = [np.array([True, True])]

    def hold(n, z):
        for _ in range(n):
            zmp.append(np.asarray(z, float)); foot_track.append(feet.copy())
            contact.append(np.array([True, True]))

    def shift(n, z0, z1):
        for k in range(1, n + 1):
            a = _quintic(k / n)
            zmp.append((1 - a) * np.asarray(z0) + a * np.asarray(z1)); foot_track.append(feet.copy())
            contact.append(np.array([True, True]))

    swings = []

    def swing(side, x_to):
        swings.append((side, len(zmp)))
        stance = 1 - side
        z_st = np.array([feet[stance, 0], zy if stance == 0 else -zy])
        x_from = feet[side, 0]
        for k in range(1, n_ss + 1):
            s = k / n_ss
            f = feet.copy()
            f[side, 0] = x_from + (x_to - x_from) * _quintic(s)
            f[side, 2] = h * 64 * s ** 3 * (1 - s) ** 3
            zmp.append(z_st); foot_track.append(f); contact.append(np.array([side != 0, side != 1]))
        feet[side, 0] = x_to

    n_hold = int(round(cfg.preview * cfg.rate))
    hold(n_hold - 1, [0.0, 0.0])
    shift(int(round(cfg.start_shift * cfg.rate)), [0.0, 0.0], [0.0, -zy])
    steps = [(0, L)]  # (side, landing x): 0 = left, 1 = right
    for k in range(1, 2 * cfg.n_cycles + 1):
        side = k % 2
        steps.append((side, steps[-1][1] + L))
    last_side = 1 - steps[-1][0]
    steps.append((last_side, steps[-1][1]))  # closing step: feet side by side
    first = 2 * max(1, cfg.n_cycles // 2)  # a full-stride left swing mid-walk (even = left)
    cycle_start = None
    for i, (side, x_to) in enumerate(steps):
        if i == first:
            cycle_start = len(zmp)
        swing(side, x_to)
        new_stance = np.array([feet[side, 0], zy if side == 0 else -zy])
        old = zmp[-1]
        target = new_stance if i < len(steps) - 1 else np.array([feet[side, 0], 0.0])
        shift(n_ds, old, target)
    hold(n_hold, zmp[-1])
    t = np.arange(len(zmp)) * dt
    foot_track = np.asarray(foot_track)
    pitch = np.zeros((len(t), 2))
    _add_toe_off(foot_track, pitch, swings, n_ds, n_ss, cfg.toe_off)
    return GaitPlan(t, np.asarray(zmp), foot_track, pitch, np.asarray(contact),
                    int(cycle_start), int(round(cfg.cycle * cfg.rate)))


# ------------------------------------------------------------- preview control --
def preview_gains(dt: float, com_height: float, horizon: int, qe: float = 1.0, r: float = 1e-6):
    """Gains of ZMP preview control with integral action (Kajita et al. 2003).

    Cart-table model, state x = [c, c', c''], jerk input u, output p = c - z_c/g c''.
    Returns (Gi scalar, Gx (3,), Gd (horizon,)) for
    ``u_k = -Gi sum_i (p_i - p_ref_i) - Gx x_k - sum_j Gd_j p_ref_{k+j}``.
    """
    A = np.array([[1, dt, dt ** 2 / 2], [0, 1, dt], [0, 0, 1]])
    B = np.array([[dt ** 3 / 6], [dt ** 2 / 2], [dt]])
    Cm = np.array([[1, 0, -com_height / C.GRAVITY]])
    # Augmented system (integrated error + state increments).
    At = np.block([[np.eye(1), Cm @ A], [np.zeros((3, 1)), A]])
    Bt = np.vstack([Cm @ B, B])
    It = np.vstack([np.eye(1), np.zeros((3, 1))])
    Qt = np.zeros((4, 4)); Qt[0, 0] = qe
    P = solve_discrete_are(At, Bt, Qt, np.array([[r]]))
    S = np.linalg.inv(r + Bt.T @ P @ Bt)
    K = S @ Bt.T @ P @ At
    Gi, Gx = float(K[0, 0]), K[0, 1:]
    Ac = At - Bt @ K
    X = -Ac.T @ P @ It
    Gd = np.empty(horizon)
    Gd[0] = -Gi
    for j in range(1, horizon):
        Gd[j] = (S @ Bt.T @ X).item()
        X = Ac.T @ X
    return Gi, Gx, Gd


def preview_track(zmp_ref: np.ndarray, dt: float, com_height: float, horizon: int,
                  qe: float = 1.0, r: float = 1e-6):
    """CoM (N, 2), CoM velocity (N, 2) and model ZMP (N, 2) tracking ``zmp_ref`` (N, 2).

    The reference is held at its last value beyond the end (preview needs the future).
    """
    Gi, Gx, Gd = preview_gains(dt, com_height, horizon, qe, r)
    A = np.array([[1, dt, dt ** 2 / 2], [0, 1, dt], [0, 0, 1]])
    B = np.array([dt ** 3 / 6, dt ** 2 / 2, dt])
    Cm = np.array([1, 0, -com_height / C.GRAVITY])
    n = len(zmp_ref)
    padded = np.concatenate([zmp_ref, np.repeat(zmp_ref[-1:], horizon, axis=0)])
    x = np.zeros((3, 2)); x[0] = zmp_ref[0]
    err = np.zeros(2)
    com, vel, zmp = np.empty((n, 2)), np.empty((n, 2)), np.empty((n, 2))
    for k in range(n):
        p = Cm @ x
        com[k], vel[k], zmp[k] = x[0], x[1], p
        err += p - zmp_ref[k]
        u = -Gi * err - Gx @ x - Gd @ padded[k + 1:k + 1 + horizon]
        x = A @ x + np.outer(B, u)
    return com, vel, zmp


# ------------------------------------------------------------------------------ IK --
def solve_walk_ik(cfg: GaitConfig, plan: GaitPlan, com_xy: np.ndarray, robot=None,
                  progress: bool = False) -> np.ndarray:
    """Whole-body IK of every plan frame: (N, 18) H1 qpos (root + legs + torso).

    Tasks (mink): both foot sites at their targets, flat and heading +x (cost 10); CoM at
    (com_xy, z_c) (cost 10); pelvis pitch and yaw level (cost 1; roll free); a weak posture
    prior (torso joint held at 0 strongly). Joint limits are hard constraints.
    """
    import mink

    robot = robot or build_robot("baseline")
    model = robot.model
    config = mink.Configuration(model)
    config.update(robot.stand_qpos())
    feet = [mink.FrameTask(C.SITE_PREFIX + f"{s}_foot", "site", position_cost=10.0,
                           orientation_cost=10.0) for s in ("left", "right")]
    com = mink.ComTask(cost=10.0)
    pelvis = mink.FrameTask(C.PELVIS_BODY, "body", position_cost=0.0,
                            orientation_cost=[0.0, 1.0, 1.0])
    posture_cost = np.zeros(model.nv)
    posture_cost[robot.idx.qvel_policy] = 1e-3
    posture_cost[robot.idx.qvel_policy[C.H1_POLICY_JOINTS.index("torso")]] = 1.0
    posture = mink.PostureTask(model, cost=posture_cost)
    posture.set_target(robot.stand_qpos())
    pelvis.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.identity(), np.zeros(3)))
    tasks = [*feet, com, pelvis, posture]
    limits = [mink.ConfigurationLimit(model)]
    qpos_adr = np.r_[0:7, robot.idx.qpos_policy]
    out = np.empty((len(plan.t), 18))
    frames = range(len(plan.t))
    if progress:
        from tqdm.auto import tqdm
        frames = tqdm(frames, desc="IK", unit="frame")
    for k in frames:
        for i, task in enumerate(feet):
            task.set_target(mink.SE3.from_rotation_and_translation(
                mink.SO3.from_y_radians(plan.pitch[k, i]), plan.feet[k, i]))
        com.set_target(np.array([com_xy[k, 0], com_xy[k, 1], cfg.com_height]))
        for _ in range(cfg.ik_iterations * (20 if k == 0 else 1)):  # converge fully at start
            v = mink.solve_ik(config, tasks, 1.0, solver="daqp", damping=1e-6, limits=limits)
            config.integrate_inplace(v, 1.0)
            err = np.concatenate([t.compute_error(config) for t in (*feet, com)])
            if np.linalg.norm(err) < cfg.ik_tol:
                break
        out[k] = config.q[qpos_adr]
    return out


# --------------------------------------------------------------------- generate --
def clip_from_qpos(qpos: np.ndarray, fps: float) -> Clip:
    """LAFAN-layout :class:`Clip` from (T, 18) H1 qpos (root + legs + torso; arms 0)."""
    joints = np.zeros((len(qpos), len(LAFAN_H1_JOINTS)))
    for j, name in enumerate(C.H1_POLICY_JOINTS):
        joints[:, LAFAN_H1_JOINTS.index(name)] = qpos[:, 7 + j]
    return Clip(float(fps), qpos[:, :3].copy(), Q.normalize(qpos[:, 3:7]), joints)


@dataclasses.dataclass(frozen=True)
class GeneratedWalk:
    """Output of :func:`generate_walk` at the generator rate."""
    config: GaitConfig
    plan: GaitPlan
    com_xy: np.ndarray     # (N, 2) m, preview-control CoM
    zmp_xy: np.ndarray     # (N, 2) m, cart-table ZMP of that CoM
    qpos: np.ndarray       # (N, 18) IK result (root + legs + torso)

    def clip(self, fps: float | None = None, frames: slice | None = None) -> Clip:
        """The walk as a LAFAN-layout :class:`Clip` (H1 arms at 0) at ``fps`` (a divisor of
        the generator rate; default the generator rate)."""
        fps = fps or self.config.rate
        step = self.config.rate / fps
        if abs(step - round(step)) > 1e-9:
            raise ValueError(f"fps {fps} must divide the generator rate {self.config.rate}")
        return clip_from_qpos(self.qpos[frames or slice(None)][::int(round(step))], fps)

    def cycle_frames(self, closing: bool = False) -> slice:
        """Generator frames of the extracted gait cycle (``closing``: include the frame one
        period later, which equals the first shifted by one stride)."""
        s = self.plan.cycle_start
        return slice(s, s + self.plan.cycle_frames + (1 if closing else 0))

    @property
    def cycle_shift(self) -> np.ndarray:
        """(3,) m, root translation over one cycle (one stride along x)."""
        return np.array([2 * self.config.step_length, 0.0, 0.0])


def generate_walk(cfg: GaitConfig | None = None, progress: bool = False) -> GeneratedWalk:
    """Run the whole generator (plan -> preview control -> IK). ~10-30 s on a laptop CPU."""
    cfg = (cfg or GaitConfig()).validated()
    plan = plan_gait(cfg)
    horizon = int(round(cfg.preview * cfg.rate))
    com, _, zmp = preview_track(plan.zmp, 1.0 / cfg.rate, cfg.com_height, horizon, cfg.qe, cfg.r)
    qpos = solve_walk_ik(cfg, plan, com, progress=progress)
    return GeneratedWalk(cfg, plan, com, zmp, qpos)
