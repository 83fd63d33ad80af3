"""Loco-manipulation: the backpack arms do work while the walker walks the reference.

The thesis's ultimate goal is arms that carry, touch, place and pick while the humanoid walks.
Each is a scenario row (:data:`TASKS`; place and pick below the list), run on the ``neutral`` cell (full
contacts, Gen3 torque limits on, every arm target through :mod:`husls_lib.feasible`) at an SL mass
(25 kg by default; the 5.8 kg above the bare hardware in the backpack, ``held_load``, since a gripper that
also held 2.9 kg would saturate Gen3's joint 1) plus the task's object (:func:`task_mass`):

* ``touch``: three world-fixed targets beside the path, one arm each, each to be touched (grip site
  within ``touch_radius``, 3 cm) while the robot walks past: placed at pass times t_k beside the torso
  of the same seed's arms-locked trial, at offsets drawn from :data:`REACH_BOX` (:func:`draw_touch_plan`);
  ``touch_intercept``: the same targets, the hand waiting where each will pass (:class:`TouchPlan`).
* ``carry``: an object of 0.5-2.9 kg held in the right gripper on a smooth world path (:class:`CarryPlan`);
  a rigid grasp from t = 0 (this 2F-85 has no finger joints), so drops are not modelled; ``carry_repeat``:
  the target also learns the gait's bob, which repeats every cycle (repetitive control).
* ``place`` / ``pick``: a box set down on, or taken from, a table beside the path, on the props
  model (:mod:`husls_lib.props`, a weld grasp with stated triggers; :class:`TablePlan`).

Controllers (:data:`CONTROLLERS`, behind :class:`husls_lib.balancers.ArmController`): mink's differential IK
over the arm joints (the rest frozen), a FrameTask per active target, a posture task, the joint-position
and Gen3 speed limits; a ``com_weight`` sweep of ``ik_com`` gives the trade-off curve (task error against
falls, GCSM, GRF gait). ``lead`` > 0 solves it for the body predicted that far ahead.

    q_cmd <- q_cmd + v dt,  v = argmin sum_i w_i ||J_i v - e_i / dt||^2 + damping ||v||^2
            s.t. q_min <= q + v dt <= q_max, |v| <= v_Gen3                 (mink.solve_ik)

The study over walkers, controllers and seeds: :mod:`husls_lib.manipulation_study`.
"""
from __future__ import annotations

import dataclasses
import functools
from typing import Callable, NamedTuple

import mujoco
import numpy as np

from husls_lib import balance as B
from husls_lib import balancers as BL
from husls_lib import constants as C
from husls_lib import feasible as FE
from husls_lib import props as PR
from husls_lib import quat as Q
from husls_lib import scenarios as S
from husls_lib.reference import load_default
from husls_lib.robot import HELD_LOADS

CELL = "neutral"           # the scenario cell every task runs on (arms at the neutral base pose)
GRIP = {"left": "sl_left_grip", "right": "sl_right_grip"}   # grip sites (touch)
OBJECT_BODY = "sl_right_load"                                # the carried object's body (carry)
# m, heading-frame offset of a touch target from the torso site (x forward, |y| outward, z up)
REACH_BOX = {"x": (0.20, 0.50), "y": (0.35, 0.55), "z": (-0.40, -0.10)}
OBJECT_SIZE = C.BOX_SIZE   # m, the carried box's edge (its inertia is m a^2 / 6 about each axis)
TOUCH_WINDOW = (-0.8, 0.4)  # s around a target's pass time during which its arm tracks it
TRACK_TAU = 1.0            # s, the carry path's tracker time constant (velocity and position)
# carry_repeat (CarryPlan.repeat), chosen on tuning seeds 100-102 of the three envelope walkers (docs/results.md)
REPEAT_GAIN, REPEAT_DELAY, REPEAT_HARMONICS = 0.6, 6, 4  # learning gain; control steps command -> object; harmonics kept
# place / pick (TablePlan): m, heading-frame offset of the box's centre on the table from the torso site (right
# side, -y): the table top stays below the arm at its base pose (gripper down to z -0.29, wrist -0.28 at |y| 0.47-0.72)
# and beside the carried box (tests/test_props.py); at z -0.40..-0.30 the walking gripper hit it in 3 of 6 locked picks
TABLE_BOX = {"x": (0.20, 0.45), "y": (0.50, 0.55), "z": (-0.40, -0.36)}
TABLE_TIME = (4.0, 7.0)    # s, the range of the pass time t_p (when the torso is beside the box)
APPROACH = (-1.0, -0.4)    # s from t_p: to HOVER above the goal, then down onto it
HOVER = 0.08               # m above the goal on the way in and on the way out
HOVER_HIGH = 0.20          # m, place_high's HOVER: the box clears the table's near edge despite the servos' sag
DEEP_HALF = 0.15           # m, place_deep's table half-depth across the path (as built 0.08): the 10 cm target circle
# with half a box beyond it (0.14 m) fits on the top both ways, as it does along the path (C.TABLE_HALF[0])
LATEST = 0.3               # s after t_p: place lets go anyway, pick gives up
RETREAT = 0.4              # s rising HOVER above where the box was let go or taken; then the base pose
LEAD_MAX = 0.2             # s, the longest body prediction the IK accepts (ManipConfig.lead)
GRASP_RADIUS = 0.03        # m: the weld engages (pick: load body to box centre) / lets go (place: box centre to goal)


