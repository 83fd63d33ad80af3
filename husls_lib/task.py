"""The walking task (thesis §2.2.1, Fig. imitation_loop), independent of the physics engine.

One :class:`WalkTask` says what the policy sees (:meth:`~WalkTask.observe`), how its action
becomes servo targets (:meth:`~WalkTask.ctrl`: reference plus residual), where an episode
starts (:meth:`~WalkTask.initial_state`: Reference State Initialisation) and when it has
ended (:meth:`~WalkTask.fallen`). Every method is a pure function of plain arrays with an
``xp`` argument (``numpy`` for native MuJoCo loops, ``jax.numpy`` inside jitted envs), so the
training env (:class:`husls_lib.env.WalkEnv`), the evaluation episodes and the scenario
trials (:class:`husls_lib.scenarios.Trial`) run the same task.

The observation is a concatenation of the blocks of :data:`OBSERVATION_BLOCKS` (the table
below is generated from it, and so is :func:`observation_size`):

{table}
"""
from __future__ import annotations

import dataclasses
from typing import Callable, NamedTuple

import numpy as np

from husls_lib import constants as C
from husls_lib import quat as Q
from husls_lib.reference import SITE_KEYS, Reference, relative_site_features


ACTION_SCALE = 0.3  # rad per unit action (residual on the reference)
FALL_HEIGHT = 0.6   # m, pelvis height below which the robot has fallen
FALL_TILT = 0.8     # rad, pelvis tilt from vertical counted as a fall

SL_MASS_OBS_SCALE = 30.0  # kg: the SL mass enters the observation divided by this


class ObsInputs(NamedTuple):
    """What an observation block reads: readings ``qpos`` (nq,) and ``qvel`` (nv,), the
    reference frame ``k``, the previous action (11,) and the SL mass (kg)."""

    qpos: object
    qvel: object
    k: object
    last_action: object
    sl_mass: object


# one function per block: (task, ObsInputs, xp) -> (size,)
def _pelvis_height(t, s, xp):
    return s.qpos[2:3]


def _gravity_in_pelvis(t, s, xp):
    return Q.rotate(Q.conj(s.qpos[3:7], xp), xp.asarray([0.0, 0.0, -1.0]), xp)


def _pelvis_linear_velocity(t, s, xp):
    return Q.rotate(Q.conj(s.qpos[3:7], xp), s.qvel[0:3], xp)


def _pelvis_angular_velocity(t, s, xp):
    return s.qvel[3:6]


def _joint_angles(t, s, xp):
    return s.qpos[t.ix["jq"]]


def _joint_velocities(t, s, xp):
    return s.qvel[t.ix["jv"]]


def _reference_error(t, s, xp):
    return t.reference.frame(s.k + 1, xp=xp)["qpos"][7:] - s.qpos[t.ix["jq"]]


def _root_reference_error(t, s, xp):
    ref_root = t.reference.frame(s.k, xp=xp)["qpos"][:7]
    yaw = Q.to_euler_xyz(s.qpos[3:7], xp)[2]
    dyaw = Q.to_euler_xyz(ref_root[3:7], xp)[2] - yaw
    dx, dy = ref_root[0] - s.qpos[0], ref_root[1] - s.qpos[1]
    return xp.stack([xp.cos(yaw) * dx + xp.sin(yaw) * dy, -xp.sin(yaw) * dx + xp.cos(yaw) * dy,
                     xp.arctan2(xp.sin(dyaw), xp.cos(dyaw))])


def _phase(t, s, xp):
    n = t.reference.n_frames
    phase = 2 * np.pi * (s.k % n) / n
    return xp.stack([xp.sin(phase), xp.cos(phase)])


def _last_action(t, s, xp):
    return xp.asarray(s.last_action)


def _sl_arm_angles(t, s, xp):
    return s.qpos[t.ix["q_arm"]]


def _sl_arm_velocities(t, s, xp):
    return s.qvel[t.ix["v_arm"]]


def _sl_mass(t, s, xp):
    return xp.reshape(xp.asarray(s.sl_mass) / SL_MASS_OBS_SCALE, (1,))


