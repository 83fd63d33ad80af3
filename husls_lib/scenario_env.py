"""A thesis scenario as a ``dm_env`` environment: dm_control's ``control.Environment`` with a
``Task``, so that dm_env agents and dm_control's interactive viewer run the cells of
:mod:`husls_lib.scenarios` (baseline, static_reach, neutral_balanced, ...)::

    from husls_lib import scenario_env as SE
    env = SE.make("neutral_balanced", seeds=range(10))  # the balanced cell, 10 s episodes
    ts = env.reset()                                # ts.observation["observation"]: (obs_size,)
    ts = env.step(action)                           # action (11,) in [-1, 1]: a policy's output
    from dm_control import viewer                   # needs a display
    viewer.launch(env, policy=SE.dm_policy(load_any("data/policies/curriculum")))

One ``env.step`` is one 20 ms control step of :class:`husls_lib.scenarios.Trial`:
``before_step`` sets the controls (``Trial.apply``: the legs' reference + residual, the
cell's arm hook or balancer), the physics runs the 5 substeps with the balancer's estimator at
each (:class:`ScenarioPhysics`, MuJoCo's plain ``mj_step`` as in ``run_trial``), ``after_step``
finishes the step (``Trial.finish``: balance error, limit report, fall check). The reward is the
training env's imitation reward (``husls_lib.reward``, thesis §2.2.1) at that step; the discount
is 0 at a fall or a diverged state; an episode lasts ``cfg.duration``. Episode ``n`` starts from
seed ``seeds[n % len(seeds)]`` at :func:`husls_lib.scenarios.run_trial`'s start state, and the
trajectory equals ``run_trial``'s for the same policy (tests/test_scenario_env.py).

Where it is the right tool: the viewer and ``dm_env`` agents. The study itself runs
:func:`husls_lib.scenarios.run_scenario` (worker processes, per-step records).
"""
from __future__ import annotations

import mujoco
import numpy as np
from dm_control.mujoco import engine as dm_engine
from dm_control.mujoco import wrapper as dm_wrapper
from dm_control.rl import control
from dm_env import specs

from husls_lib import constants as C
from husls_lib import reward as RW
from husls_lib import scenarios as S
from husls_lib.native import readings


class ScenarioPhysics(dm_engine.Physics):
    """dm_control ``Physics`` of a cell's robot model whose ``step(n)`` is the trial's control
    step: ``n`` plain ``mj_step`` substeps with the balancer's estimator at each
    (:func:`husls_lib.scenarios.step_and_estimate`); the averaged estimate in ``estimate``
    (None: diverged, or the step was skipped for a non-finite action)."""

    trial = None
    skip = False
    estimate = None

    def step(self, nstep: int = 1) -> None:
        t = self.trial
        substeps = int(round(C.CONTROL_DT / self.model.ptr.opt.timestep))
        if nstep != substeps:
            raise ValueError(f"a scenario step is {substeps} substeps (one control step), not {nstep}")
        self.estimate = None if self.skip else S.step_and_estimate(t.robot, self.data.ptr, t.body_weight,
                                                                    t.cfg.balance)


class ScenarioTask(control.Task):
    """The dm_control ``Task`` of one scenario cell (see the module docstring)."""

    def __init__(self, scenario: str, cfg: S.ScenarioConfig = S.ScenarioConfig(), seeds=None, arm_hook=None):
        super().__init__()
        self.cfg = cfg.validated()
        self.seeds = [int(s) for s in (self.cfg.seeds if seeds is None else seeds)]
        if not self.seeds:
            raise ValueError("seeds must name at least one seed")
        self.cell = S.setup(scenario, self.cfg)
        self.trial = S.Trial(scenario, None, self.seeds[0], self.cfg, self.cell, arm_hook)
        self.reward_config = RW.RewardConfig()  # the training env's reward
        self.episode, self.reward, self.prev_site_pos, self.applied = -1, 0.0, None, False

    def initialize_episode(self, physics: ScenarioPhysics) -> None:
        self.episode += 1
        t = self.trial
        t.seed = self.seeds[self.episode % len(self.seeds)]
        t.reset()  # run_trial's start state, copied into the dm_control physics that steps it now
        mujoco.mj_copyData(physics.data.ptr, physics.model.ptr, t.data)
        t.data, physics.trial = physics.data.ptr, t
        ref = t.task.reference.frame(t.k0, xp=np)  # the start state is this reference frame
        self.prev_site_pos = ref["site_pos"] - ref["site_vel"] * C.CONTROL_DT
        self.reward = 0.0

    def before_step(self, action, physics: ScenarioPhysics) -> None:
        self.applied = self.trial.apply(np.asarray(action, dtype=float))
        physics.skip = not self.applied

    def after_step(self, physics: ScenarioPhysics) -> None:
        t = self.trial
        ref = t.task.reference.frame(t.k0 + t.i + 1, xp=np)
        sim = t.task.features(readings(t.robot.model, t.data, t.site_ids), self.prev_site_pos, np)
        est = t.finish(physics.estimate if self.applied else None)
        if est is None:  # diverged or a non-finite action: no reward
            self.reward = 0.0
            return
        terms = RW.reward_terms(sim, t.task.ref_features(ref, np), float(t.done), self.reward_config, np)
        self.reward, self.prev_site_pos = float(RW.total(terms)), sim["site_pos"]

    def action_spec(self, physics) -> specs.BoundedArray:
        return specs.BoundedArray((self.trial.task.action_size,), np.float64, -1.0, 1.0, name="action")

    def observation_spec(self, physics) -> dict:
        return {"observation": specs.Array((self.trial.task.observation_size,), np.float32, name="observation")}

    def get_observation(self, physics) -> dict:
        return {"observation": np.asarray(self.trial.observation(), dtype=np.float32)}

    def get_reward(self, physics) -> float:
        return self.reward

    def get_termination(self, physics):
        return 0.0 if self.trial.done else None


def make(scenario: str, cfg: S.ScenarioConfig = S.ScenarioConfig(), seeds=None, arm_hook=None) -> control.Environment:
    """The ``dm_env.Environment`` of ``scenario`` (:data:`husls_lib.scenarios.SCENARIOS`) with
    ``cfg``'s cell settings and duration; ``seeds`` (default ``cfg.seeds``) cycle over episodes;
    ``arm_hook(trial) -> (n,) rad`` as in :func:`husls_lib.scenarios.run_trial`."""
    task = ScenarioTask(scenario, cfg, seeds, arm_hook)
    physics = ScenarioPhysics.from_model(dm_wrapper.MjModel(task.cell.robot.model))
    substeps = int(round(C.CONTROL_DT / task.cell.robot.model.opt.timestep))
    return control.Environment(physics, task, time_limit=task.cfg.duration, n_sub_steps=substeps,
                               legacy_step=False)


def dm_policy(policy):
    """A dm_control viewer / dm_env agent policy (``TimeStep -> action (11,)``) of a package
    policy ``obs (obs_size,) -> action (11,)`` (e.g. ``policy_files.load_any(folder)``)."""
    return lambda time_step: np.asarray(policy(time_step.observation["observation"]), dtype=float)
