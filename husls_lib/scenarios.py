"""The thesis's experiment (§2.4) as a controlled study: one scenario table, run and recorded.

The thesis compares three scenarios, but its "static payload" holds the arms in the
forward-reaching pose with the balancer off, and its "dynamic balancing" holds the neutral
pose with the balancer on: two things change at once. :data:`SCENARIO_TABLE` adds the cells
that separate them, a 2 x 2 factorial {``static_reach``, ``neutral``} x {balancer off, on}
beside the unladen ``baseline``; the thesis's names map onto two cells
(:data:`THESIS_SCENARIOS`: ``static`` = ``static_reach``, ``dynamic`` = ``neutral_balanced``).
The arm servos are the same in every laden cell (``ScenarioConfig.servo_gains``), so a
balanced cell differs from its unbalanced twin in the law alone.

Trials run on native MuJoCo (4 ms physics, 5 substeps per 20 ms control step, the training
env's actuators and observation code; by default with full robot-floor contacts and 50
solver iterations for faithful ground-reaction forces, ``accurate_contacts``); the balancer's
estimator runs at every physics substep and is averaged per control step. Every trial of a
seed starts at the same reference phase in every scenario (so trials pair across cells). A
trial that falls stops, is kept, and is flagged (``fell``, ``fall_step``); later samples are
NaN (``valid`` mask). A non-finite policy output ends a trial like a fall.

CLI: ``python -m husls_lib.scenarios --seeds 10`` writes ``runs/results/<scenario>.npz``
(publish a complete study with ``python -m husls_lib.ship results``).
"""
from __future__ import annotations

import dataclasses
import os
import time
from pathlib import Path
from typing import NamedTuple

import mujoco
import numpy as np

from husls_lib import balance as B
from husls_lib import balancers as BL
from husls_lib import commands as CM
from husls_lib import constants as C
from husls_lib import feasible as FE
from husls_lib import paths as P
from husls_lib import policy_files as PF
from husls_lib import recording as R
from husls_lib import scenario_table as ST
from husls_lib import study as STUDY
from husls_lib import task as TK
from husls_lib import writes as W
from husls_lib.fanout import ray_map
from husls_lib.native import diverged, imitation_site_ids, readings
from husls_lib.provenance import git_revision, strict_json
from husls_lib.reference import load_default
from husls_lib.robot import arm_pose, build_robot


# the cell table lives in the light module husls_lib.scenario_table (figures and docs read it too)
Scenario, SCENARIO_TABLE, SCENARIOS = ST.Scenario, ST.SCENARIO_TABLE, ST.SCENARIOS
THESIS_SCENARIOS, get_scenario = ST.THESIS_SCENARIOS, ST.get_scenario
RUNS_RESULTS_DIR = P.RUNS_DIR / "results"  # default output


                                   # joints' positions and velocities at the start (the reference's joint speeds are
                                   # ~1-5 rad/s)
SERVO_GAINS = ("critical", "model")  # ScenarioConfig.servo_gains: the same in every laden cell


@dataclasses.dataclass(frozen=True)
class ScenarioConfig:
    """Trial settings. Units: s, kg."""
    duration: float = 10.0          # s per trial
    seeds: tuple = tuple(range(10))  # one trial per seed (same start phase in every scenario)
    sl_mass: float | None = None    # kg, overrides the table's SL mass in sl scenarios (None: table)
    accurate_contacts: bool = True  # full robot-floor contacts, 50 solver iterations (False:
                                    # the training model, 3 iterations: noisier GRFs)
    balance: B.BalanceConfig = B.BalanceConfig()
    controller: BL.ArmControlConfig = BL.ArmControlConfig()  # the balanced cells' arm controller
                                    # (balancers.CONTROLLERS; the thesis law by default)
    hardware_limits: bool = False   # clip every actuator's torque to its forcerange (Gen3 32 / 13 N m,
                                    # H1's motors); violations are counted either way (limit_report)
    feasible_arms: bool = False     # every arm target (hook, balancer, held pose) through the feasibility
                                    # filter (husls_lib.feasible: ramped in from the pose, rate-limited
                                    # to Gen3's joint speeds); off in the shipped study, made before it
    arm_accel: float = FE.ACCEL     # rad/s^2 the filter lets the command's speed change per second
    trial_scheme: str = "draw"      # how a seed makes its start state (task.TRIAL_SCHEMES); the study runs "distinct"
    servo_gains: str = "critical"   # arm position servos of *every* laden cell, balanced or not:
                                    # "critical" (K_p of the model, K_d critically damped at the
                                    # cell's pose, the thesis's balancer design) or "model" (the
                                    # model's kv 50/10, as in training); one value for all cells,
                                    # so "balancer off" differs from "on" in the law alone

    def validated(self) -> "ScenarioConfig":
        if not (np.isfinite(self.duration) and 0 < self.duration <= 3600):
            raise ValueError(f"duration {self.duration!r} s must be finite, in (0, 3600]")
        if len(self.seeds) < 1:
            raise ValueError("need at least one seed")
        if self.sl_mass is not None and not (np.isfinite(self.sl_mass) and 0 <= self.sl_mass <= C.SL_MASS_MAX):
            raise ValueError(f"sl_mass {self.sl_mass!r} kg must be in 0..{C.SL_MASS_MAX}")
        self.balance.validated()
        self.controller.validated()
        if self.trial_scheme not in TK.TRIAL_SCHEMES:
            raise ValueError(f"trial_scheme {self.trial_scheme!r}; allowed: {list(TK.TRIAL_SCHEMES)}")
        if self.servo_gains not in SERVO_GAINS:
            raise ValueError(f"servo_gains {self.servo_gains!r}; allowed: {list(SERVO_GAINS)}")
        FE.check_accel(self.arm_accel)
        return self

    def mass_of(self, sc: Scenario) -> float:
        """kg: the SL mass a trial of scenario ``sc`` runs with."""
        return 0.0 if sc.variant != "sl" else float(sc.sl_mass if self.sl_mass is None else self.sl_mass)