@dataclasses.dataclass(frozen=True)
class ObsBlock:
    """One block of the observation vector: :meth:`WalkTask.observe` concatenates ``read``'s
    outputs in table order."""

    name: str       # block name
    size: int       # number of values
    content: str    # units and frame
    read: Callable  # (task, ObsInputs, xp) -> (size,)
    sl_only: bool = False  # present in the ``sl`` variant only


OBSERVATION_BLOCKS: tuple[ObsBlock, ...] = (
    ObsBlock("pelvis height", 1, "m", _pelvis_height),
    ObsBlock("gravity in pelvis", 3, "unit vector, pelvis frame", _gravity_in_pelvis),
    ObsBlock("pelvis linear velocity", 3, "m/s, pelvis frame", _pelvis_linear_velocity),
    ObsBlock("pelvis angular velocity", 3, "rad/s, pelvis frame", _pelvis_angular_velocity),
    ObsBlock("joint angles", len(C.H1_POLICY_JOINTS), "rad, legs + torso", _joint_angles),
    ObsBlock("joint velocities", len(C.H1_POLICY_JOINTS), "rad/s", _joint_velocities),
    ObsBlock("reference error", len(C.H1_POLICY_JOINTS), "rad, q_ref(t+1) - q", _reference_error),
    ObsBlock("root reference error", 3, "m, m, rad: reference root minus root, x/y in the root's "
             "heading frame, heading difference wrapped", _root_reference_error),
    ObsBlock("phase", 2, "sin, cos of the gait-cycle phase", _phase),
    ObsBlock("last action", len(C.H1_POLICY_JOINTS), "policy output of the previous step", _last_action),
    ObsBlock("SL arm angles", len(C.SL_ARM_JOINTS), "rad", _sl_arm_angles, sl_only=True),
    ObsBlock("SL arm velocities", len(C.SL_ARM_JOINTS), "rad/s", _sl_arm_velocities, sl_only=True),
    ObsBlock("SL mass", 1, "kg / SL_MASS_OBS_SCALE", _sl_mass, sl_only=True),
)


def observation_blocks(variant: str) -> list[ObsBlock]:
    """The blocks of ``variant``'s observation ("baseline" or "sl"), in order."""
    if variant not in C.VARIANTS:
        raise ValueError(f"unknown variant {variant!r}; allowed: {list(C.VARIANTS)}")
    return [b for b in OBSERVATION_BLOCKS if variant == "sl" or not b.sl_only]


def observation_size(variant: str) -> int:
    """Length of ``variant``'s observation vector (baseline 59, sl 88)."""
    return sum(b.size for b in observation_blocks(variant))


def observation_table() -> str:
    """:data:`OBSERVATION_BLOCKS` as a reStructuredText table (this module's docstring)."""
    w = max(len(b.name) for b in OBSERVATION_BLOCKS) + 2
    rule = "=" * w + "  ====  " + "=" * 60
    rows = [rule, f"{'block':<{w}}  size  content", rule]
    rows += [f"{b.name:<{w}}  {b.size:>4}  {b.content}" + (" (sl only)" if b.sl_only else "")
             for b in OBSERVATION_BLOCKS]
    return "\n".join(rows + [rule])


if __doc__:  # (None under python -OO)
    __doc__ = __doc__.format(table=observation_table())


def static_index(ids: np.ndarray):
    """``slice(first, last + 1)`` for contiguous indices ``ids`` (int array), else ``ids``:
    in JAX a slice lowers to slicing ops, an index array to gathers/scatters."""
    ids = np.asarray(ids)
    if ids.ndim == 1 and len(ids) > 0 and (np.diff(ids) == 1).all():
        return slice(int(ids[0]), int(ids[-1]) + 1)
    return ids


def put(xp, a, ix, value):
    """``a`` with ``a[ix] = value`` (a new array for ``jax.numpy``, a copy for numpy)."""
    if xp is np:
        a = np.array(a, dtype=float, copy=True)
        a[ix] = value
        return a
    return a.at[ix].set(value)


def site_deviation(site_pos, site_pos_ref, xp=np):
    """Mean over imitation sites of the relative-site position error (m); (..., S, 3) in."""
    return xp.mean(xp.linalg.norm(site_pos - site_pos_ref, axis=-1), axis=-1)


