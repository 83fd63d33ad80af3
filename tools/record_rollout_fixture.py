"""Record ``tests/data/rollout_fixture.npz``: what the shipped policies do, for the refactor tests.

For each shipped policy (baseline on the baseline variant, curriculum on the sl variant):
a fixed observation batch (the observations of a 25-step env rollout from key 0) with the
policy's actions on it, and the trajectories (qpos) of a fixed seed through each rollout
loop the package has: the jitted env rollout, the evaluate episode loop and the scenario
trial loop. ``tests/test_task.py`` checks that the current code still gives the same.

    python tools/record_rollout_fixture.py      # rewrites tests/data/rollout_fixture.npz

Recorded at git 9c23fda (before the walking task was shared, issue #18).
"""
from __future__ import annotations

import jax
import numpy as np

from husls_lib import evaluate as E
from husls_lib import walking_bar as WB
from husls_lib import paths as P
from husls_lib import scenarios as S
from husls_lib.env import EnvConfig, WalkEnv, rollout
from husls_lib.provenance import git_revision
from husls_lib.policy_files import load_policy

STEPS = 25  # control steps (0.5 s)
CASES = {  # name -> (policy folder, env variant, evaluate condition, scenario)
    "baseline": ("baseline", "baseline", "baseline", "baseline"),
    "curriculum": ("curriculum", "sl", "static_reach", "static_reach_balanced"),
}


def record() -> dict:
    out = {"git_revision": np.asarray(git_revision() or "unknown"), "steps": np.asarray(STEPS)}
    for name, (folder, variant, condition, scenario) in CASES.items():
        policy = load_policy(P.POLICIES_DIR / folder)
        pose = WB.condition_spec(condition)[1]
        env = WalkEnv(EnvConfig(variant=variant, pose=pose))
        r = rollout(env, policy, jax.random.PRNGKey(0), STEPS)
        out[f"{name}/obs"] = r["obs"].astype(np.float32)
        out[f"{name}/actions"] = np.asarray(policy(r["obs"]))
        out[f"{name}/env_qpos"] = r["qpos"]
        out[f"{name}/env_reward"] = r["reward"]
        ev = E.run_env_episodes(policy, condition, WB.EvalConfig(episodes=1, duration=STEPS * 0.02,
                                                                 cross_physics=()), batch=1)
        out[f"{name}/evaluate_qpos"] = ev["qpos"][0]
        tr = S.run_trial(scenario, policy, 0, S.ScenarioConfig(duration=STEPS * 0.02))
        out[f"{name}/trial_qpos"] = tr["qpos"]
        out[f"{name}/trial_sl_target"] = tr["sl_target"]
    return out


if __name__ == "__main__":
    path = P.ROOT / "tests" / "data" / "rollout_fixture.npz"
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(path, **record())
    print(f"wrote {P.repo_relative(path)}")