def trial_task(robot, reference=None) -> TK.WalkTask:
    """The training env's walking task on ``robot`` (its default action scale and fall
    thresholds, :mod:`husls_lib.task`; no early terminations besides falls)."""
    return TK.WalkTask(robot, reference or load_default(), TK.ACTION_SCALE, TK.FALL_HEIGHT, TK.FALL_TILT)


class Cell(NamedTuple):
    """A scenario cell built for trials (:func:`setup`)."""
    task: TK.WalkTask                 # the walking task: reference, observation, control law, fall check
    robot: object                  # the trial robot (husls_lib.robot.Robot) at the cell's SL mass
    pose: str                      # the SL arm pose (the balancer's base pose)
    balancer: B.Balancer | None    # the thesis law's gains (None: the cell has no balancer)
    controller: BL.ArmController | None = None  # the arm controller of a balanced cell


def setup(scenario_name: str, cfg: ScenarioConfig, props: bool = False) -> Cell:
    """The :class:`Cell` of a scenario: build once, pass to :func:`run_trial`/:func:`run_scenario`.
    ``props``: the model with the place/pick table and box (:mod:`husls_lib.props`)."""
    sc = get_scenario(scenario_name)
    mass = cfg.mass_of(sc)
    # accurate contacts: the training model's actuators and timestep, more faithful contact forces
    robot = build_robot(sc.variant, pose=sc.pose, training=not cfg.accurate_contacts, props=props)
    if sc.variant == "sl":
        robot.set_sl_mass(mass)
    # the arm servos are set alike in every laden cell (cfg.servo_gains), so a balanced cell
    # differs from its unbalanced twin in the law alone (at g = 0 the trajectories are identical)
    servo = B.make_balancer(robot, cfg.balance, base_pose=sc.pose) if sc.variant == "sl" else None
    if servo is not None and cfg.servo_gains == "critical":
        B.apply_gains(robot, servo)
    if cfg.hardware_limits:
        robot.model.actuator_forcelimited[:] = True  # torques clipped to the model's forcerange
    balancer = servo if sc.balancer else None
    controller = BL.make_controller(robot, cfg.balance, cfg.controller, sc.pose) if sc.balancer else None
    return Cell(trial_task(robot), robot, sc.pose, balancer, controller)


def trial_start(robot, task: TK.WalkTask, seed: int, pose: str, scheme: str = "draw") -> tuple:
    """(MjData, start frame k0) of a trial: :meth:`husls_lib.task.WalkTask.initial_state` at ``seed``'s
    reference phase (and, in the distinct scheme, its joint offsets), the SL arms (sl) at
    ``pose`` and their servos holding it."""
    model, idx = robot.model, robot.idx
    data = mujoco.MjData(model)
    k0 = TK.start_frame(seed, task.reference.n_frames, scheme)
    mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
    arm_q = arm_pose(pose) if robot.has_sl else None
    data.qpos[:], data.qvel[:] = task.initial_state(k0, arm_q, np)
    if scheme == "distinct":
        dq, dv = TK.start_perturbation(seed, len(data.qpos[task.ix["jq"]]))
        data.qpos[task.ix["jq"]] += dq
        data.qvel[task.ix["jv"]] += dv
    if robot.has_sl:
        data.ctrl[idx.ctrl_arm] = arm_q
    mujoco.mj_forward(model, data)
    return data, k0