class WalkTask:
    """The walking task of one robot variant (see the module docstring).

    ``robot``: :class:`husls_lib.robot.Robot` (its index groups and standing keyframe);
    ``reference``: a looping :class:`husls_lib.reference.Reference`; ``action_scale`` rad per
    unit action; ``fall_height`` m and ``fall_tilt`` rad; optional early terminations
    ``max_root_deviation`` (m, root xy from the reference path) and ``max_site_deviation``
    (m, mean relative-site error; needs the features in :meth:`fallen`).
    """

    def __init__(self, robot, reference: Reference, action_scale: float = 0.3, fall_height: float = 0.6,
                 fall_tilt: float = 0.8, max_root_deviation: float | None = None,
                 max_site_deviation: float | None = None):
        if not reference.loop:
            raise ValueError("the walking task needs a looping reference (one gait cycle)")
        self.reference, self.action_scale = reference, float(action_scale)
        self.fall_height, self.fall_tilt = float(fall_height), float(fall_tilt)
        self.max_root_deviation, self.max_site_deviation = max_root_deviation, max_site_deviation
        self.variant = "sl" if robot.has_sl else "baseline"
        self.has_sl = robot.has_sl
        idx = robot.idx
        self.nq, self.nv, self.nu = robot.model.nq, robot.model.nv, robot.model.nu
        self.qadr = np.r_[0:7, idx.qpos_policy]  # root + legs/torso: what the reference sets
        self.vadr = np.r_[0:6, idx.qvel_policy]
        # the index groups as slices where contiguous (fewer, cheaper XLA ops)
        self.ix = {k: static_index(v) for k, v in (
            ("q", self.qadr), ("v", self.vadr), ("jq", self.qadr[7:]), ("jv", self.vadr[6:]),
            ("q_arm", idx.qpos_arm), ("v_arm", idx.qvel_arm), ("c_policy", idx.ctrl_policy),
            ("c_arm", idx.ctrl_arm))}
        self.stand_qpos = robot.stand_qpos()  # (nq,) the standing keyframe
        self.ref_site = SITE_KEYS.index("torso")  # relative site features are taken to the torso

    @property
    def observation_size(self) -> int:
        return observation_size(self.variant)

    @property
    def action_size(self) -> int:
        return len(C.H1_POLICY_JOINTS)

    def initial_state(self, k0, arm_q=None, xp=np) -> tuple:
        """(qpos (nq,), qvel (nv,)) of an episode starting at reference frame ``k0``: the
        frame's root and leg/torso joints on the standing keyframe, joint velocities from
        the reference, the SL arms (sl) at ``arm_q`` (14,) rad."""
        ref = self.reference.frame(k0, xp=xp)
        qpos = put(xp, xp.asarray(self.stand_qpos), self.ix["q"], ref["qpos"])
        if self.has_sl and arm_q is not None:
            qpos = put(xp, qpos, self.ix["q_arm"], arm_q)
        qvel = put(xp, xp.zeros(self.nv), self.ix["v"], ref["qvel"])
        return qpos, qvel

    def ctrl(self, k, action, arm_q=None, xp=np):
        """Servo targets (nu,) rad for the step from frame ``k``: ``q_ref(k+1) +
        action_scale * action`` for legs and torso, ``arm_q`` (14,) for the SL arms (the
        hook any arm-target source plugs into: a pose, random motion, the balancer)."""
        q_ref = self.reference.frame(k + 1, xp=xp)["qpos"][7:]
        ctrl = put(xp, xp.zeros(self.nu), self.ix["c_policy"], q_ref + self.action_scale * action)
        if self.has_sl and arm_q is not None:
            ctrl = put(xp, ctrl, self.ix["c_arm"], arm_q)
        return ctrl

    def observe(self, r: dict, k, last_action, sl_mass, xp=np):
        """The observation (:data:`OBSERVATION_BLOCKS`) of readings ``r`` (qpos (nq,), qvel
        (nv,)) at reference frame ``k``, with the previous action (11,) and the SL mass kg."""
        s = ObsInputs(r["qpos"], r["qvel"], k, last_action, sl_mass)
        return xp.concatenate([b.read(self, s, xp) for b in observation_blocks(self.variant)])

    def features(self, r: dict, prev_site_pos, xp=np) -> dict:
        """Imitation features of the simulated readings ``r`` (what the reward compares);
        ``prev_site_pos`` (S, 3) the relative site positions one control step earlier."""
        site_pos, site_quat = relative_site_features(r["site_xpos"], r["site_xquat"], self.ref_site, xp)
        return {"joint_pos": r["qpos"][self.ix["jq"]], "joint_vel": r["qvel"][self.ix["jv"]],
                "site_pos": site_pos, "site_quat": site_quat,
                "site_vel": (site_pos - prev_site_pos) / C.CONTROL_DT,
                "root_yaw": Q.to_euler_xyz(r["qpos"][3:7], xp)[2], "root_vel": r["qvel"][0:2]}

    @staticmethod
    def ref_features(ref: dict, xp=np) -> dict:
        """The same features of a reference frame (``Reference.frame`` output)."""
        return {"joint_pos": ref["qpos"][7:], "joint_vel": ref["qvel"][6:], "site_pos": ref["site_pos"],
                "site_quat": ref["site_quat"], "site_vel": ref["site_vel"],
                "root_yaw": Q.to_euler_xyz(ref["qpos"][3:7], xp)[2], "root_vel": ref["qvel"][0:2]}

    def fallen(self, r: dict, ref: dict, xp=np, sim: dict | None = None, ref_features: dict | None = None):
        """1.0 if the robot has fallen (pelvis height, tilt; optional root deviation, and
        optional mean relative-site deviation, which needs ``sim``/``ref_features``), else 0.0."""
        up = Q.rotate(r["qpos"][3:7], xp.asarray([0.0, 0.0, 1.0]), xp)
        fell = (r["qpos"][2] < self.fall_height) | (up[2] < np.cos(self.fall_tilt))
        if self.max_root_deviation is not None:
            fell = fell | (xp.linalg.norm(r["qpos"][:2] - ref["qpos"][:2]) > self.max_root_deviation)
        if self.max_site_deviation is not None:
            if sim is None or ref_features is None:
                raise ValueError("max_site_deviation needs the sim and reference features")
            fell = fell | (site_deviation(sim["site_pos"], ref_features["site_pos"], xp) > self.max_site_deviation)
        return xp.asarray(fell).astype(xp.float32)


