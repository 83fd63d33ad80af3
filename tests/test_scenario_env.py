"""husls_lib.scenario_env: the scenario trial as a dm_env environment (dm_control control.Environment)."""
import unittest

import numpy as np
import pytest
from dm_env import test_utils

from husls_lib import evaluate as EV
from husls_lib import policy_files as PF
from husls_lib import scenario_env as SE
from husls_lib import scenarios as S

CFG = S.ScenarioConfig(duration=0.6)


@pytest.fixture(scope="module")
def policy():
    return PF.load_any("data/policies/curriculum")


def _episode(env, act):
    ts, steps = env.reset(), []
    while not ts.last():
        ts = env.step(act(ts))
        steps.append((ts, env.physics.data.qpos.copy(), env.physics.data.ctrl.copy()))
    return steps


@pytest.mark.parametrize("scenario", ["neutral_balanced", "baseline"])
def test_episodes_equal_run_trial(policy, scenario):
    """The same policy and seed give run_trial's trajectory, arm targets (the balancer's) included;
    episodes cycle through the seeds."""
    pol = policy if scenario != "baseline" else PF.load_any("data/policies/baseline")
    env = SE.make(scenario, CFG, seeds=[3, 5])
    for seed in (3, 5, 3):
        steps = _episode(env, SE.dm_policy(pol))
        rec = S.run_trial(scenario, pol, seed, CFG)
        n = int(rec["valid"].sum())
        assert len(steps) == n == 30
        np.testing.assert_array_equal(np.array([q for _, q, _ in steps]), rec["qpos"][:n])
        if scenario != "baseline":
            ctrl_arm = np.array([c for _, _, c in steps])[:, env.task.cell.robot.idx.ctrl_arm]
            np.testing.assert_array_equal(ctrl_arm, rec["sl_target"][:n])
            assert np.ptp(rec["sl_target"][:n], axis=0).max() > 0  # the balancer moved the arms


def test_reward_is_the_training_reward(policy):
    """Reward = survival + the imitation terms that evaluate.recorded_terms gets from the states."""
    env = SE.make("neutral", CFG, seeds=[2])
    steps = _episode(env, SE.dm_policy(policy))
    rec = S.run_trial("neutral", policy, 2, CFG)
    n = int(rec["valid"].sum())
    frames = rec["start_frame"] + 1 + np.arange(n)
    terms = EV.recorded_terms(env.task.trial.task, env.task.cell.robot.model, rec["qpos"][:n], rec["qvel"][:n],
                              frames, rec["valid"][:n])
    imitation = sum(terms[k] for k in EV.IMITATION_TERMS)
    rewards = np.array([ts.reward for ts, _, _ in steps])
    # within 5e-3 of 5: the env reads site positions after mj_step, one 4 ms substep behind qpos
    # (MuJoCo computes positions before it integrates), as the training env's readings do;
    # recorded_terms recomputes them from qpos
    np.testing.assert_allclose(rewards[1:], 5.0 + imitation[1:], atol=5e-3)
    assert imitation[1:].mean() > 0.02  # the imitation terms are in it, not just survival
    assert all(ts.discount == 1.0 for ts, _, _ in steps)  # walked the whole episode


def test_a_fall_ends_the_episode_with_discount_zero():
    """Zero actions (the reference's PD targets alone) fall within 10 s; a NaN action ends at once."""
    env = SE.make("neutral", S.ScenarioConfig(duration=10.0), seeds=[0])
    steps = _episode(env, lambda ts: np.zeros(11))
    assert len(steps) < 500 and steps[-1][0].discount == 0.0
    assert steps[-1][0].reward < steps[0][0].reward  # the fall penalty
    env.reset()
    ts = env.step(np.full(11, np.nan))
    assert ts.last() and ts.discount == 0.0 and ts.reward == 0.0
    with pytest.raises(ValueError, match="seeds"):
        SE.make("neutral", CFG, seeds=[])


class ScenarioEnvConformance(test_utils.EnvironmentTestMixin, unittest.TestCase):
    """dm_env's own conformance checks (specs, reset/step/last, random actions in the spec)."""

    def make_object_under_test(self):
        return SE.make("neutral_balanced", S.ScenarioConfig(duration=0.2), seeds=[0, 1])