def balancer_hook(trial: "Trial") -> np.ndarray:
    """The arm-target hook of the balanced cells (control fusion): the cell's arm controller
    (:mod:`husls_lib.balancers`; the thesis law by default) at the trial's state."""
    return trial.controller.targets(BL.state_of(trial))


def step_and_estimate(robot, data, body_weight: float, cfg: B.BalanceConfig):
    """One control step of physics (the held ``data.ctrl``, 5 substeps) with the balancer's
    estimator at every substep, averaged (:class:`husls_lib.balance.Estimate`); None if
    MuJoCo met a diverged state (it resets such a state silently)."""
    substeps = int(round(C.CONTROL_DT / robot.model.opt.timestep))
    samples = []
    for _ in range(substeps):
        mujoco.mj_step(robot.model, data)
        samples.append(B.estimate(robot.model, data, robot.idx, body_weight, cfg))
    return None if diverged(data) else B.average_estimates(samples)


class Trial:
    """One trial advanced a control step at a time: what :func:`run_trial` loops over, and
    what the interactive viewer (:mod:`husls_lib.view`) steps while drawing.

    Each :meth:`step`: the policy sees the walking task's observation and sets the legs'
    targets (:meth:`husls_lib.task.WalkTask.ctrl`: reference plus residual); an arm hook (``arm_hook(trial)
    -> (n,) rad``, or None: hold; the balancer's :func:`balancer_hook` when the scenario has
    it on) sets the arms'; physics runs 5 substeps with the estimator at each; the new balance
    error is masked / filtered by the balancer's settings; a fall, a diverged state or a
    non-finite action ends the trial (``done``, ``fall_step``).
    """
    def __init__(self, scenario: str, policy, seed: int, cfg: ScenarioConfig = ScenarioConfig(), built=None,
                 arm_hook=None):
        self.cfg = cfg.validated()
        self.task, self.robot, self.pose, self.balancer, self.controller = built or setup(scenario, cfg)
        # policy None: actions come from outside (apply/finish; the dm_env view, husls_lib.scenario_env)
        self.policy = PF.check_policy(policy, self.task) if policy is not None else None
        self.scenario, self.seed = scenario, seed
        self.arm_hook = arm_hook or (balancer_hook if self.controller is not None else None)
        self.mass = cfg.mass_of(get_scenario(scenario))
        self.body_weight = B.body_weight(self.robot.model)
        self.site_ids = imitation_site_ids(self.robot.model)
        self.limits = None
        self.reset()

    def reset(self) -> None:
        """Back to the seed's start state."""
        self.data, self.k0 = trial_start(self.robot, self.task, self.seed, self.pose, self.cfg.trial_scheme)
        self.i, self.done, self.fall_step = 0, False, -1
        self.last_action, self.d_cmd, self.prev_com = np.zeros(self.task.action_size), np.zeros(2), None
        self._action = self.last_action  # the action apply() set, committed by finish()
        self.last_estimate, self.com_vel = None, np.zeros(3)
        self.limits = FE.LimitMonitor(self.robot)
        if self.controller is not None:
            self.controller.reset()
        self.limiter = None
        if self.cfg.feasible_arms and self.robot.has_sl:  # the command starts where the arms are
            self.limiter = FE.Limiter(self.robot.backpack.n_arms, accel=self.cfg.arm_accel)
            self.limiter.reset(self.data.qpos[self.robot.idx.qpos_arm])

    def step(self):
        """One control step; returns its :class:`husls_lib.balance.Estimate`, or None once the
        trial has ended (then ``fall_step`` says where)."""
        if self.done:
            return None
        action = np.asarray(self.policy(self.observation()), dtype=float)
        est = step_and_estimate(self.robot, self.data, self.body_weight, self.cfg.balance) if self.apply(action) else None
        return self.finish(est)

    def observation(self) -> np.ndarray:
        """The walking task's observation (obs_size,) at this control step."""
        return self.task.observe(readings(self.robot.model, self.data, self.site_ids), self.k0 + self.i,
                                 self.last_action, self.mass, np)

    def apply(self, action: np.ndarray) -> bool:
        """Set ``data.ctrl`` for ``action`` (11,): the legs' targets and the arm hook's (or the
        held) arm targets; False (nothing set) for a non-finite action, which MuJoCo would zero silently."""
        if not np.isfinite(action).all():
            return False
        arm_q = self.arm_hook(self) if self.arm_hook is not None else self.data.ctrl[self.robot.idx.ctrl_arm]
        if self.limiter is not None:
            arm_q = self.limiter(arm_q)
        self.data.ctrl[:] = self.task.ctrl(self.k0 + self.i, action, arm_q, np)
        self._action = action
        return True

    def finish(self, est):
        """After the physics of a step (:func:`step_and_estimate`'s ``est``, None: diverged or
        not applied): the balance error, the limit report, the fall check; returns ``est`` or None."""
        if est is None:
            self.done, self.fall_step = True, self.i
            return None
        data, bal, k = self.data, self.cfg.balance, self.k0 + self.i
        com_vel = np.zeros(3) if self.prev_com is None else (est.com - self.prev_com) / C.CONTROL_DT
        self.prev_com, self.last_estimate, self.com_vel = est.com, est, com_vel
        self.limits.update(data)
        self.d_cmd = B.command_error(bal, B.balance_error(est.com, com_vel, est.cos, bal.error), self.d_cmd,
                                     C.CONTROL_DT)
        self.last_action = self._action
        if float(self.task.fallen({"qpos": data.qpos}, self.task.reference.frame(k + 1), np)) > 0:
            self.done, self.fall_step = True, self.i
        self.i += 1
        return est


