"""Arm controllers behind one interface: the thesis's balancer law, a momentum (inertia
augmentation) law, a slow CoM trim, their sum, and an optimisation-based (QP, mink) controller.

A controller is anything with ``reset()`` and ``targets(state: ArmState) -> (n,) rad``
(:class:`ArmController`); a scenario trial calls it once per control step (20 ms) and sends the
targets to the arms' position servos (control fusion: the legs and torso keep the policy's).
Adding one = a class here + a row of :data:`CONTROLLERS` (name -> factory ``(robot, cfg, pose)``).

Laws (``q_b``: the base pose, ``d``: the masked/filtered CoM-CoS error, ``J_xy`` (2, n): the
whole-body CoM Jacobian w.r.t. the arm joints, ``A_xy`` (2, n): the arms' centroidal angular
momentum matrix (roll, pitch rows), all at the base pose):

* ``thesis``:   q = q_b - g pinv(J_xy) d                                    # Eq. (balancer_law)
* ``momentum``: q = q_b + k pinv(A_xy) theta,  theta' = w_xy - theta / tau_w  (trunk roll/pitch
  rate w_xy, high-passed to a tilt theta): the arms' angular momentum follows k w, so the trunk's
  effective roll/pitch inertia grows by k (d(I w + k w)/dt = tau_ext) and a push tilts it less.
* ``trim``:     q = q_b - pinv(J_xy) d_bar,  d_bar' = (d - d_bar) / tau_trim: a slow feed-forward
  of the payload's static CoM offset (the gait's own sway averages out over tau_trim).
* ``thesis+trim``: both offsets summed.
* ``qp``: per step, mink's differential IK over the arm joints only (the other DoFs frozen): a
  CoM task toward CoM_xy - g d, a posture task toward q_b, the joint position limits and the
  Gen3 speed limits; targets q + v dt, inside the base pose's max_offset.
"""
from __future__ import annotations

import dataclasses
from typing import Callable, Protocol

import mujoco
import numpy as np

from husls_lib import balance as B
from husls_lib import constants as C
from husls_lib import feasible as FE


@dataclasses.dataclass(frozen=True)
class ArmState:
    """What an arm controller sees at a control step (the scenario trial's state)."""

    time: float            # s since the trial started
    d_cmd: np.ndarray      # (2,) m, the CoM-CoS error after the balancer's mask / filter
    com: np.ndarray        # (3,) m, whole-body CoM (substep average)
    com_vel: np.ndarray    # (3,) m/s, its finite-difference velocity
    phase: int             # contact phase (balance.FLIGHT/LEFT/RIGHT/DOUBLE)
    model: mujoco.MjModel  # read only
    data: mujoco.MjData    # read only: qpos, qvel of this step


class ArmController(Protocol):
    """The interface every arm controller implements."""

    def reset(self) -> None:
        """Forget the controller's internal state (a new trial)."""

    def targets(self, state: ArmState) -> np.ndarray:
        """(n,) rad: the arm servo targets of this control step (n = 7 per arm)."""


def centroidal_arm_momentum_matrix(model: mujoco.MjModel, qpos: np.ndarray, idx) -> np.ndarray:
    """(3, n) N m s per rad/s: angular momentum about the whole-body CoM produced by arm joint
    velocities, ``L = sum_b m_b (r_b - c) x J_p,b qdot + R_b I_b R_b^T J_r,b qdot`` (MuJoCo's
    ``subtree_angmom[0]`` for a state that moves the arms only)."""
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    c = data.subtree_com[0]
    A = np.zeros((3, model.nv))
    jp, jr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    for b in range(1, model.nbody):
        mujoco.mj_jacBodyCom(model, data, jp, jr, b)
        R = data.ximat[b].reshape(3, 3)
        inertia = R @ np.diag(model.body_inertia[b]) @ R.T
        r = data.xipos[b] - c
        A += model.body_mass[b] * np.cross(r, jp.T).T + inertia @ jr
    return A[:, idx.qvel_arm]


# ---------------------------------------------------------------------- the laws --
@dataclasses.dataclass
class ThesisLaw:
    """q = q_b - K_p^arm d (thesis §2.4.2), :class:`husls_lib.balance.Balancer`'s law."""

    law: B.Balancer

    def reset(self) -> None:
        pass

    def targets(self, state: ArmState) -> np.ndarray:
        return self.law.targets(state.d_cmd)


@dataclasses.dataclass
class MomentumLaw:
    """Inertia augmentation: q = q_b + k pinv(A_xy) theta (module docstring)."""

    q_base: np.ndarray     # (n,) rad
    gain: np.ndarray       # (n, 2) rad per rad of trunk tilt: k pinv(A_xy)
    washout: float         # s, tau_w of the tilt high-pass
    max_offset: float      # rad per joint
    theta: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(2))  # rad, roll/pitch

    def reset(self) -> None:
        self.theta = np.zeros(2)

    def targets(self, state: ArmState) -> np.ndarray:
        w = trunk_rate(state.data)                                  # (2,) rad/s world roll, pitch
        self.theta = self.theta + C.CONTROL_DT * (w - self.theta / self.washout)
        return self.q_base + np.clip(self.gain @ self.theta, -self.max_offset, self.max_offset)