# ScenarioConfig.trial_scheme: how a trial's seed makes its start state
TRIAL_SCHEMES = {
    "draw": "the start frame drawn from the reference's 40 with replacement, nothing else (seeds 0..29 give 23 "
            "distinct trials; every result file made before 2026-12-23)",
    "distinct": "the start frames of each block of 40 seeds a permutation of the 40 (no frame twice), plus a "
                "seeded uniform perturbation of the leg joints (START_PERTURBATION) so that every seed is a new trial",
}


START_PERTURBATION = (0.01, 0.05)  # distinct scheme: rad, rad/s half-widths of the uniform offsets of the walking


# the distinct scheme's random streams, [this, block] (frames) and [this, 1, seed] (offsets): a fixed number
_SCHEME_STREAM = 72363


def start_frame(seed: int, n_frames: int, scheme: str = "draw") -> int:
    """The reference phase (frame) a seed starts at (:data:`TRIAL_SCHEMES`); the same in every scenario."""
    if scheme == "draw":
        return int(np.random.default_rng(seed).integers(n_frames))
    block, i = divmod(int(seed), n_frames)
    return int(np.random.default_rng([_SCHEME_STREAM, block]).permutation(n_frames)[i])


def start_perturbation(seed: int, n_joints: int) -> tuple[np.ndarray, np.ndarray]:
    """The distinct scheme's start offsets of ``n_joints`` walking joints: (rad, rad/s), uniform
    within :data:`START_PERTURBATION`, seeded by ``seed`` alone (the same in every scenario)."""
    rng = np.random.default_rng([_SCHEME_STREAM, 1, int(seed)])
    dq, dv = START_PERTURBATION
    return rng.uniform(-dq, dq, n_joints), rng.uniform(-dv, dv, n_joints)