def run_trial(scenario: str, policy, seed: int, cfg: ScenarioConfig = ScenarioConfig(),
              built=None, arm_hook=None) -> dict:
    """One trial. ``policy``: obs -> action (e.g. ``husls_lib.policy_files.load_policy``);
    ``arm_hook(trial) -> (n,) rad`` (n = 7 per arm): the arms' targets at each control step (None: the cell's
    own, i.e. hold, or the balancer in the balanced cells; see :class:`Trial`); ``built``: the cell
    :func:`setup` made for ``scenario`` and ``cfg`` (made here if None).

    Returns per-control-step arrays (T = duration / 20 ms): ``time`` (T,) s, ``com`` (T, 3),
    ``cos`` (T, 3), ``d_xy`` (T, 2) m, ``phase`` (T,) contact phase, ``contact`` (T, 2),
    ``grf_z`` (T, 2) N, ``base_pos`` (T, 3), ``base_quat`` (T, 4), ``sl_q`` / ``sl_tau`` /
    ``sl_target`` (T, n) rad / N m / rad (NaN for baseline), ``d_cmd`` (T, 2) m the error the
    balancer acted on next, ``tau`` (T, nu) N m, ``qpos`` (T, nq), ``qvel`` (T, nv),
    ``valid`` (T,), and ``fell``, ``fall_step`` (-1 if it did not fall), ``start_frame``, and the
    hardware-limit report (:class:`husls_lib.feasible.LimitMonitor`, :data:`husls_lib.feasible.LIMIT_FIELDS`).
    """
    trial = Trial(scenario, policy, seed, cfg, built, arm_hook)
    n = int(round(cfg.duration / C.CONTROL_DT))
    rec = R.empty_record(n, trial.robot.model, len(trial.robot.idx.qpos_arm) or len(C.SL_ARM_JOINTS))
    for i in range(n):
        est = trial.step()
        if est is None:
            break
        R.record_step(rec, i, trial.robot, trial.data, est, trial.d_cmd)
        if trial.done:  # fell on this step: recorded, then stop
            break
    rec.update(fell=trial.fall_step >= 0, fall_step=trial.fall_step, start_frame=trial.k0, **trial.limits.report)
    return rec