# ----------------------------------------------------------------------------- plans --
class Target(NamedTuple):
    frame: str              # a site (touch) or body (carry) name
    kind: str               # "site" or "body"
    pos: np.ndarray         # (3,) m, world
    rot: np.ndarray | None  # (3, 3) world orientation to hold, None: position only


@dataclasses.dataclass
class TouchPlan:
    """World-fixed touch targets: ``points`` (k, 3) m, ``times`` (k,) s pass times, ``arms`` (k,);
    ``meet_x`` (k,) m, each target's heading-frame x offset at its pass time (intercept; None: track it)."""

    points: np.ndarray
    times: np.ndarray
    arms: tuple
    torso: int               # the torso site's id
    meet_x: np.ndarray | None = None

    def reset(self, data) -> None:
        pass

    def targets(self, t: float, data) -> list[Target]:
        """The active targets, each clamped into the reach box around the torso (heading frame): the
        hand waits at the box's edge nearest the target until the target enters the box, then meets it.
        Intercept (``meet_x``): the hand holds the target's x offset at its pass time and tracks its world
        y and z, so the target comes to the hand; once it has, the hand follows it."""
        (lo, hi), pos, R = TOUCH_WINDOW, data.site_xpos[self.torso], Q.rot_z(Q.heading(data.qpos))
        meet = [None] * len(self.times) if self.meet_x is None else self.meet_x
        return [Target(GRIP[arm], "site", in_reach(data, p if x is None else pos + R @ np.minimum(
            R.T @ (p - pos), [x, np.inf, np.inf]), arm, self.torso), None)
                for p, tk, arm, x in zip(self.points, self.times, self.arms, meet) if tk + lo <= t <= tk + hi]


def in_reach(data, point: np.ndarray, arm: str, torso: int) -> np.ndarray:
    """(3,) m: ``point`` clamped into :data:`REACH_BOX` around the torso site ``torso`` (heading
    frame, y outward on ``arm``'s side): where the hand waits for a point it cannot reach yet."""
    pos, R = data.site_xpos[torso], Q.rot_z(Q.heading(data.qpos))
    side = 1 if arm == "left" else -1
    box = np.array([REACH_BOX["x"], sorted((side * REACH_BOX["y"][0], side * REACH_BOX["y"][1])), REACH_BOX["z"]])
    return pos + R @ np.clip(R.T @ (point - pos), box[:, 0], box[:, 1])


def draw_touch_plan(rng: np.random.Generator, locked: dict, duration: float, model, n: int = 3,
                    intercept: bool = False) -> TouchPlan:
    """Targets beside the arms-locked trial's path ``locked`` (a :func:`scenarios.run_trial` record):
    pass times spread over the trial (k / (n + 1) of it, +-0.3 s), arms alternating from a random one,
    heading-frame offsets from :data:`REACH_BOX` (y outward, on the arm's side); ``intercept``: the plan
    meets each target at its drawn x offset (:class:`TouchPlan`; the same draws). The locked trial is deterministic
    (the path the walker takes when the arms do nothing); every corner of REACH_BOX is reached standing (tested)."""
    valid = np.flatnonzero(locked["valid"])
    times = duration * np.arange(1, n + 1) / (n + 1) + rng.uniform(-0.3, 0.3, n)
    first = int(rng.integers(2))
    arms = tuple(("left", "right")[(first + k) % 2] for k in range(n))
    data, torso = mujoco.MjData(model), model.site("site_torso").id
    points, meet_x = [], []
    for tk, arm in zip(times, arms):
        i = int(min(round(tk / C.CONTROL_DT), valid[-1]))
        data.qpos[:] = locked["qpos"][i]
        mujoco.mj_kinematics(model, data)
        off = np.array([rng.uniform(*REACH_BOX["x"]), (1 if arm == "left" else -1) * rng.uniform(*REACH_BOX["y"]),
                        rng.uniform(*REACH_BOX["z"])])
        points.append(data.site_xpos[torso] + Q.rot_z(Q.heading(locked["qpos"][i])) @ off)
        meet_x.append(off[0])
    return TouchPlan(np.array(points), times, arms, torso, np.array(meet_x) if intercept else None)


