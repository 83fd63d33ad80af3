"""Arm joint speeds over Gen3's, commanded and realised, with and without the feasibility filter.

    python bench/arm_speeds.py [--episodes 4] [--seconds 5]

Part 1 (training env, the shipped curriculum policy, 25 kg): per episode, the realised peak arm
joint speed over Gen3's (husls_lib.feasible.joint_speeds) with the arms held, with every joint at
0.5 rad, 0.2-0.39 Hz (the corner at Gen3 speed) through the filter, and the same sines raw; steps
after a fall are left out. Part 2 (the shipped study's files): each balanced cell's arm target
stream and realised arm motion, peak step speed over Gen3's. docs/methods.md quotes both.
"""
import argparse

import jax
import numpy as np

from husls_lib import curriculum as CU
from husls_lib import env as E
from husls_lib import feasible as FE
from husls_lib import recording as RC
from husls_lib.paths import POLICIES_DIR, RESULTS_DIR
from husls_lib.policy_files import load_policy

p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
p.add_argument("--episodes", type=int, default=4)
p.add_argument("--seconds", type=float, default=5.0)
args = p.parse_args()
policy = load_policy(POLICIES_DIR / "curriculum")
speed = FE.joint_speeds(2)
corner = dict(max_amplitude=0.5, freq_range=(0.2, 0.389), from_stage=1, probability=1.0, corner_share=1.0)
motions = {"held": CU.ArmMotionConfig(max_amplitude=0.0, from_stage=1, probability=1.0, feasible=True),
           "corner at Gen3 speed, filtered": CU.ArmMotionConfig(**corner, feasible=True),
           "corner at Gen3 speed, raw": CU.ArmMotionConfig(**corner)}
for name, motion in motions.items():
    env = E.WalkEnv(E.EnvConfig(variant="sl", pose="neutral", sl_mass=25.0, arm_motion=motion))
    step, rows = jax.jit(env.step), []
    for seed in range(args.episodes):
        state, peak, n = env.reset(jax.random.PRNGKey(seed)), 0.0, 0
        for n in range(int(round(args.seconds / 0.02))):
            state = step(state, policy(state.obs))
            if float(state.done):
                break
            peak = max(peak, float((np.abs(np.asarray(state.pipeline_state.qvel)[env.robot.idx.qvel_arm]) / speed).max()))
        rows.append(f"{peak:.2f}" + ("" if not float(state.done) else f" (fell at {(n + 1) * 0.02:.2f} s)"))
    print(f"{name:32s} realised peak x Gen3: " + ", ".join(rows))
for cell in ("neutral_balanced", "neutral_balanced_momentum", "neutral_balanced_qp", "static_reach_balanced", "neutral"):
    r = RC.load_results(RESULTS_DIR / f"{cell}.npz")
    ok = [r["valid"][k] for k in range(len(r["valid"]))]
    tgt = [FE.speed_ratio(r["sl_target"][k][ok[k]]).max() for k in range(len(ok))]
    real = [FE.speed_ratio(r["sl_q"][k][ok[k]]).max() for k in range(len(ok))]
    print(f"{cell:28s} target stream peak {max(tgt):.2f}x, realised peak {max(real):.2f}x "
          f"(median over trials {np.median(real):.2f}x), {len(ok)} trials")