def run_scenario(scenario: str, policy, cfg: ScenarioConfig = ScenarioConfig(),
                 progress: bool = True, built=None, arm_hook=None, workers: int = 1, ray: bool = False,
                 ray_address: str | None = None) -> dict:
    """All seeds of one scenario, stacked: every field gets a leading (seeds,) axis.
    ``policy``: obs -> action, or a policy folder (loaded with ``policy_files.load_any``);
    ``built``: :func:`setup`'s output for this scenario and ``cfg`` (built here if None);
    ``arm_hook``: the arms' targets per step (:func:`run_trial`). The metadata records only
    the cell's own balancer: name a custom hook where you save the result.
    ``workers`` > 1: the trials run in that many worker processes (a policy folder is needed, and
    no hook); each trial depends on its seed alone, so the numbers are the same for any count.
    ``ray``: the trials run as Ray tasks instead (:func:`husls_lib.fanout.ray_map`; a local Ray on
    ``workers`` CPUs, or the cluster at ``ray_address``), with the same numbers."""
    if isinstance(policy, (str, Path)):
        policy_dir, policy = Path(policy), None
    else:
        policy_dir = None
    if int(workers) != workers or workers < 1:
        raise ValueError(f"workers {workers!r} must be an integer >= 1")
    if (workers > 1 or ray) and (policy_dir is None or arm_hook is not None or built is not None):
        raise ValueError("workers > 1 or ray needs the policy as a folder path, and no arm_hook or built cell "
                         "(each worker process builds its own)")
    built = built or setup(scenario, cfg)
    if ray:

        trials = ray_map(_worker_trial, [(scenario, str(policy_dir), cfg, s) for s in cfg.seeds], address=ray_address,
                         num_cpus=int(workers), progress=progress, desc=f"{scenario} trials")
    elif workers > 1:
        trials = _parallel_trials(scenario, policy_dir, cfg, int(workers), progress)
    else:
        policy = policy if policy is not None else PF.load_any(policy_dir)
        seeds = cfg.seeds
        if progress:
            from tqdm.auto import tqdm
            seeds = tqdm(seeds, desc=f"{scenario} trials", unit="trial")
        trials = [run_trial(scenario, policy, s, cfg, built=built, arm_hook=arm_hook) for s in seeds]
    out = {k: np.stack([t[k] for t in trials]) for k in R.FIELDS + R.OPTIONAL_FIELDS}
    out["fell"] = np.array([t["fell"] for t in trials])
    out["fall_step"] = np.array([t["fall_step"] for t in trials])
    out["start_frame"] = np.array([t["start_frame"] for t in trials])
    out.update({k: np.stack([t[k] for t in trials]) for k in FE.LIMIT_FIELDS})  # (seeds, nu) / (seeds, n)
    out["seeds"] = np.asarray(cfg.seeds)
    robot, pose, balancer = built[1], built[2], built[3]
    out["body_weight"] = np.asarray(B.body_weight(robot.model))
    sc = get_scenario(scenario)
    out["meta"] = {"scenario": scenario, "pose": pose, "thesis_name": sc.thesis, "duration_s": cfg.duration,
                   "sl_mass_kg": cfg.mass_of(sc), "accurate_contacts": cfg.accurate_contacts,
                   "control_dt_s": C.CONTROL_DT, "seeds": list(cfg.seeds), "trial_scheme": cfg.trial_scheme,
                   "qpos_arm": np.asarray(robot.idx.qpos_arm).tolist(),
                   "ctrl_arm": np.asarray(robot.idx.ctrl_arm).tolist(),
                   "balancer": None if balancer is None else {
                       **dataclasses.asdict(cfg.balance), "kp": balancer.kp.tolist(), "kd": balancer.kd.tolist()},
                   **({"controller": dataclasses.asdict(cfg.controller)} if balancer is not None
                      and cfg.controller != BL.ArmControlConfig() else {}),
                   **({"hardware_limits": True} if cfg.hardware_limits else {}),
                   **({"feasible_arms": True} if cfg.feasible_arms else {}),
                   **({"arm_accel": cfg.arm_accel} if cfg.arm_accel != FE.ACCEL else {}),
                   "servo_gains": cfg.servo_gains if sc.variant == "sl" else None,
                   "arm_servo_kp_kd": None if sc.variant != "sl" else [
                       robot.model.actuator_gainprm[robot.idx.ctrl_arm, 0].tolist(),
                       (-robot.model.actuator_biasprm[robot.idx.ctrl_arm, 2]).tolist()],
                   "actuators": [robot.model.actuator(i).name for i in range(robot.model.nu)]}
    return out


_WORKER: dict = {}  # per worker process: (scenario, policy folder, cfg) -> (policy, cell)


def _worker_trial(scenario: str, policy_dir: str, cfg: ScenarioConfig, seed: int) -> dict:
    """One trial in a worker process; the policy and cell are built once per process."""
    key = (scenario, policy_dir, cfg)
    if key not in _WORKER:
        _WORKER.clear()
        _WORKER[key] = (PF.load_any(policy_dir), setup(scenario, cfg))
    policy, cell = _WORKER[key]
    return run_trial(scenario, policy, seed, cfg, built=cell)


