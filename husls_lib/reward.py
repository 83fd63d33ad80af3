"""The imitation reward of thesis Table reward_weights, one pure function per term.

``R_t = sum_k w_k exp(-alpha_k ||f_k(s_t) - f_k(s*_t)||^2)`` for the imitation terms, plus
survival per step and a fall penalty (Eq. imitation reward, Fig. imitation_loop).

One term is ours, not the thesis's, and is off by default (``w_root = 0``): a root
tracking term on the pelvis's world-frame heading (yaw) and horizontal velocity. The
thesis's relative-site terms do not see heading, and with its weights a policy learns to
survive while turning away from the reference direction; ``w_root > 0`` (the ``heading``
training option) is the named deviation that fixes this (see docs/results.md, "Walking policies").

The weights are the thesis's; the ``alpha_k`` are ours (the thesis does not give them):
chosen so that a typical early-training error (0.1 rad per joint, 5 cm per site, ...) gives
a term value near 0.5, i.e. the exponential still has slope there. All functions take
``xp`` (``numpy`` or ``jax.numpy``).
"""
from __future__ import annotations

import dataclasses
from typing import Callable

import numpy as np

from husls_lib import quat as Q


@dataclasses.dataclass(frozen=True)
class RewardConfig:
    """Weights (thesis Table reward_weights) and kernel widths alpha (ours)."""

    w_joint_pos: float = 0.05     # joint position match
    w_joint_vel: float = 0.01     # joint velocity match
    w_site_pos: float = 0.1       # relative site position match
    w_site_quat: float = 0.05     # relative site quaternion match
    w_site_vel: float = 0.01      # relative site velocity match
    w_survival: float = 5.0       # per step alive
    w_fall: float = 4.0           # penalty on the step the robot falls
    w_root: float = 0.0           # ours, off in the thesis: root heading + velocity match
    alpha_joint_pos: float = 5.0    # 1/rad^2   (11 joints x 0.1 rad -> 0.58)
    alpha_joint_vel: float = 0.05   # s^2/rad^2 (11 joints x 1 rad/s -> 0.58)
    alpha_site_pos: float = 40.0    # 1/m^2     (8 sites x 5 cm -> 0.45)
    alpha_site_quat: float = 2.0    # 1/rad^2   (8 sites x 0.2 rad -> 0.73)
    alpha_site_vel: float = 0.5     # s^2/m^2   (8 sites x 0.5 m/s -> 0.37)
    alpha_root_yaw: float = 10.0    # 1/rad^2   (0.2 rad heading error -> 0.67)
    alpha_root_vel: float = 2.0     # s^2/m^2   (0.3 m/s velocity error -> 0.84)
    kernel: str = "sum"             # "sum": exp(-alpha * sum of squared errors) (ours);
                                    # "mean": exp(-alpha * mean of squared errors) (LocoMuJoCo's
                                    # MimicReward; use with :func:`locomujoco_config`'s alphas)

    def validated(self) -> "RewardConfig":
        if self.kernel not in KERNELS:
            raise ValueError(f"unknown reward kernel {self.kernel!r}; allowed: {list(KERNELS)}")
        for f in dataclasses.fields(self):
            v = getattr(self, f.name)
            if f.name != "kernel" and not (np.isfinite(v) and v >= 0):
                raise ValueError(f"reward {f.name} {v!r} must be a finite number >= 0")
        return self


KERNELS: tuple[str, ...] = ("sum", "mean")
# LocoMuJoCo v1 MimicReward kernel widths (qpos, qvel, relative site pos/quat/vel).
LOCOMUJOCO_ALPHAS = {"alpha_joint_pos": 10.0, "alpha_joint_vel": 2.0, "alpha_site_pos": 100.0,
                     "alpha_site_quat": 10.0, "alpha_site_vel": 0.1}


def locomujoco_config(**overrides) -> RewardConfig:
    """The thesis's weights with LocoMuJoCo's kernel: ``w exp(-alpha mean(squared error))``,
    alpha = 10 (qpos), 2 (qvel), 100 (site pos), 10 (site quat angle), 0.1 (site vel; ours
    is linear velocity only, LocoMuJoCo's also angular)."""
    return RewardConfig(kernel="mean", **{**LOCOMUJOCO_ALPHAS, **overrides}).validated()


def kernel(sq_err, alpha, xp=np):
    """exp(-alpha * squared error): 1 for perfect tracking."""
    return xp.exp(-alpha * sq_err)


def reduce_sq(sq, axis, how: str = "sum", xp=np):
    """Squared errors reduced over ``axis``: their sum (ours) or mean (LocoMuJoCo)."""
    return xp.sum(sq, axis=axis) if how == "sum" else xp.mean(sq, axis=axis)


def joint_pos_term(q, q_ref, alpha, xp=np, how: str = "sum"):
    """Joint-position match; q, q_ref (..., J) rad."""
    return kernel(reduce_sq((q - q_ref) ** 2, -1, how, xp), alpha, xp)