@dataclasses.dataclass
class CarryPlan:
    """The object's smooth world path: the pelvis's position and heading through a lag-free
    tracker (v_s' = (v - v_s) / tau, p_s' = v_s + (p - p_s) / tau, psi_s' = (psi - psi_s) / tau),
    plus the grasp's heading-frame offset, at the grasp's orientation (turned with psi_s). ``repeat`` > 0
    (``carry_repeat``): repetitive control against the gait's bob, which repeats every ``period`` steps."""

    body: int                # the object's body id
    repeat: float = 0.0      # repetitive control's learning gain (0: off, the plain path)
    period: int = 40         # control steps per gait cycle (the reference's frames at C.CONTROL_DT)
    state: tuple = ()
    log: list = dataclasses.field(default_factory=list)  # (T, 3) target positions, one per control step

    def reset(self, data) -> None:
        psi = Q.heading(data.qpos)
        p, obj = data.qpos[:3].copy(), data.xpos[self.body].copy()
        self.offset = Q.rot_z(-psi) @ (obj - p)
        self.rot0, self.psi0 = data.xmat[self.body].reshape(3, 3).copy(), psi
        self.state, self.log, self.memory = (p, data.qvel[:3].copy(), psi), [], np.zeros((self.period, 3))

    def targets(self, t: float, data) -> list[Target]:
        p_s, v_s, psi_s = self.state
        dt, tau = C.CONTROL_DT, TRACK_TAU
        v_s = v_s + dt / tau * (data.qvel[:3] - v_s)
        p_s = p_s + dt * (v_s + (data.qpos[:3] - p_s) / tau)
        psi_s = psi_s + dt / tau * np.angle(np.exp(1j * (Q.heading(data.qpos) - psi_s)))
        self.state = (p_s, v_s, psi_s)
        R, i = Q.rot_z(psi_s), len(self.log)
        pos = p_s + R @ self.offset
        self.log.append(pos)
        if self.repeat > 0:  # u_(i-d) += k R^T (x_i - path_i), kept to its first harmonics; the target is path_i - R u_i
            self.memory[(i - REPEAT_DELAY) % self.period] += self.repeat * R.T @ (data.xpos[self.body] - pos)
            self.memory = np.fft.irfft(np.fft.rfft(self.memory, axis=0)[:REPEAT_HARMONICS + 1], n=self.period, axis=0)
            pos = pos - R @ self.memory[i % self.period]
        return [Target(OBJECT_BODY, "body", pos, Q.rot_z(psi_s - self.psi0) @ self.rot0)]


