"""High-level balancing controller (thesis §2.3, Fig. balancing_logic).

State estimation (§2.4.1): whole-body CoM, contact phase per foot from the contact force,
per-foot CoP from the foot's ground-reaction wrench, and the centre of support (CoS).
Controller (§2.4.2): ``q_target = q_base - K_p^arm d_xy`` with ``d_xy = CoM_xy - CoS_xy``,
tracked by ``tau = K_p (q_target - q) - K_d qdot`` -- exactly the arm position servos of our
model, so the balancer's output is the arms' ``ctrl``; legs and torso keep the policy's
(control fusion).

The estimator math is written once with ``xp`` (numpy for recorded arrays, ``jax.numpy``
inside a jitted rollout). Wrench extraction from native MuJoCo contacts is
:func:`foot_wrenches`.

``K_p^arm`` is model-based: ``K_p^arm = g * pinv(J_xy)`` where ``J_xy`` (2, n) is the
whole-body CoM Jacobian with respect to the arm joints at the base pose, so a CoM-CoS error
``d`` asks the arms for a CoM shift of ``-g d`` (``g`` dimensionless; the arms carry only
part of the mass, so they realise a fraction of it). ``K_d`` is chosen for critical damping
from the joint-space inertia at the base pose (the thesis tuned for critically damped arm
motion).
"""
from __future__ import annotations

import dataclasses

import mujoco
import numpy as np

from husls_lib import constants as C
from husls_lib.robot import arm_pose

FLIGHT, LEFT, RIGHT, DOUBLE = 0, 1, 2, 3  # contact phases


MAX_GAIN = 5.0  # the largest balancer gain g a config takes: 10x the sweep's largest; more can only be a typo


@dataclasses.dataclass(frozen=True)
class BalanceConfig:
    """Balancer settings. Units: m, rad, N m/rad, N m s/rad, fraction of body weight."""
    gain: float = 0.02                # g: requested CoM shift per unit CoM-CoS error (dimensionless);
                                      # the thesis law's best gain in data/study/gain_sweep.json
                                      # (`scenarios --sweep`: median GCSM 0.0157 vs 0.0180 m off,
                                      # paired Wilcoxon p = 0.020, 10 tuning seeds, no fall)
    contact_threshold: float = 0.05   # fraction of body weight above which a foot is in contact
    kp_large: float = 500.0           # N m/rad, Gen3 joints 1-4 (the model's arm servos)
    kp_small: float = 100.0           # N m/rad, Gen3 joints 5-7
    damping_ratio: float = 1.0        # zeta for K_d (1 = critically damped)
    max_offset: float = 0.5           # rad, largest |q_target - q_base| per joint
    # Variants (ours; the defaults are the thesis's law, q_target = q_base - K_p^arm d_xy):
    filter_tau: float = 0.0           # s, first-order low-pass on the error before the law (0: off)
    axes: str = "xy"                  # error components used: "xy" (thesis), "x" (sagittal only:
                                      # world x, the walking direction), "y" (lateral only)
    error: str = "com"                # "com": d = CoM - CoS (thesis); "capture_point": the
                                      # instantaneous capture point CoM + v/omega0 - CoS (LIPM)

    def validated(self) -> "BalanceConfig":
        if not (np.isfinite(self.gain) and 0 <= self.gain <= MAX_GAIN):
            raise ValueError(f"gain {self.gain!r} must be a number in 0..{MAX_GAIN:g} (the sweep's largest is 0.5)")
        if not (np.isfinite(self.filter_tau) and self.filter_tau >= 0):
            raise ValueError(f"filter_tau {self.filter_tau!r} s must be a finite number >= 0")
        if self.axes not in AXIS_MASKS:
            raise ValueError(f"unknown axes {self.axes!r}; allowed: {list(AXIS_MASKS)}")
        if self.error not in ERRORS:
            raise ValueError(f"unknown error {self.error!r}; allowed: {list(ERRORS)}")
        return self