def _parallel_trials(scenario: str, policy_dir: Path, cfg: ScenarioConfig, workers: int, progress: bool) -> list:
    """:func:`run_trial` for every seed of ``cfg`` in ``workers`` spawned processes, in seed order."""
    import concurrent.futures as cf
    import multiprocessing as mp

    with cf.ProcessPoolExecutor(max_workers=workers, mp_context=mp.get_context("spawn")) as pool:
        futures = [pool.submit(_worker_trial, scenario, str(policy_dir), cfg, s) for s in cfg.seeds]
        if progress:
            from tqdm.auto import tqdm
            for _ in tqdm(cf.as_completed(futures), total=len(futures), desc=f"{scenario} trials (x{workers})",
                          unit="trial"):
                pass
        return [f.result() for f in futures]


SWEEP_OBJECTIVE = (
    "stated before the sweep: the per-trial median GCSM (m; lower = more complete re-stabilisation, "
    "the thesis's own metric) on neutral_balanced trials of the tuning seeds 100-109 (disjoint from "
    "the study's seeds 0-9); a setting with any fall is rejected; the setting with the lowest median "
    "of per-trial values is chosen, and it counts as helping only if a paired Wilcoxon test against "
    "the balancer off (same seeds) gives p < 0.05")
SWEEP_SEEDS: tuple[int, ...] = tuple(range(100, 110))  # tuning set; the study uses 0..9
SWEEP_GAINS: tuple[float, ...] = (0.02, 0.05, 0.1, 0.2, 0.5)  # low values first, as in the thesis
SWEEP_VARIANTS: dict[str, dict] = B.VARIANTS  # the balancer law's variants (balance.VARIANTS)


def sweep_settings(variants=None, gains=SWEEP_GAINS) -> list[tuple[str, float, B.BalanceConfig]]:
    """(variant, gain, BalanceConfig) for every variant x gain, after the balancer-off control
    ("off", 0.0). ``ValueError`` for unknown variants or negative gains."""
    variants = list(variants or SWEEP_VARIANTS)
    unknown = [v for v in variants if v not in SWEEP_VARIANTS]
    if unknown:
        raise ValueError(f"unknown balancer variants {unknown}; allowed: {list(SWEEP_VARIANTS)}")
    gains = [float(g) for g in gains]
    if not gains or not all(np.isfinite(g) and g > 0 for g in gains):
        raise ValueError(f"gains {gains!r} must be a non-empty list of finite values > 0")
    out = [("off", 0.0, B.BalanceConfig(gain=0.0))]
    for v in variants:
        for g in gains:
            out.append((v, g, B.BalanceConfig(gain=g, **SWEEP_VARIANTS[v]).validated()))
    return out


def gain_sweep(policy, variants=None, gains=SWEEP_GAINS,
               cfg: ScenarioConfig = ScenarioConfig(seeds=SWEEP_SEEDS),
               progress: bool = True, cell: str = "neutral_balanced") -> dict:
    """Tune the balancer (variant x gain) on ``cell`` trials; objective :data:`SWEEP_OBJECTIVE`.

    Returns ``{"rows": [{variant, gain, falls, trials, gcsm_per_trial, median_gcsm_m, mean_d_m,
    p_vs_off}], "best": {variant, gain, p_vs_off, helps} or None, "objective": text}``.
    """
    if not get_scenario(cell).balancer:
        raise ValueError(f"scenario {cell!r} has no balancer to tune")
    settings = sweep_settings(variants, gains)
    bar = None
    if progress:
        from tqdm.auto import tqdm
        bar = tqdm(total=len(settings), desc="balancer sweep", unit="setting")
    rows, off = [], None
    for variant, g, bal in settings:
        c = dataclasses.replace(cfg, balance=bal)
        row = {"variant": variant, "gain": g, **STUDY.gcsm_row(run_scenario(cell, policy, c, progress=False), off)}
        off = np.asarray(row["gcsm_per_trial"]) if off is None else off
        rows.append(row)
        if bar is not None:
            bar.update()
            bar.set_postfix_str(f"{variant} g={g:g}: {row['falls']} falls, GCSM {row['median_gcsm_m']:.4f}")
    if bar is not None:
        bar.close()
    ok = [r for r in rows[1:] if r["falls"] == 0 and np.isfinite(r["median_gcsm_m"])]
    best = None
    if ok:
        b = min(ok, key=lambda r: r["median_gcsm_m"])
        helps = bool(np.isfinite(b["p_vs_off"]) and b["p_vs_off"] < 0.05 and b["median_gcsm_m"] < rows[0]["median_gcsm_m"])
        best = {"variant": b["variant"], "gain": b["gain"], "p_vs_off": b["p_vs_off"], "helps": helps}
    return {"rows": rows, "best": best, "objective": SWEEP_OBJECTIVE}


SWEEP_FILE = "gain_sweep.json"


