"""The compiled robot: index groups, the :class:`Robot` wrapper, SL mass layout, stand pose.

SL mass means the *total mass carried by the backpack system* (backpack + arms + grippers +
held load). Below the bare mass every SL body is scaled down (mass and inertia); above it
the extra mass is a held load split equally between the grippers. :func:`sl_mass_arrays` does
this on arrays, so the curriculum can change it per environment at run time without
rebuilding the model.
"""
from __future__ import annotations

import contextlib
import dataclasses
import io

import mujoco
import numpy as np

from husls_lib import constants as C
from husls_lib.backpack import Backpack, get_backpack


def import_mjx():
    """Import ``mujoco.mjx`` without its optional-backend chatter on stdout."""
    with contextlib.redirect_stdout(io.StringIO()):
        from mujoco import mjx
    return mjx



def check_sl_mass(mass: float) -> float:
    """Validate an SL (backpack-system) mass in kg; returns it as float."""
    m = float(mass)
    if not np.isfinite(m) or m < 0:
        raise ValueError(f"SL mass {mass!r} kg is invalid; allowed: 0 <= mass <= {C.SL_MASS_MAX}")
    if m > C.SL_MASS_MAX:
        raise ValueError(f"SL mass {mass!r} kg is above the supported maximum {C.SL_MASS_MAX} kg")
    return m



@dataclasses.dataclass(frozen=True)
class RobotConfig:
    """What to build. Units: kg, rad, s."""

    variant: str = "sl"            # "baseline" (H1 alone) or "sl" (H1 + SL backpack)
    sl_mass: float | None = None   # kg, total backpack-system mass; None = bare (~19.2 kg)
    pose: str = "neutral"          # named SL arm pose (constants.ARM_POSES)
    torque_limits: bool = False    # True: clamp torques to H1/Kinova limits (thesis: off)
    training: bool = False         # True: MJX training variant (foot-floor contacts only)
    timestep: float = C.TIMESTEP   # s, physics step
    site_sensors: bool = False     # True: framepos/framequat sensors on the imitation sites
    backpack: str = "two_arms"     # the arms and mounts (husls_lib.backpack.BACKPACKS); sl only
    props: bool = False            # True: a table top and a free box (the place/pick tasks; sl, full contacts)

    def validated(self) -> "RobotConfig":
        """Return self after checking every field; ``ValueError`` names the bad value."""
        if self.variant not in C.VARIANTS:
            raise ValueError(f"unknown variant {self.variant!r}; allowed: {list(C.VARIANTS)}")
        if self.pose not in C.ARM_POSES:
            raise ValueError(f"unknown arm pose {self.pose!r}; allowed: {sorted(C.ARM_POSES)}")
        if self.sl_mass is not None:
            check_sl_mass(self.sl_mass)
            if self.variant == "baseline":
                raise ValueError("sl_mass is only allowed for variant 'sl' (baseline has no SLs)")
        get_backpack(self.backpack)
        if self.backpack != "two_arms" and self.variant == "baseline":
            raise ValueError(f"backpack {self.backpack!r} needs variant 'sl' (baseline has no SLs)")
        if self.props and (self.variant != "sl" or self.training):
            raise ValueError("props need variant 'sl' with full contacts (training=False)")
        if not 0 < self.timestep <= 0.01:
            raise ValueError(f"timestep {self.timestep!r} s outside (0, 0.01]")
        return self


def joint_key(name: str) -> str:
    """'left_hip_pitch' -> 'hip_pitch' (gain/limit table key)."""
    for side in ("left_", "right_"):
        if name.startswith(side):
            return name[len(side):]
    return name