@dataclasses.dataclass
class TablePlan:
    """Place (``pick=False``: the box starts welded in the right gripper, upright, and is set down
    at ``point`` on a table top beside the path) or pick (the box starts at rest at ``point`` on the
    table and is taken while walking past). Phases, in s from the pass time ``time``: before
    APPROACH[0] the base pose; then ``hover`` (HOVER unless set) above the goal; from APPROACH[1] down onto it along a
    45-degree cone (no lower than the hand's sideways distance from the goal beyond GRASP_RADIUS),
    and the weld lets go (place) or engages (pick) at the first step within GRASP_RADIUS, until LATEST
    (place then lets go where the box is; pick gives up); then RETREAT s ``hover`` above that point, and
    the base pose. ``on_contact`` (place): also let go as soon as the box or the hand touches the table
    top (:func:`husls_lib.props.table_contact`). Every goal is clamped into the reach box (:func:`in_reach`).
    ``events``: ``grasp_s`` / ``release_s`` (s or None), ``late`` (place let go at LATEST), ``contact``."""

    model: object
    pick: bool
    point: np.ndarray        # (3,) m, the box centre's goal (place) or start (pick) on the table
    psi: float               # rad, the table's (and the upright box's) heading
    time: float              # s, the pass time t_p
    upright: bool = False    # place: also hold the box upright at psi (else its centre only, the hand as it is)
    on_contact: bool = False  # place: let go when the box or the hand touches the table top
    hover: float = HOVER     # m above the goal on the way in (the cone's cap) and on the way out
    level: bool = False      # place: also hold the box level (its face nearest to flat laid flat, its heading as it is)
    half_depth: float = C.TABLE_HALF[1]  # m, the table top's half-depth across the path (as built unless set)
    events: dict = dataclasses.field(default_factory=dict)

    def reset(self, data) -> None:
        m = self.model
        PR.set_table_under(m, self.point, self.psi, self.half_depth)
        PR.release(m, data)
        if self.pick:
            PR.set_box(m, data, self.point, Q.rot_z(self.psi))
        else:
            PR.set_box(m, data, data.xpos[m.body(C.PROP_GRASP_BODY).id], Q.rot_z(self.psi))
            PR.grasp(m, data)
        self.events, self.done_at = {"grasp_s": None if self.pick else 0.0, "release_s": None, "late": False,
                                     **({"contact": False} if self.on_contact else {})}, None

    def _goal(self, data) -> Target:
        """The load body's target that puts the box at ``point`` upright (place) or the load body on it (pick)."""
        if self.pick:
            return Target(C.PROP_GRASP_BODY, "body", self.point.copy(), None)
        rel_p, R_rel = PR.weld_pose(self.model)
        R_now = data.xmat[self.model.body(C.PROP_GRASP_BODY).id].reshape(3, 3)
        R_load = (Q.rot_z(self.psi) @ R_rel.T if self.upright  # box upright at psi
                  else PR.levelled(R_now @ R_rel) @ R_rel.T if self.level  # box level, its heading as it is now
                  else R_now)
        return Target(C.PROP_GRASP_BODY, "body", self.point - R_load @ rel_p,
                      R_load if self.upright or self.level else None)

    def targets(self, t: float, data) -> list[Target]:
        m, dt = self.model, t - self.time
        if self.done_at is not None:  # rising from where the box was let go or taken, then the base pose
            up = Target(C.PROP_GRASP_BODY, "body", self.done_at[1] + [0.0, 0.0, self.hover], None)
            return [up] if t - self.done_at[0] <= RETREAT else []
        if dt < APPROACH[0]:
            return []
        goal, torso, hover = self._goal(data), m.site("site_torso").id, self.hover
        if dt >= APPROACH[1]:
            load, (box, _) = data.xpos[m.body(C.PROP_GRASP_BODY).id], PR.box_pose(m, data)
            gap = (load if self.pick else box) - (box if self.pick else self.point)
            near = np.linalg.norm(gap) <= GRASP_RADIUS
            touch = self.on_contact and not near and PR.table_contact(m, data)
            # down a 45-degree cone onto the goal: as high above it as the hand is still away sideways
            hover = float(np.clip(np.linalg.norm(gap[:2]) - GRASP_RADIUS, 0.0, self.hover))
            if near or touch or dt > LATEST:
                if self.pick and near:
                    PR.grasp(m, data)
                    self.events["grasp_s"] = t
                elif not self.pick:
                    PR.release(m, data)
                    self.events.update(release_s=t, late=not (near or touch), **({"contact": touch} if touch else {}))
                self.done_at = (t, load.copy())
                return self.targets(t, data)
        return [Target(goal.frame, goal.kind, in_reach(data, goal.pos + [0.0, 0.0, hover], "right", torso), goal.rot)]


def draw_table_plan(rng: np.random.Generator, locked: dict, duration: float, model, pick: bool,
                    upright: bool = False, on_contact: bool = False, hover: float = HOVER,
                    level: bool = False, half_depth: float = C.TABLE_HALF[1]) -> TablePlan:
    """A place/pick plan beside the arms-locked trial's path ``locked``: the pass time from TABLE_TIME
    (clipped to the trial), the box's point at a heading-frame offset from TABLE_BOX (right side)."""
    valid = np.flatnonzero(locked["valid"])
    tp = float(min(rng.uniform(*TABLE_TIME), duration - 1.0))
    off = np.array([rng.uniform(*TABLE_BOX["x"]), -rng.uniform(*TABLE_BOX["y"]), rng.uniform(*TABLE_BOX["z"])])
    data = mujoco.MjData(model)
    data.qpos[:] = locked["qpos"][int(min(round(tp / C.CONTROL_DT), valid[-1]))]
    mujoco.mj_kinematics(model, data)
    psi = Q.heading(data.qpos)
    point = data.site_xpos[model.site("site_torso").id] + Q.rot_z(psi) @ off
    return TablePlan(model, pick, point, psi, tp, upright, on_contact, hover, level, half_depth)