def trunk_rate(data: mujoco.MjData) -> np.ndarray:
    """(2,) rad/s: the pelvis angular velocity about world x and y (the free joint's local
    angular velocity rotated to the world)."""
    R = data.xmat[1].reshape(3, 3)  # body 1: the pelvis (the free joint's body)
    return (R @ data.qvel[3:6])[:2]


@dataclasses.dataclass
class ComTrim:
    """q = q_b - pinv(J_xy) d_bar with d_bar a slow average of d (module docstring)."""

    q_base: np.ndarray     # (n,) rad
    K: np.ndarray          # (n, 2) rad/m: pinv(J_xy) (a full CoM shift request)
    tau: float             # s, tau_trim
    max_offset: float      # rad
    d_bar: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(2))  # m

    def reset(self) -> None:
        self.d_bar = np.zeros(2)

    def targets(self, state: ArmState) -> np.ndarray:
        d = np.nan_to_num(np.asarray(state.d_cmd, float))
        self.d_bar = self.d_bar + C.CONTROL_DT / (self.tau + C.CONTROL_DT) * (d - self.d_bar)
        return self.q_base + np.clip(-self.K @ self.d_bar, -self.max_offset, self.max_offset)


@dataclasses.dataclass
class Summed:
    """Controllers whose offsets from the common base pose add (q = q_b + sum_i (q_i - q_b))."""

    q_base: np.ndarray
    parts: tuple
    max_offset: float

    def reset(self) -> None:
        for p in self.parts:
            p.reset()

    def targets(self, state: ArmState) -> np.ndarray:
        off = sum(p.targets(state) - self.q_base for p in self.parts)
        return self.q_base + np.clip(off, -self.max_offset, self.max_offset)


def held_in_range(model: mujoco.MjModel, idx, margin: float = 1e-6) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(qpos addresses, low, high) of the limited hinge joints outside the arms, ``margin`` rad
    inside their ranges: an arm IK's configuration holds them there. A walking leg may sit a hair
    past a limit, and frozen there, mink's configuration limit has no feasible velocity: the QP
    fails and the command is held."""
    arm = set(idx.qpos_arm.tolist())
    j = [k for k in range(model.njnt) if model.jnt_limited[k] and model.jnt_type[k] == mujoco.mjtJoint.mjJNT_HINGE
         and model.jnt_qposadr[k] not in arm]
    return model.jnt_qposadr[j], model.jnt_range[j, 0] + margin, model.jnt_range[j, 1] - margin


class QpController:
    """Optimisation-based arm controller (the thesis's future work) with mink (module docstring)."""

    def __init__(self, robot, law: B.Balancer, gain: float, com_cost: float = 10.0, posture_cost: float = 0.1,
                 solver: str = "daqp"):
        import mink

        m, idx = robot.model, robot.idx
        self.robot, self.law, self.gain, self.solver = robot, law, float(gain), solver
        self.config = mink.Configuration(m)
        self.com = mink.ComTask(cost=np.array([com_cost, com_cost, 0.0]))
        self.posture = mink.PostureTask(m, cost=posture_cost)
        q_ref = robot.stand_qpos()
        q_ref[idx.qpos_arm] = law.q_base
        self.posture.set_target(q_ref)
        frozen = sorted(set(range(m.nv)) - set(idx.qvel_arm.tolist()))
        self.constraints = [mink.DofFreezingTask(m, dof_indices=frozen)]
        names = robot.backpack.arm_joints
        self.speed = FE.joint_speeds(robot.backpack.n_arms)  # rad/s, Gen3's
        self.limits = [mink.ConfigurationLimit(m),
                       mink.VelocityLimit(m, dict(zip(names, self.speed.tolist())))]

        self.held = held_in_range(m, idx)
        self.q_cmd = law.q_base.copy()

    def reset(self) -> None:
        self.q_cmd = self.law.q_base.copy()

    def targets(self, state: ArmState) -> np.ndarray:
        """IK on the commanded arm configuration ``q_cmd`` (the body as measured): the CoM goal
        is the base pose's CoM shifted by -g d, ``c - J_xy (q_cmd - q_b) - g d`` (first order),
        so the QP rests where the thesis law would; ``q_cmd += v dt``."""
        import mink

        idx, law = self.robot.idx, self.law
        q = state.data.qpos.copy()
        q[idx.qpos_arm] = self.q_cmd
        adr, lo, hi = self.held
        q[adr] = np.clip(q[adr], lo, hi)
        self.config.update(q)
        d = np.nan_to_num(np.asarray(state.d_cmd, float))
        goal = self.config.data.subtree_com[0].copy()
        goal[:2] -= law.J_xy @ (self.q_cmd - law.q_base) + self.gain * d
        self.com.set_target(goal)
        try:
            v = mink.solve_ik(self.config, [self.com, self.posture], C.CONTROL_DT, self.solver,
                              damping=1e-3, limits=self.limits, constraints=self.constraints)
        except mink.NoSolutionFound:  # hold the command
            v = np.zeros(self.robot.model.nv)
        q_new = self.q_cmd + v[idx.qvel_arm] * C.CONTROL_DT
        self.q_cmd = np.clip(q_new, law.q_base - law.max_offset, law.q_base + law.max_offset)
        return self.q_cmd.copy()


# ------------------------------------------------------------------- the table --
@dataclasses.dataclass(frozen=True)
class ArmControlConfig:
    """Which arm controller a balanced cell runs, and the settings of the non-thesis laws
    (the thesis law's own settings, gain g included, are :class:`husls_lib.balance.BalanceConfig`'s)."""

    name: str = "thesis"            # a row of CONTROLLERS
    momentum_gain: float = 5.0      # kg m^2, k: roll/pitch inertia the momentum law adds to the trunk
    washout: float = 0.5            # s, tau_w: the momentum law's tilt high-pass
    trim_tau: float = 2.0           # s, tau_trim: the CoM trim's averaging time (~2 gait cycles)
    qp_com_cost: float = 10.0       # QP: CoM task cost (x, y)
    qp_posture_cost: float = 0.1    # QP: arm posture task cost

    def validated(self) -> "ArmControlConfig":
        if self.name not in CONTROLLERS:
            raise ValueError(f"unknown arm controller {self.name!r}; allowed: {list(CONTROLLERS)}")
        for f in ("momentum_gain", "qp_com_cost", "qp_posture_cost"):
            v = getattr(self, f)
            if not (np.isfinite(v) and v >= 0):
                raise ValueError(f"{f} {v!r} must be a finite number >= 0")
        for f in ("washout", "trim_tau"):
            v = getattr(self, f)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"{f} {v!r} s must be a finite number > 0")
        return self