@dataclasses.dataclass(frozen=True)
class RobotIndex:
    """Index groups of a compiled model (numpy int arrays), checked against constants."""

    qpos_policy: np.ndarray  # (11,) qpos indices of legs + torso
    qvel_policy: np.ndarray  # (11,) qvel indices of legs + torso
    ctrl_policy: np.ndarray  # (11,) actuator indices of legs + torso
    qpos_arm: np.ndarray     # (7 n_arms,) or (0,) qpos indices of SL arm joints (backpack order)
    qvel_arm: np.ndarray     # (7 n_arms,) or (0,)
    ctrl_arm: np.ndarray     # (7 n_arms,) or (0,)
    feet_bodies: np.ndarray  # (2,) body ids (left, right)
    foot_geoms: np.ndarray   # (2, 3) geom ids of the foot capsules (left, right)
    sites: dict              # imitation-site key -> site id
    sl_bodies: np.ndarray    # body ids whose mass scales with SL mass (backpack, arms, grippers)
    load_bodies: np.ndarray  # (n_arms,) or (0,) held-load body ids (backpack order)
    torso_body: int
    pelvis_body: int

    @staticmethod
    def of(model: mujoco.MjModel, backpack: Backpack = C.SL_BACKPACK) -> "RobotIndex":
        """Look every group up by name (the SL arms of ``backpack``); raises ``ValueError`` if
        the model lacks one."""
        def jid(name):
            i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if i < 0:
                raise ValueError(f"model has no joint {name!r}")
            return i

        def aid(name):
            i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name)
            if i < 0:
                raise ValueError(f"model has no actuator {name!r}")
            return i

        def obj(kind, name):
            i = mujoco.mj_name2id(model, kind, name)
            if i < 0:
                raise ValueError(f"model has no {kind.name[6:].lower()} {name!r}")
            return i

        has_sl = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, C.SL_BACKPACK_BODY) >= 0
        arm = backpack.arm_joints if has_sl else ()
        loads = backpack.bodies("load").values()
        pol = C.H1_POLICY_JOINTS
        body = mujoco.mjtObj.mjOBJ_BODY
        sl_bodies = [i for i in range(model.nbody)
                     if model.body(i).name.startswith("sl_")
                     and model.body(i).name not in loads]
        ints = lambda xs: np.asarray(xs, dtype=np.int32)  # noqa: E731
        return RobotIndex(
            qpos_policy=ints([model.jnt_qposadr[jid(n)] for n in pol]),
            qvel_policy=ints([model.jnt_dofadr[jid(n)] for n in pol]),
            ctrl_policy=ints([aid(n) for n in pol]),
            qpos_arm=ints([model.jnt_qposadr[jid(n)] for n in arm]),
            qvel_arm=ints([model.jnt_dofadr[jid(n)] for n in arm]),
            ctrl_arm=ints([aid(n) for n in arm]),
            feet_bodies=ints([obj(body, n) for n in C.FEET_BODIES]),
            foot_geoms=ints([[obj(mujoco.mjtObj.mjOBJ_GEOM, n) for n in C.FOOT_GEOMS[s]]
                             for s in ("left", "right")]),
            sites={k: obj(mujoco.mjtObj.mjOBJ_SITE, C.SITE_PREFIX + k)
                   for k in C.IMITATION_SITES},
            sl_bodies=ints(sl_bodies),
            load_bodies=ints([obj(body, n) for n in loads] if has_sl else []),
            torso_body=obj(body, C.TORSO_BODY),
            pelvis_body=obj(body, C.PELVIS_BODY),
        )


# where the SL mass above the bare hardware sits (Robot.set_sl_mass)
HELD_LOADS = ("grippers", "backpack")


@dataclasses.dataclass
class Robot:
    """A compiled variant: the MuJoCo model plus what the rest of husls_lib asks about it."""

    config: RobotConfig
    model: mujoco.MjModel
    idx: RobotIndex
    nominal_body_mass: np.ndarray     # (nbody,) kg, SL bodies at their bare (real) masses
    nominal_body_inertia: np.ndarray  # (nbody, 3) kg m^2

    @property
    def has_sl(self) -> bool:
        return self.config.variant == "sl"

    @property
    def backpack(self) -> Backpack:
        """The arms and mounts this robot was built with (:mod:`husls_lib.backpack`)."""
        return get_backpack(self.config.backpack)

    @property
    def sl_mass(self) -> float:
        """Current backpack-system mass in the model (kg); 0 for the baseline."""
        if not self.has_sl:
            return 0.0
        return float(self.model.body_mass[self.idx.sl_bodies].sum()
                     + self.model.body_mass[self.idx.load_bodies].sum())

    def stand_qpos(self, pose: str | None = None) -> np.ndarray:
        """Standing configuration (nq,): knees bent, feet flat on the floor, arms in ``pose``."""
        return self.model.key("stand").qpos.copy() if pose is None else stand_qpos_of(
            self.model, self.idx, arm_pose(pose, self.backpack) if self.has_sl else None)

    def stand_ctrl(self, pose: str | None = None) -> np.ndarray:
        """Position targets (nu,) that hold :meth:`stand_qpos`."""
        q = self.stand_qpos(pose)
        ctrl = np.zeros(self.model.nu)
        ctrl[self.idx.ctrl_policy] = q[self.idx.qpos_policy]
        ctrl[self.idx.ctrl_arm] = q[self.idx.qpos_arm]
        return ctrl

    def set_sl_mass(self, mass: float, held: str = "grippers") -> None:
        """Change the backpack-system mass (kg) of ``self.model`` in place, no rebuild. ``held``
        (:data:`HELD_LOADS`): where the mass above the bare hardware sits, split over the grippers
        (the thesis's payload, every policy's training) or in the backpack frame (the arms free)."""
        if not self.has_sl:
            raise ValueError("set_sl_mass needs variant 'sl' (baseline has no SLs)")
        if held not in HELD_LOADS:
            raise ValueError(f"held load {held!r} must be one of {list(HELD_LOADS)}")
        check_sl_mass(mass)
        m, inertia = sl_mass_arrays(self.sl_layout(), mass)
        if held == "backpack":  # the same mass, moved from the load spheres to the backpack body
            load, b = self.idx.load_bodies, self.model.body(C.SL_BACKPACK_BODY).id
            extra = float(m[load].sum() - self.nominal_body_mass[load].sum())
            m[load], inertia[load] = self.nominal_body_mass[load], self.nominal_body_inertia[load]
            m[b] += extra
            inertia[b] += 0.4 * extra * C.LOAD_RADIUS ** 2
        self.model.body_mass[:] = m
        self.model.body_inertia[:] = inertia
        mujoco.mj_setConst(self.model, mujoco.MjData(self.model))

    def sl_layout(self) -> "SLMassLayout":
        """Arrays that :func:`sl_mass_arrays` needs (works with numpy and JAX)."""
        return SLMassLayout(self.nominal_body_mass, self.nominal_body_inertia,
                            self.idx.sl_bodies, self.idx.load_bodies)

    def mjx_model(self):
        """``mujoco.mjx.put_model`` of this robot (for the MJX training path)."""
        return import_mjx().put_model(self.model)