VARIANTS: dict[str, dict] = {  # name -> BalanceConfig fields (besides the gain): the law's variants
    "thesis": {},                              # q_target = q_base - K d, d = CoM - CoS
    "lowpass_0.8s": {"filter_tau": 0.8},       # d low-passed, tau 0.8 s (about one gait cycle)
    "sagittal": {"axes": "x"},                 # walking-direction error only
    "lateral": {"axes": "y"},                  # sideways error only
    "capture_point": {"error": "capture_point"},  # LIPM capture point instead of the CoM (ours)
}


def variant_config(name: str, gain: float = 0.02) -> "BalanceConfig":
    """The :class:`BalanceConfig` of law variant ``name`` (:data:`VARIANTS`) at ``gain``."""
    if name not in VARIANTS:
        raise ValueError(f"unknown balancer variant {name!r}; allowed: {list(VARIANTS)}")
    return BalanceConfig(gain=gain, **VARIANTS[name]).validated()


AXIS_MASKS: dict[str, tuple[float, float]] = {"xy": (1.0, 1.0), "x": (1.0, 0.0), "y": (0.0, 1.0)}
ERRORS: tuple[str, ...] = ("com", "capture_point")


def balance_error(com, com_vel, cos, error: str = "com", xp=np):
    """The stability indicator (..., 2) m the law acts on: ``CoM_xy - CoS_xy`` (thesis) or
    the capture-point error ``CoM_xy + v_xy / omega0 - CoS_xy`` with omega0 = sqrt(g / z_CoM)
    (com, com_vel, cos (..., 3) in m, m/s). NaN where the CoS is (flight)."""
    if error == "com":
        return com[..., :2] - cos[..., :2]
    omega0 = xp.sqrt(C.GRAVITY / com[..., 2:3])
    return com[..., :2] + com_vel[..., :2] / omega0 - cos[..., :2]


def command_error(cfg: BalanceConfig, d_raw, d_prev, dt: float, xp=np):
    """The error (2,) m the law uses this control step, from this step's raw error ``d_raw``
    and the previous command ``d_prev``: masked to ``cfg.axes`` and, with ``filter_tau`` > 0,
    low-passed (d += dt / (tau + dt) (d_raw - d)). A NaN error (flight) holds the previous
    command when filtering, else gives 0 (the base pose, as the thesis's law on no support)."""
    mask = xp.asarray(AXIS_MASKS[cfg.axes])
    finite = xp.isfinite(d_raw)
    if cfg.filter_tau > 0:
        target = xp.where(finite, d_raw, d_prev)
        d = d_prev + dt / (cfg.filter_tau + dt) * (target - d_prev)
    else:
        d = xp.where(finite, d_raw, 0.0)
    return d * mask


# --------------------------------------------------------------------- estimation --
def whole_body_com(body_mass, xipos, xp=np):
    """Whole-body CoM (..., 3) in m: mass-weighted body CoMs ``xipos`` (..., nbody, 3)."""
    m = xp.asarray(body_mass)
    return xp.sum(m[..., None] * xipos, axis=-2) / xp.sum(m, axis=-1, keepdims=True)


def contact_phase(fz_left, fz_right, body_weight, threshold: float = 0.05, xp=np):
    """Phase per sample: 0 flight, 1 left stance, 2 right stance, 3 double support.

    A foot is in contact when its vertical GRF exceeds ``threshold`` x body weight (N).
    """
    left = xp.asarray(fz_left) > threshold * body_weight
    right = xp.asarray(fz_right) > threshold * body_weight
    return left * 1 + right * 2


def foot_cop(force, torque, origin, rot, xp=np):
    """CoP (..., 3) in world of one foot from its wrench about the foot-sole frame.

    ``force``, ``torque`` (..., 3) are the ground-reaction wrench expressed in the foot frame
    (origin on the sole plane, z up); ``CoP_foot = [-T_y / F_z, T_x / F_z, 0]`` is mapped to
    world with ``origin`` (..., 3) and ``rot`` (..., 3, 3). NaN where F_z <= 0.
    """
    fz = force[..., 2]
    safe = xp.where(fz > 0, fz, 1.0)
    local = xp.stack([-torque[..., 1] / safe, torque[..., 0] / safe, xp.zeros_like(fz)], axis=-1)
    world = origin + xp.einsum("...ij,...j->...i", rot, local)
    return xp.where((fz > 0)[..., None], world, xp.nan)