def _thesis(robot, law, bal, arm):
    return ThesisLaw(law)


def _momentum(robot, law, bal, arm):
    A = centroidal_arm_momentum_matrix(robot.model, _base_qpos(robot, law), robot.idx)[:2]
    return MomentumLaw(law.q_base, arm.momentum_gain * np.linalg.pinv(A), arm.washout, law.max_offset)


def _trim(robot, law, bal, arm):
    return ComTrim(law.q_base, np.linalg.pinv(law.J_xy), arm.trim_tau, law.max_offset)


def _thesis_trim(robot, law, bal, arm):
    return Summed(law.q_base, (_thesis(robot, law, bal, arm), _trim(robot, law, bal, arm)), law.max_offset)


def _qp(robot, law, bal, arm):
    return QpController(robot, law, bal.gain, arm.qp_com_cost, arm.qp_posture_cost)


def _base_qpos(robot, law: B.Balancer) -> np.ndarray:
    q = robot.stand_qpos()
    q[robot.idx.qpos_arm] = law.q_base
    return q


# name -> (factory (robot, Balancer, BalanceConfig, ArmControlConfig) -> ArmController, what it does)
CONTROLLERS: dict[str, tuple[Callable, str]] = {
    "thesis": (_thesis, "q = q_b - g pinv(J_xy) d (thesis §2.4.2)"),
    "momentum": (_momentum, "arm momentum k w against trunk roll/pitch (inertia augmentation)"),
    "trim": (_trim, "slow feed-forward of the static CoM offset"),
    "thesis+trim": (_thesis_trim, "the thesis law plus the trim"),
    "qp": (_qp, "mink QP: CoM task, arm posture, position and Gen3 speed limits"),
}


def make_controller(robot, bal: B.BalanceConfig = B.BalanceConfig(), arm: ArmControlConfig = ArmControlConfig(),
                    pose: str = "neutral") -> ArmController:
    """The arm controller ``arm.name`` for an ``sl`` robot at base pose ``pose``."""
    arm = arm.validated()
    law = B.make_balancer(robot, bal, base_pose=pose)
    return CONTROLLERS[arm.name][0](robot, law, bal, arm)


def state_of(trial) -> ArmState:
    """The :class:`ArmState` of a scenario trial (:class:`husls_lib.scenarios.Trial`)."""
    est = trial.last_estimate
    com = est.com if est is not None else np.full(3, np.nan)
    return ArmState(time=trial.i * C.CONTROL_DT, d_cmd=trial.d_cmd, com=com, com_vel=trial.com_vel,
                    phase=-1 if est is None else est.phase, model=trial.robot.model, data=trial.data)


def hook(controller: ArmController) -> Callable:
    """A scenario arm hook (``trial -> (n,) rad``) that runs ``controller``."""
    return lambda trial: controller.targets(state_of(trial))