# ----------------------------------------------------------------------- controller --
class TaskController:
    """mink differential IK of a task plan on the commanded arm configuration (module docstring);
    ``com_weight`` > 0 adds the CoM task, ``thesis`` the thesis law's offset; ``ik=False`` holds
    the base pose (``locked``). Counts the steps whose QP had no solution (``failures``; held)."""

    def __init__(self, robot, plan, ik: bool = True, com_weight: float = 0.0, thesis: bool = False,
                 bal: B.BalanceConfig = B.BalanceConfig(), posture_cost: float = 0.03, solver: str = "daqp",
                 feedforward: bool = True, lead: float = 0.0, inertia: bool = False):
        import mink  # here, not at the top: importing mink takes seconds

        m, idx = robot.model, robot.idx
        self.robot, self.plan, self.ik, self.thesis, self.solver, self.feedforward = robot, plan, ik, thesis, solver, feedforward
        self.lead = float(lead)  # s: the IK solves for the body this far ahead (the measured velocities integrated)
        self.inertia = inertia   # the feedforward adds M_arm a_cmd, the commanded acceleration's torque
        act = idx.ctrl_arm  # the arm servos: tau = K_p (q* - q) - K_d qdot
        self.kp, self.kd = m.actuator_gainprm[act, 0].copy(), -m.actuator_biasprm[act, 2].copy()
        self.law = B.make_balancer(robot, bal, base_pose=CELL)
        self.gain, self.com_weight = float(bal.gain), float(com_weight)
        self.config = mink.Configuration(m)
        self.posture = mink.PostureTask(m, cost=posture_cost)
        q_ref = robot.stand_qpos()
        q_ref[idx.qpos_arm] = self.law.q_base
        self.posture.set_target(q_ref)
        self.com = mink.ComTask(cost=np.array([com_weight, com_weight, 0.0])) if com_weight > 0 else None
        self.frames: dict = {}
        frozen = sorted(set(range(m.nv)) - set(idx.qvel_arm.tolist()))
        self.constraints = [mink.DofFreezingTask(m, dof_indices=frozen)]
        self.limits = [mink.ConfigurationLimit(m), mink.VelocityLimit(
            m, dict(zip(robot.backpack.arm_joints, BL.FE.joint_speeds(robot.backpack.n_arms).tolist())))]
        self.held = BL.held_in_range(m, idx)
        self.reset()

    def reset(self) -> None:
        self.q_cmd, self.failures, self.commanded, self.v_arm = self.law.q_base.copy(), 0, [], None

    def frame_task(self, target: Target):
        import mink
        if target.frame not in self.frames:
            self.frames[target.frame] = mink.FrameTask(target.frame, target.kind, position_cost=1.0,
                                                       orientation_cost=0.0 if target.rot is None else 0.3)
        task = self.frames[target.frame]
        rot = mink.SO3.from_matrix(target.rot) if target.rot is not None else mink.SO3.identity()
        task.set_target(mink.SE3.from_rotation_and_translation(rot, target.pos))
        return task

    def targets(self, state: BL.ArmState) -> np.ndarray:
        import mink
        idx, law = self.robot.idx, self.law
        targets = self.plan.targets(state.time, state.data)  # advances the plan's own state
        if not self.ik:
            return law.q_base.copy()
        q = state.data.qpos.copy()
        if self.lead > 0:  # against the control step and the servos' lag: where the trunk will be
            mujoco.mj_integratePos(self.robot.model, q, state.data.qvel, self.lead)
        q[idx.qpos_arm] = self.q_cmd
        adr, lo, hi = self.held
        q[adr] = np.clip(q[adr], lo, hi)
        self.config.update(q)
        tasks = [self.posture] + [self.frame_task(t) for t in targets]
        d = np.nan_to_num(np.asarray(state.d_cmd, float))
        if self.com is not None:  # the base pose's CoM (first order) shifted by -g d
            goal = self.config.data.subtree_com[0].copy()
            goal[:2] -= law.J_xy @ (self.q_cmd - law.q_base) + self.gain * d
            self.com.set_target(goal)
            tasks.append(self.com)
        self.commanded.append(max((float(np.linalg.norm(self.config.get_transform_frame_to_world(
            t.frame, t.kind).translation() - t.pos)) for t in targets), default=np.nan))
        try:
            v = mink.solve_ik(self.config, tasks, C.CONTROL_DT, self.solver, damping=1e-3,
                              limits=self.limits, constraints=self.constraints)
        except mink.NoSolutionFound:
            v, self.failures = np.zeros(self.robot.model.nv), self.failures + 1
        v_arm, v_before = v[idx.qvel_arm], self.v_arm
        self.q_cmd, self.v_arm = self.q_cmd + v_arm * C.CONTROL_DT, v_arm
        out = self.q_cmd + (law.targets(d) - law.q_base) if self.thesis else self.q_cmd.copy()
        if self.feedforward:  # the servo's steady lag (K_d v / K_p) and sag under gravity (tau_g / K_p)
            tau = self.kd * v_arm + state.data.qfrc_bias[idx.qvel_arm]
            if self.inertia and v_before is not None:  # computed torque: M_arm (v - v_before) / dt
                acc = np.zeros(self.robot.model.nv)
                acc[idx.qvel_arm] = (v_arm - v_before) / C.CONTROL_DT
                mujoco.mj_mulM(self.robot.model, state.data, acc, acc.copy())
                tau = tau + acc[idx.qvel_arm]
            out = out + tau / self.kp
        return out