def centre_of_support(phase, cop_left, cop_right, fz_left, fz_right, centre_left, centre_right,
                      xp=np):
    """CoS (..., 3) in m (thesis equation for CoS).

    Single support: the centre of the stance foot's contact area (``centre_*``, world).
    Double support: force-weighted mean of the two CoPs. Flight: NaN.
    """
    fz_left, fz_right = xp.asarray(fz_left), xp.asarray(fz_right)
    total = xp.where(fz_left + fz_right > 0, fz_left + fz_right, 1.0)[..., None]
    cl = xp.nan_to_num(cop_left)
    cr = xp.nan_to_num(cop_right)
    double = (fz_left[..., None] * cl + fz_right[..., None] * cr) / total
    ph = xp.asarray(phase)[..., None]
    return xp.where(ph == DOUBLE, double,
                    xp.where(ph == LEFT, centre_left, xp.where(ph == RIGHT, centre_right, xp.nan)))


def foot_wrenches(model: mujoco.MjModel, data: mujoco.MjData, idx) -> dict:
    """Ground-reaction wrench of each foot from native MuJoCo contacts (current step).

    Returns ``force`` and ``torque`` (2, 3) in each foot-sole frame (about the foot site),
    and the foot site's ``origin`` (2, 3) and ``rot`` (2, 3, 3) in world. Left foot first.
    The foot site is the centre of the foot's contact area (see ``constants``).
    """
    sites = [idx.sites["left_foot"], idx.sites["right_foot"]]
    origin = data.site_xpos[sites].copy()
    rot = data.site_xmat[sites].reshape(2, 3, 3).copy()
    force = np.zeros((2, 3))
    torque = np.zeros((2, 3))
    geoms = [set(idx.foot_geoms[0].tolist()), set(idx.foot_geoms[1].tolist())]
    f6 = np.zeros(6)
    for i in range(data.ncon):
        con = data.contact[i]
        for foot in (0, 1):
            if con.geom1 in geoms[foot] or con.geom2 in geoms[foot]:
                mujoco.mj_contactForce(model, data, i, f6)
                frame = con.frame.reshape(3, 3)  # rows: contact normal, tangents (world)
                f_world = frame.T @ f6[:3]        # force on geom2 from geom1
                if con.geom2 not in geoms[foot]:  # we want the force on the foot
                    f_world = -f_world
                f_local = rot[foot].T @ f_world
                r_local = rot[foot].T @ (con.pos - origin[foot])
                force[foot] += f_local
                torque[foot] += np.cross(r_local, f_local)
    return {"force": force, "torque": torque, "origin": origin, "rot": rot}


@dataclasses.dataclass(frozen=True)
class Estimate:
    """One control step's balance state (averaged over its physics substeps)."""
    com: np.ndarray        # (3,) m
    cos: np.ndarray        # (3,) m (NaN in flight)
    d_xy: np.ndarray       # (2,) m, CoM_xy - CoS_xy
    phase: int             # contact phase at the last substep
    fz: np.ndarray         # (2,) N, vertical GRF (left, right)
    cop: np.ndarray        # (2, 3) m per-foot CoP (NaN without contact)


def estimate(model, data, idx, body_weight: float, cfg: BalanceConfig = BalanceConfig()) -> dict:
    """Estimator outputs for the current native-MuJoCo state (one physics substep)."""
    w = foot_wrenches(model, data, idx)
    world_force = np.einsum("fij,fj->fi", w["rot"], w["force"])
    fz = world_force[:, 2]
    phase = int(contact_phase(fz[0], fz[1], body_weight, cfg.contact_threshold))
    cop = foot_cop(w["force"], w["torque"], w["origin"], w["rot"])
    centre = w["origin"]  # the foot sites mark each foot's contact-area centre
    cos = centre_of_support(phase, cop[0], cop[1], fz[0], fz[1], centre[0], centre[1])
    com = whole_body_com(carried_masses(model, data), data.xipos)
    return {"com": com, "cos": cos, "phase": phase, "fz": fz, "cop": cop}