def write_gain_sweep(policy, variants, gains, cfg: ScenarioConfig, path, policy_path: str = "",
                     progress: bool = True) -> dict:
    """Run :func:`gain_sweep` and write it as strict JSON (rows, best setting, objective, trial
    config, the policy's folder, git revision, wall time; NaN as null); returns what was written."""
    t0 = time.time()
    out = gain_sweep(policy, variants, gains, cfg, progress=progress)
    out.update(seeds=list(cfg.seeds), duration_s=cfg.duration, trial_scheme=cfg.trial_scheme,
               default_gain=B.BalanceConfig().gain,
               git_revision=git_revision(), wall_time_s=round(time.time() - t0, 1),
               command=ScenariosCommand(seeds=len(cfg.seeds), duration=cfg.duration, sweep=True,
                                        gains=tuple(float(g) for g in gains),
                                        variants=tuple(variants) if variants else None,
                                        curriculum_policy=str(policy_path or ScenariosCommand.curriculum_policy),
                                        out=str(Path(path).parent)).command(),
               policy=P.repo_relative(policy_path))
    W.write_json(path, strict_json(out))
    return out


def sweep_publication(path) -> W.Publication:
    """``ship sweep``: a gain sweep of the whole grid (off + every variant x every default gain) on
    the full tuning set, of distinct trials -> ``data/study/gain_sweep.json``."""
    sweep = W.read_json(W.finished_source(path, "sweep file"))
    try:
        cells = {(r["variant"], float(r["gain"])) for r in sweep["rows"]}
        seeds, duration = list(sweep["seeds"]), float(sweep["duration_s"])
    except (KeyError, TypeError) as err:
        raise ValueError(f"{path} is not a sweep file (missing {err})") from None
    want = {(v, float(g)) for v in SWEEP_VARIANTS for g in SWEEP_GAINS}
    if not want <= cells or len(sweep["rows"]) != len(want) + 1:
        raise ValueError(f"{path}: {len(sweep['rows'])} rows; the shipped sweep is off + {len(SWEEP_VARIANTS)} "
                         f"variants x {len(SWEEP_GAINS)} gains (missing {sorted(want - cells)})")
    if seeds != list(SWEEP_SEEDS) or duration < 10.0:
        raise ValueError(f"{path}: seeds {seeds}, {duration:g} s; the shipped sweep uses {list(SWEEP_SEEDS)} of >= 10 s")
    if sweep.get("trial_scheme") != "distinct":  # sweeps without the field predate it (draw)
        raise ValueError(f"{path}: trials of the draw scheme repeat one another; the shipped sweep runs "
                         "--trial-scheme distinct")
    return W.Publication(P.RESULTS_DIR, {SWEEP_FILE: Path(path)})