class Controller(NamedTuple):
    ik: bool            # track the task's targets
    com: bool           # the CoM task at com_weight
    thesis: bool        # the thesis law's offset added
    what: str


# name -> how it moves the arms (the rows the study compares)
CONTROLLERS: dict[str, Controller] = {
    "locked": Controller(False, False, False, "arms held at the base pose (no task; the reference)"),
    "ik": Controller(True, False, False, "mink FrameTask per target + posture; no balance term"),
    "ik_com": Controller(True, True, False, "ik + mink ComTask toward CoM_base - g d at weight w"),
    "ik_thesis": Controller(True, False, True, "ik + the thesis law's offset -g pinv(J_xy) d"),
}


class Task(NamedTuple):
    plan: Callable      # (rng, locked record, duration, model) -> plan
    object_mass: bool   # an object (mass from ManipConfig.object_mass): in the right gripper, or the props' box
    props: bool         # the props model (table top, free box, weld grasp; husls_lib.props)
    beside_path: bool   # its goals are placed beside the seed's arms-locked path (run first)
    what: str
    draws_of: str = ""  # the task whose draws (goals, object mass) it shares: a contrast of one change


# name -> (plan, object, props model, goals beside the locked path, what success means)
TASKS: dict[str, Task] = {
    "touch": Task(draw_touch_plan, False, False, True, "3 targets beside the path, each within 3 cm walking past"),
    "carry": Task(lambda rng, locked, duration, model: CarryPlan(body=model.body(OBJECT_BODY).id), True, False, False,
                  "an object held on a smooth world path, upright, the whole trial"),
    "place": Task(functools.partial(draw_table_plan, pick=False), True, True, True,
                  "the held box set down on a table beside the path: within 10 cm of its spot, flat, at rest"),
    "pick": Task(functools.partial(draw_table_plan, pick=True), True, True, True,
                 "a box taken from a table beside the path while walking past, and carried off it"),
    "place_upright": Task(functools.partial(draw_table_plan, pick=False, upright=True), True, True, True,
                          "place, the hand also turning the box upright at the table's heading", "place"),
    "touch_intercept": Task(functools.partial(draw_touch_plan, intercept=True), False, False, True,
                            "touch, the hand waiting on each target's line at its pass offset", "touch"),
    "place_contact": Task(functools.partial(draw_table_plan, pick=False, on_contact=True), True, True, True,
                          "place, letting go as soon as the box or the hand touches the table top", "place"),
    "carry_repeat": Task(lambda rng, locked, duration, model: CarryPlan(
        model.body(OBJECT_BODY).id, REPEAT_GAIN, load_default().n_frames), True, False, False,
        "carry, the target also against the gait's bob, learned from earlier cycles (repetitive control)", "carry"),
    "place_high": Task(functools.partial(draw_table_plan, pick=False, on_contact=True, hover=HOVER_HIGH), True, True,
                       True, f"place_contact, coming in and leaving {HOVER_HIGH:g} m above the spot (not {HOVER:g})", "place"),
    "place_level": Task(functools.partial(draw_table_plan, pick=False, on_contact=True, hover=HOVER_HIGH, level=True),
                        True, True, True, "place_high, the hand also holding the box level (its heading free)", "place"),
    "place_deep": Task(functools.partial(draw_table_plan, pick=False, on_contact=True, hover=HOVER_HIGH, half_depth=DEEP_HALF),
                       True, True, True, f"place_high on a table {2 * DEEP_HALF:g} m deep across the path (not "
                       f"{2 * C.TABLE_HALF[1]:g}): the whole target circle on its top", "place"),
}