def carried_masses(model, data) -> np.ndarray:
    """(nbody,) kg: ``model.body_mass``, with the place/pick box (:mod:`husls_lib.props`) counted
    only while the grasp weld holds it (a box on the table is not part of the robot's CoM)."""
    b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, C.PROP_BOX_BODY)
    if b < 0 or data.eq_active[model.eq(C.PROP_GRASP).id]:
        return model.body_mass
    mass = model.body_mass.copy()
    mass[b] = 0.0
    return mass


def average_estimates(samples: list[dict]) -> Estimate:
    """Average the substep estimates of one control step (NaN-aware for CoS and CoP)."""
    import warnings

    com = np.mean([s["com"] for s in samples], axis=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN slices stay NaN
        cos = np.nanmean([s["cos"] for s in samples], axis=0)
        cop = np.nanmean([s["cop"] for s in samples], axis=0)
    return Estimate(com, cos, com[:2] - cos[:2], int(samples[-1]["phase"]),
                    np.mean([s["fz"] for s in samples], axis=0), cop)


# --------------------------------------------------------------------- controller --
@dataclasses.dataclass(frozen=True)
class Balancer:
    """Arm-target law and PD gains, made once from the model at the base pose."""
    q_base: np.ndarray     # (n,) rad, base pose (every arm; n = 7 per arm, 14 for the thesis's two)
    K: np.ndarray          # (n, 2) rad/m, K_p^arm
    kp: np.ndarray         # (n,) N m/rad
    kd: np.ndarray         # (n,) N m s/rad (critically damped at the base pose)
    max_offset: float      # rad
    J_xy: np.ndarray | None = None  # (2, n) m/rad, CoM Jacobian w.r.t. the arm joints at the base pose

    def targets(self, d_xy, xp=np):
        """q_target (..., n) = q_base - K_p^arm d_xy, offsets limited to +-max_offset.

        A NaN error (no support, e.g. in flight) gives the base pose."""
        d = xp.nan_to_num(xp.asarray(d_xy))
        off = -xp.einsum("ij,...j->...i", xp.asarray(self.K), d)
        return xp.asarray(self.q_base) + xp.clip(off, -self.max_offset, self.max_offset)

    def torques(self, q_target, q, qdot, xp=np):
        """tau = K_p (q_target - q) - K_d qdot (Eq. pd_control), (..., n) N m."""
        return xp.asarray(self.kp) * (q_target - q) - xp.asarray(self.kd) * qdot


def com_jacobian_arms(model: mujoco.MjModel, qpos: np.ndarray, idx) -> np.ndarray:
    """(3, n) whole-body CoM Jacobian w.r.t. the n SL arm joints at ``qpos`` (m/rad)."""
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    jac = np.zeros((3, model.nv))
    mujoco.mj_jacSubtreeCom(model, data, jac, 0)  # body 0: the whole model
    return jac[:, idx.qvel_arm]


def make_balancer(robot, cfg: BalanceConfig = BalanceConfig(), base_pose: str = "neutral") -> Balancer:
    """Build :class:`Balancer` for an ``sl`` robot: K_p^arm = gain * pinv(J_xy) at the base
    pose, K_d = 2 zeta sqrt(K_p M_ii) with M_ii the arm joints' inertia (incl. armature)."""
    if not robot.has_sl:
        raise ValueError("the balancer needs the 'sl' variant (it moves the SL arms)")
    cfg.validated()
    model = robot.model
    qpos = robot.stand_qpos(base_pose)
    jxy = com_jacobian_arms(model, qpos, robot.idx)[:2]
    K = cfg.gain * np.linalg.pinv(jxy)
    kp = np.tile([cfg.kp_large] * 4 + [cfg.kp_small] * 3, robot.backpack.n_arms)  # per Gen3 arm
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    mii = np.diag(M)[robot.idx.qvel_arm]
    kd = 2.0 * cfg.damping_ratio * np.sqrt(kp * mii)
    return Balancer(arm_pose(base_pose, robot.backpack), K, kp, kd, cfg.max_offset, jxy)


def apply_gains(robot, balancer: Balancer) -> None:
    """Set the arm position servos of ``robot.model`` to the balancer's K_p and K_d."""
    m = robot.model
    for k, a in enumerate(robot.idx.ctrl_arm):
        m.actuator_gainprm[a, 0] = balancer.kp[k]
        m.actuator_biasprm[a, 1] = -balancer.kp[k]
        m.actuator_biasprm[a, 2] = -balancer.kd[k]


def body_weight(model: mujoco.MjModel) -> float:
    """Total weight in N (m g)."""
    return float(model.body_mass.sum() * C.GRAVITY)


# ------------------------------------------------------------------- authority --
def com_xy(model: mujoco.MjModel, qpos: np.ndarray) -> np.ndarray:
    """Whole-body CoM_xy (2,) in m at configuration ``qpos`` (kinematics only)."""
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    return whole_body_com(model.body_mass, data.xipos)[:2]


def requested_shift(balancer: Balancer, sl_target: np.ndarray) -> np.ndarray:
    """CoM_xy shift (..., 2) m the arm targets ``sl_target`` (..., n) ask for, to first order:
    ``J_xy (q_target - q_base)`` (= -g d while no offset is clipped)."""
    if balancer.J_xy is None:
        raise ValueError("this Balancer has no J_xy (made before it was stored)")
    return np.einsum("ij,...j->...i", balancer.J_xy, np.asarray(sl_target) - balancer.q_base)


def realised_shift(model: mujoco.MjModel, qpos: np.ndarray, arm_qpos_adr, q_base: np.ndarray) -> np.ndarray:
    """CoM_xy shift (T, 2) m the arms actually produce at recorded ``qpos`` (T, nq): the CoM
    minus the CoM with the arms put back at ``q_base`` (exact kinematics, NaN rows kept)."""
    out = np.full((len(qpos), 2), np.nan)
    for t, q in enumerate(np.asarray(qpos)):
        if not np.isfinite(q).all():
            continue
        home = q.copy()
        home[arm_qpos_adr] = q_base
        out[t] = com_xy(model, q) - com_xy(model, home)
    return out


def reachable_shift(robot, base_pose: str = "neutral", max_offset: float = 0.5) -> dict:
    """The largest CoM_xy shift (m) the arms can make from ``base_pose`` per direction
    (+x, -x, +y, -y) with every arm joint within +-``max_offset`` of the pose and inside its
    limits: each joint moved to the bound that the CoM Jacobian favours (the linear optimum
    over the box), then the shift measured with exact kinematics."""
    model, idx = robot.model, robot.idx
    qpos = robot.stand_qpos(base_pose)
    J = com_jacobian_arms(model, qpos, idx)[:2]
    jids = model.dof_jntid[idx.qvel_arm]
    lo = np.where(model.jnt_limited[jids], model.jnt_range[jids, 0], -np.inf)
    hi = np.where(model.jnt_limited[jids], model.jnt_range[jids, 1], np.inf)
    q0 = arm_pose(base_pose)
    base = com_xy(model, qpos)
    out = {}
    for name, u in (("+x", (1, 0)), ("-x", (-1, 0)), ("+y", (0, 1)), ("-y", (0, -1))):
        g = np.asarray(u, float) @ J
        q = np.clip(q0 + np.sign(g) * max_offset, lo, hi)
        moved = qpos.copy()
        moved[idx.qpos_arm] = q
        out[name] = float(np.asarray(u, float) @ (com_xy(model, moved) - base))
    return out


def d_by_phase(result: dict, seed_index: int | None = None) -> dict:
    """Mean |d_x| (sagittal) and |d_y| (lateral) of the recorded CoM-CoS error (m) per contact
    phase ("left", "right", "double"), over the valid steps of a scenario result."""
    seeds = range(len(result["valid"])) if seed_index is None else [seed_index]
    d = np.concatenate([result["d_xy"][s][np.asarray(result["valid"][s], bool)] for s in seeds])
    ph = np.concatenate([result["phase"][s][np.asarray(result["valid"][s], bool)] for s in seeds])
    out = {}
    for name, code in (("left", LEFT), ("right", RIGHT), ("double", DOUBLE)):
        m = (ph == code) & np.isfinite(d).all(axis=1)
        out[name] = {"steps": int(m.sum()),
                     "sagittal_m": float(np.mean(np.abs(d[m, 0]))) if m.any() else float("nan"),
                     "lateral_m": float(np.mean(np.abs(d[m, 1]))) if m.any() else float("nan")}
    return out