def joint_vel_term(qd, qd_ref, alpha, xp=np, how: str = "sum"):
    """Joint-velocity match; (..., J) rad/s."""
    return kernel(reduce_sq((qd - qd_ref) ** 2, -1, how, xp), alpha, xp)


def site_pos_term(p, p_ref, alpha, xp=np, how: str = "sum"):
    """Relative site-position match; (..., S, 3) m, relative to the torso site."""
    return kernel(reduce_sq((p - p_ref) ** 2, (-2, -1), how, xp), alpha, xp)


def site_quat_term(quat, quat_ref, alpha, xp=np, how: str = "sum"):
    """Relative site-orientation match; (..., S, 4); error = rotation angle (rad) per site."""
    return kernel(reduce_sq(Q.angle_between(quat, quat_ref, xp) ** 2, -1, how, xp), alpha, xp)


def site_vel_term(v, v_ref, alpha, xp=np, how: str = "sum"):
    """Relative site-velocity match; (..., S, 3) m/s."""
    return kernel(reduce_sq((v - v_ref) ** 2, (-2, -1), how, xp), alpha, xp)


def root_term(yaw, yaw_ref, v_xy, v_xy_ref, alpha_yaw, alpha_vel, xp=np):
    """Root tracking (ours): yaw (...,) rad, world horizontal velocity v_xy (..., 2) m/s."""
    dyaw = xp.arctan2(xp.sin(yaw - yaw_ref), xp.cos(yaw - yaw_ref))  # wrapped to (-pi, pi]
    return kernel(dyaw ** 2, alpha_yaw, xp) * kernel(xp.sum((v_xy - v_xy_ref) ** 2, axis=-1), alpha_vel, xp)


@dataclasses.dataclass(frozen=True)
class RewardTerm:
    """One row of the reward: its weight is ``RewardConfig.w_<name>`` (and its width, if any,
    ``alpha_<name>``); the training log has a column ``term_<name>``; ``imitation`` terms are
    reported per condition by the walking bar (husls_lib.evaluate)."""

    name: str          # term name
    value: Callable    # (sim, ref, fell, cfg, xp) -> unweighted value (...,)
    imitation: bool    # an imitation (tracking) term
    sign: float = 1.0  # +1 a reward, -1 a penalty


def _root(s, r, fell, c, xp):
    return root_term(s["root_yaw"], r["root_yaw"], s["root_vel"], r["root_vel"], c.alpha_root_yaw, c.alpha_root_vel, xp)


# the reward's terms, in log order (sum order of :func:`total`); a new term = a row, its function
# and its w_/alpha_ fields in RewardConfig
REWARD_TERMS: tuple[RewardTerm, ...] = (
    RewardTerm("joint_pos", lambda s, r, f, c, xp: joint_pos_term(s["joint_pos"], r["joint_pos"], c.alpha_joint_pos,
                                                                  xp, c.kernel), True),
    RewardTerm("joint_vel", lambda s, r, f, c, xp: joint_vel_term(s["joint_vel"], r["joint_vel"], c.alpha_joint_vel,
                                                                  xp, c.kernel), True),
    RewardTerm("site_pos", lambda s, r, f, c, xp: site_pos_term(s["site_pos"], r["site_pos"], c.alpha_site_pos,
                                                                xp, c.kernel), True),
    RewardTerm("site_quat", lambda s, r, f, c, xp: site_quat_term(s["site_quat"], r["site_quat"], c.alpha_site_quat,
                                                                  xp, c.kernel), True),
    RewardTerm("site_vel", lambda s, r, f, c, xp: site_vel_term(s["site_vel"], r["site_vel"], c.alpha_site_vel,
                                                                xp, c.kernel), True),
    RewardTerm("root", _root, False),  # ours (w_root = 0: off, as in the thesis)
    RewardTerm("survival", lambda s, r, fell, c, xp: 1.0 - fell, False),
    RewardTerm("fall", lambda s, r, fell, c, xp: fell, False, sign=-1.0),
)
TERMS: tuple[str, ...] = tuple(t.name for t in REWARD_TERMS)  # names of the weighted terms, log order
IMITATION_TERMS: tuple[str, ...] = tuple(t.name for t in REWARD_TERMS if t.imitation)


def reward_terms(sim: dict, ref: dict, fell, cfg: RewardConfig = RewardConfig(), xp=np) -> dict:
    """Every weighted term (name -> value) of one step, :data:`REWARD_TERMS` in order; their
    sum is the reward (Eq. imitation reward).

    ``sim`` and ``ref`` hold ``joint_pos``, ``joint_vel``, ``site_pos``, ``site_quat``,
    ``site_vel``, ``root_yaw`` (rad) and ``root_vel`` (world xy, m/s); ``fell`` is 1.0 on
    the step the robot falls, else 0.0.
    """
    return {t.name: t.sign * getattr(cfg, f"w_{t.name}") * t.value(sim, ref, fell, cfg, xp) for t in REWARD_TERMS}


def total(terms: dict):
    """R_t: the sum of the weighted terms."""
    return sum(terms.values())