# ---------------------------------------------------------------------------- trials --
@dataclasses.dataclass(frozen=True)
class ManipConfig:
    """One task trial's settings. Units: s, m, kg."""

    task: str = "touch"               # a row of TASKS
    controller: str = "ik"            # a row of CONTROLLERS
    com_weight: float = 0.0           # ik_com: the CoM task's cost (x, y) against the frame tasks' 1
    duration: float = 10.0            # s per trial
    sl_mass: float = 25.0             # kg, the SL mass before the object (the study's; C.SL_BARE_MASS: no load)
    object_mass: tuple = (0.5, 2.9)   # kg, the carried object's mass range (drawn per seed)
    touch_radius: float = 0.03        # m, a touch counts within this distance of the target
    hardware_limits: bool = True      # Gen3 / H1 torque limits (the "torque limits on")
    held_load: str = "backpack"       # where sl_mass above the bare hardware sits (robot.HELD_LOADS; "grippers": thesis)
    arm_accel: float = FE.ACCEL       # rad/s^2, the feasibility filter's limit on the command's speed change
    lead: float = 0.0                 # s, the IK's prediction horizon for the body (TaskController; 0: none)
    inertia: bool = False             # the IK's servo feedforward adds the commanded acceleration's torque

    def validated(self) -> "ManipConfig":
        for name, table in (("task", TASKS), ("controller", CONTROLLERS), ("held_load", HELD_LOADS)):
            if getattr(self, name) not in table:
                raise ValueError(f"{name} {getattr(self, name)!r} must be one of {list(table)}")
        for name, lo, hi in (("com_weight", 0, 1e4), ("duration", 1, 600), ("touch_radius", 1e-3, 0.2), ("lead", 0, LEAD_MAX)):
            if not (np.isfinite(getattr(self, name)) and lo <= getattr(self, name) <= hi):
                raise ValueError(f"{name} {getattr(self, name)!r} must be in {lo:g}..{hi:g}")
        if self.com_weight > 0 and not CONTROLLERS[self.controller].com:
            raise ValueError(f"com_weight {self.com_weight!r} needs controller 'ik_com', not {self.controller!r}")
        lo_m, hi_m = C.SL_BARE_MASS, 30.0  # the walkers' training range tops out at 30 kg
        if not (np.isfinite(self.sl_mass) and lo_m - 1e-9 <= self.sl_mass <= hi_m - self.object_mass[-1]):
            raise ValueError(f"sl_mass {self.sl_mass!r} kg must be in {lo_m:.2f}..{hi_m - self.object_mass[-1]:g} "
                             f"(the bare hardware, up to 30 kg with the heaviest object)")
        if not (len(self.object_mass) == 2 and 0 < self.object_mass[0] <= self.object_mass[1] <= C.GEN3_PAYLOAD):
            raise ValueError(f"object_mass {self.object_mass!r} kg must be (low, high) with 0 < low <= high <= "
                             f"{C.GEN3_PAYLOAD:g} (Gen3's rated payload)")
        held = (self.sl_mass - C.SL_BARE_MASS) / C.SL_BACKPACK.n_arms if self.held_load == "grippers" else 0.0
        if TASKS[self.task].object_mass and held + self.object_mass[1] > C.GEN3_PAYLOAD:
            raise ValueError(f"held_load 'grippers' at sl_mass {self.sl_mass:g} kg puts {held:.2f} kg in each gripper; with "
                             f"an object up to {self.object_mass[1]:g} kg that exceeds Gen3's {C.GEN3_PAYLOAD:g} kg payload")
        FE.check_accel(self.arm_accel)
        return self

    def scenario_config(self, seed: int, sl_mass: float | None = None) -> S.ScenarioConfig:
        return S.ScenarioConfig(duration=self.duration, seeds=(seed,), sl_mass=sl_mass, feasible_arms=True,
                                hardware_limits=self.hardware_limits, arm_accel=self.arm_accel).validated()