@dataclasses.dataclass(frozen=True)
class ScenariosCommand:
    """Everything ``python -m husls_lib.scenarios`` takes (the CLI and the repeat line derive from it)."""
    seeds: int = CM.option(10, "trials per scenario (seeds 0..N-1; the sweep uses 100..100+N-1)", low=1, high=1000)
    duration: float = CM.option(10.0, "s per trial")
    baseline_policy: str = CM.option(str(P.POLICIES_DIR / "baseline"), "policy folder of the baseline cell", path=True)
    curriculum_policy: str = CM.option(str(P.POLICIES_DIR / "curriculum"), "policy folder of the laden cells",
                                       path=True)
    out: str = CM.option(str(RUNS_RESULTS_DIR), "output folder (publish a full study or sweep with "
                         "`python -m husls_lib.ship`)", path=True, always=True)
    scenarios: tuple = CM.option(SCENARIOS, "the cells to run", choices=list(SCENARIOS))
    sweep: bool = CM.option(False, "instead: tune the balancer (variant x gain) and write gain_sweep.json")
    gains: tuple = CM.option(SWEEP_GAINS, "the sweep's gains", type=float)
    variants: tuple | None = CM.option(None, "the sweep's balancer variants (None: all)", choices=list(SWEEP_VARIANTS))
    balancer: str = CM.option("thesis", "balancer variant of the balanced cells (a confirmatory run of a sweep's "
                              "pick)", choices=list(SWEEP_VARIANTS))
    gain: float = CM.option(B.BalanceConfig().gain, "balancer gain g (m -> m)", low=0.0, high=B.MAX_GAIN)
    controller: str = CM.option("thesis", "arm controller of the balanced cells (husls_lib.balancers)",
                                choices=list(BL.CONTROLLERS))
    hardware_limits: bool = CM.option(False, "clip every actuator torque to its limit (Gen3 32 / 13 N m, H1's motors)")
    trial_scheme: str = CM.option("distinct", "how a seed makes its start state: distinct (every trial new, the "
                                  "study's) or draw (the files made before 2026-12-23)", choices=list(TK.TRIAL_SCHEMES),
                                  always=True)
    workers: int = CM.option(os.cpu_count() or 1, "trial processes (the numbers are the same for any count)", low=1)
    ray: bool = CM.option(False, "run the trials as Ray tasks (a local Ray on --workers CPUs, or --ray-address)")
    ray_address: str | None = CM.option(None, "a running Ray cluster (\"auto\" on one of its nodes, or HOST:6379)")

    def scenario_config(self) -> ScenarioConfig:
        first = SWEEP_SEEDS[0] if self.sweep else 0
        return ScenarioConfig(duration=self.duration, seeds=tuple(range(first, first + self.seeds)),
                              balance=B.BalanceConfig(gain=self.gain, **SWEEP_VARIANTS[self.balancer]),
                              controller=BL.ArmControlConfig(self.controller),
                              hardware_limits=self.hardware_limits, trial_scheme=self.trial_scheme).validated()

    def validated(self) -> "ScenariosCommand":
        """``ValueError``/``FileNotFoundError`` naming the bad value; nothing runs."""
        CM.check_bounds(self)
        if self.ray_address and not self.ray:
            raise ValueError("ray_address needs --ray")
        if self.ray and self.sweep:
            raise ValueError("--ray runs the scenario cells; the sweep runs serially")
        self.scenario_config()
        if self.sweep:
            sweep_settings(self.variants, self.gains)
        for pol, variant in ((self.baseline_policy, "baseline"), (self.curriculum_policy, "sl")):
            if PF.policy_variant(pol) != variant:
                raise ValueError(f"policy folder {str(pol)!r} was trained on variant {PF.policy_variant(pol)!r}; "
                                 f"its scenarios need {variant!r}")
        return self

    def command(self) -> str:
        return CM.command("python -m husls_lib.scenarios", self)


def main() -> None:
    """The command line: ``python -m husls_lib.scenarios --help``."""
    CM.run_cli("python -m husls_lib.scenarios", ScenariosCommand, run_command, CM.summary(__doc__))


def run_command(cmd: ScenariosCommand) -> None:
    """Run a :class:`ScenariosCommand`: the cells (``<out>/<cell>.npz``) or the gain sweep."""
    cmd = cmd.validated()
    cfg = cmd.scenario_config()
    out_dir = P.check_output(cmd.out)
    with W.folder_lock(out_dir):
        if cmd.sweep:
            out = write_gain_sweep(PF.load_any(cmd.curriculum_policy), cmd.variants, cmd.gains, cfg,
                                   out_dir / SWEEP_FILE, policy_path=cmd.curriculum_policy)
            for r in out["rows"]:
                print(f"{r['variant']:>14} g={r['gain']:<5g} {r['falls']}/{r['trials']} fell, median GCSM "
                      f"{r['median_gcsm_m']:.4f} m, p vs off {r['p_vs_off']:.3g}")
            print(f"best {out['best']} -> {out_dir / SWEEP_FILE}")
            return
        run_scenarios(cmd.scenarios, cmd, cfg, out_dir)


def run_scenarios(names, cmd: ScenariosCommand, cfg: ScenarioConfig, out_dir: Path) -> None:
    """Run ``names`` and write ``<out_dir>/<name>.npz``, all at the end
    (:func:`husls_lib.paths.staged_writes`): a failing later scenario leaves the earlier files as they were.
    Each file records the command that repeats it (that cell alone)."""
    done = []
    with P.staged_writes(out_dir) as stage:
        for name in names:
            pol_path = cmd.baseline_policy if get_scenario(name).policy == "baseline" else cmd.curriculum_policy
            t0 = time.time()
            res = run_scenario(name, pol_path if cmd.workers > 1 or cmd.ray else PF.load_any(pol_path), cfg,
                               workers=cmd.workers, ray=cmd.ray, ray_address=cmd.ray_address)
            one = dataclasses.replace(cmd, scenarios=(name,), out=str(out_dir))
            R.save_results(res, stage / f"{name}.npz", policy=P.repo_relative(pol_path),
                         policy_sha256=PF.policy_digest(pol_path), command=one.command(),
                         wall_time_s=round(time.time() - t0, 1))
            done.append((name, int(res["fell"].sum()), len(res["fell"])))
    for name, fell, n in done:
        print(f"{name}: {fell}/{n} trials fell -> {out_dir / f'{name}.npz'}")


if __name__ == "__main__":
    main()