def arm_pose(name: str, backpack: Backpack = C.SL_BACKPACK) -> np.ndarray:
    """Joint angles (7 n_arms,) in rad of a named SL pose, the same Gen3 vector on every arm of
    ``backpack`` (a mirrored arm takes the mirror image of the pose); (14,) for the thesis's."""
    return np.tile(C.arm_pose(name), backpack.n_arms)


def stand_qpos_of(model, idx: RobotIndex, arm_q: np.ndarray | None) -> np.ndarray:
    """Standing configuration (nq,) of ``model``: H1's bent-knee stand pose, the SL arms at
    ``arm_q`` (7 n_arms,) rad (or qpos0), the pelvis height set so the lowest foot point is on the floor."""
    qpos = model.qpos0.copy()
    for name in C.H1_LEG_JOINTS:
        key = joint_key(name)
        if key in C.H1_STAND_POSE:
            qpos[model.jnt_qposadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)]] = (
                C.H1_STAND_POSE[key])
    if arm_q is not None and len(idx.qpos_arm):
        qpos[idx.qpos_arm] = arm_q
    # Lift/lower the pelvis so the lowest foot-capsule point touches the floor.
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    lowest = np.inf
    for gid in idx.foot_geoms.ravel():
        radius = model.geom_size[gid, 0]
        half = model.geom_size[gid, 1]
        axis = data.geom_xmat[gid].reshape(3, 3)[:, 2]
        for sgn in (-1.0, 1.0):
            lowest = min(lowest, data.geom_xpos[gid, 2] + sgn * half * axis[2] - radius)
    qpos[2] -= lowest
    return qpos


@dataclasses.dataclass(frozen=True)
class SLMassLayout:
    """Nominal masses and which bodies carry the SL mass; input to :func:`sl_mass_arrays`."""

    body_mass: np.ndarray     # (nbody,) kg, nominal (bare SL, no load)
    body_inertia: np.ndarray  # (nbody, 3) kg m^2
    sl_bodies: np.ndarray     # (k,) body ids scaled below the bare SL mass
    load_bodies: np.ndarray   # (n_arms,) body ids holding the load above it


def sl_mass_arrays(layout: SLMassLayout, mass, xp=np):
    """Body masses (nbody,) and inertias (nbody, 3) for an SL mass ``mass`` (kg).

    ``mass <= bare``: every SL body scaled by ``mass / bare``; ``mass > bare``: the extra is a
    held load split equally between the grippers (solid sphere each, I = 2/5 m r^2).
    Pure and traceable: pass ``xp=jax.numpy`` to use it inside ``jit``/``vmap`` (no range
    check there; validate with :func:`check_sl_mass` outside).
    """
    bare = float(layout.body_mass[layout.sl_bodies].sum())
    scale = xp.minimum(mass / bare, 1.0)
    load = xp.maximum(mass - bare, 0.0) / len(layout.load_bodies)
    m = xp.asarray(layout.body_mass)
    inertia = xp.asarray(layout.body_inertia)
    if xp is np:
        m, inertia = m.copy(), inertia.copy()
        m[layout.sl_bodies] *= scale
        inertia[layout.sl_bodies] *= scale
        m[layout.load_bodies] = load
        inertia[layout.load_bodies] = 0.4 * load * C.LOAD_RADIUS ** 2
        return m, inertia
    m = m.at[layout.sl_bodies].multiply(scale).at[layout.load_bodies].set(load)
    inertia = inertia.at[layout.sl_bodies].multiply(scale).at[layout.load_bodies].set(
        0.4 * load * C.LOAD_RADIUS ** 2)
    return m, inertia