def task_rng(seed: int, task: str) -> np.random.Generator:
    """The generator of a trial's task draws (targets, object mass): the same for every controller."""
    return np.random.default_rng([seed, list(TASKS).index(TASKS[task].draws_of or task), 38])


def task_mass(cfg: "ManipConfig", object_mass: float) -> float:
    """kg: a task trial's SL mass, ``cfg.sl_mass`` plus the object (the policy observes the total)."""
    return cfg.sl_mass + object_mass


def task_cell(seed: int, cfg: ManipConfig, object_mass: float) -> S.Cell:
    """The ``neutral`` cell at ``cfg.sl_mass`` (held as ``cfg.held_load`` says) with the object's mass
    and box inertia added in the right gripper's load body, or (place, pick) given to the props' free box."""
    props = TASKS[cfg.task].props
    cell = S.setup(CELL, cfg.scenario_config(seed, task_mass(cfg, object_mass)), props=props)
    m, robot = cell.robot.model, cell.robot
    robot.set_sl_mass(cfg.sl_mass, held=cfg.held_load)
    if props:
        PR.set_box_mass(m, object_mass)
    elif object_mass > 0:
        b = m.body(OBJECT_BODY).id
        m.body_mass[b] += object_mass
        m.body_inertia[b] += object_mass * OBJECT_SIZE ** 2 / 6
        mujoco.mj_setConst(m, mujoco.MjData(m))
    return cell


def run_task_trial(policy, seed: int, cfg: ManipConfig = ManipConfig(), locked: dict | None = None) -> dict:
    """One task trial: the scenario record (:func:`husls_lib.scenarios.run_trial`) plus ``task``
    (what was drawn: targets, object mass), ``ik_failures`` and the task's target log. ``locked``:
    this seed's arms-locked trial of the task (run here if None; the goals are placed beside it)."""
    cfg = cfg.validated()
    rng = task_rng(seed, cfg.task)
    task, ctl = TASKS[cfg.task], CONTROLLERS[cfg.controller]
    mass = float(rng.uniform(*cfg.object_mass)) if task.object_mass else 0.0
    cell = task_cell(seed, cfg, mass)
    scfg = cfg.scenario_config(seed, task_mass(cfg, mass))
    if task.beside_path and locked is None:  # the path the targets are placed beside: the locked trial's up to t_p
        still = (TablePlan(cell.robot.model, cfg.task == "pick", np.array([100.0, 100.0, 1.0]), 0.0, np.inf)
                 if task.props else TouchPlan(np.zeros((0, 3)), np.zeros(0), (), cell.robot.model.site("site_torso").id))
        hook = task_hook(TaskController(cell.robot, still, ik=False))
        locked = S.run_trial(CELL, policy, seed, scfg, built=cell, arm_hook=hook)
    plan = task.plan(rng, locked, cfg.duration, cell.robot.model)
    controller = TaskController(cell.robot, plan, ctl.ik, cfg.com_weight, ctl.thesis, lead=cfg.lead, inertia=cfg.inertia)
    rec = S.run_trial(CELL, policy, seed, scfg, built=cell, arm_hook=task_hook(controller))
    drawn = ({"points": plan.points.tolist(), "times": plan.times.tolist(), "arms": list(plan.arms)}
             if isinstance(plan, TouchPlan) else {"point": plan.point.tolist(), "psi": plan.psi, "time": plan.time,
                                                   "table_half_depth": plan.half_depth, **plan.events} if isinstance(plan, TablePlan) else {})
    rec["task"] = {"task": cfg.task, "object_mass_kg": mass, **drawn}
    if isinstance(plan, CarryPlan):
        rec["carry_target"], rec["carry_rot0"] = np.array(plan.log), plan.rot0
    rec.update(ik_failures=controller.failures, commanded_err=np.array(controller.commanded))  # m, the IK's own error
    return rec


def task_hook(controller: TaskController) -> Callable:
    """A scenario arm hook (``trial -> (n,) rad``) running ``controller`` on its plan (reset at the trial's first step)."""
    def hook(trial):
        if trial.i == 0:
            controller.plan.reset(trial.data)
        return controller.targets(BL.state_of(trial))
    return hook
