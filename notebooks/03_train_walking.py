# ---
# jupyter:
#   jupytext:
#     text_representation:
#       extension: .py
#       format_name: percent
#       format_version: '1.3'
#       jupytext_version: 1.19.8
#   kernelspec:
#     display_name: Python 3
#     language: python
#     name: python3
# ---

# %% [markdown]
# # 03 · Training the walking policy
#
# Thesis §2.2: a PPO agent learns to walk by imitating the reference (Fig. imitation_loop), while a
# curriculum scheduler raises the SLs' mass and moves the arms forward (Fig. control_framework).
#
# * **Environment** `husls_lib.env.WalkEnv` — brax's `Env` interface over native MuJoCo on the CPU
#   cores (`backend="native"`, the default here) or MJX (`backend="mjx"`, for GPUs). The policy
#   outputs 11 numbers; the leg and torso servos track `q_ref(t+1) + 0.3 · action` (reference plus
#   residual). Episodes start at a random phase of the reference (RSI), last 10 s, and end early on a
#   fall (pelvis below 0.6 m or tilt above 0.8 rad).
# * **Reward** `husls_lib.reward` — the thesis's table; each term is logged separately. One term is
#   ours and off by default: `root` (pelvis heading and velocity), see docs/methods.md.
# * **Curriculum** `husls_lib.curriculum` — task $T_i = (m_i, p_i^{arm})$ per episode, from the
#   global step count; no re-compilation at a stage change.
# * **PPO** `husls_lib.train` — brax PPO, policy MLP [1024, 512, 256] tanh and γ = 0.99 in the
#   `paper` preset; `cpu` for a laptop (hours); `smoke` for CI (minutes).
#
# This notebook runs the `smoke` preset live (the learning it shows is a few thousand steps, not a
# walking policy), then draws the thesis's training-curves figure from shipped training logs when
# they exist (`data/policies/*/log.csv`, made by `python -m husls_lib.train --preset cpu --layers 512 256 128 ...`; each folder's `run.json` has the full command).
#
# *Run time on a 2-core laptop-class CPU: about 2 minutes at full size (`HUSLS_FAST=0`), less in fast mode (bench/README.md).*

# %%
import husls_lib  # first: headless rendering on machines without a display
import json

import jax
import matplotlib.pyplot as plt
import mediapy
import numpy as np

from husls_lib import constants as C
from husls_lib import curriculum as CU
from husls_lib import env as E
from husls_lib import figures
from husls_lib import quat as Q
from husls_lib import reward as RW
from husls_lib import train as T
from husls_lib import policy_files as PF
from husls_lib.robot import build_robot, format_table, render_frames
from husls_lib.fast import fast_mode, pick
from husls_lib.paths import RUNS_DIR

VIDEO_SECONDS = pick(full=4.0, fast=1.0)
VIDEO = pick(full=(480, 360), fast=(160, 120))
print("fast mode:", fast_mode())

# %% [markdown]
# ## 1 · The reward of one state, term by term
#
# Thesis Table reward_weights gives the weights; the kernel widths $\alpha_k$ are ours (the thesis
# gives none) — or LocoMuJoCo's (`RW.locomujoco_config()`: $w\,e^{-\alpha\,\mathrm{mean}(err^2)}$,
# α = 10, 2, 100, 10, 0.1), the framework the thesis's code appears to build on. Below, one simulated
# state after a zero-action step, each imitation term computed by hand next to the library's value:

# %%
cfg = RW.RewardConfig()
print(format_table([{"term": t, "weight": getattr(cfg, f"w_{t}"), "alpha (ours)": getattr(cfg, f"alpha_{t}", "-"),
                     "alpha (LocoMuJoCo)": RW.LOCOMUJOCO_ALPHAS.get(f"alpha_{t}", "-")} for t in RW.TERMS]))
env = E.WalkEnv(E.EnvConfig(variant="sl", sl_mass=25.0, pose="static_reach"))
s0 = jax.jit(env.reset)(jax.random.PRNGKey(0))
s1, r = jax.jit(env.advance)(s0, jax.numpy.zeros(env.action_size))
sim = env.features(r, s0.info["prev_site_pos"])
ref = env.ref_features(env.ref_frame(s1.info["frame0"] + s1.info["t"]))
err = {k: np.asarray(sim[k]) - np.asarray(ref[k]) for k in ("joint_pos", "joint_vel", "site_pos", "site_vel")}
angle = np.asarray(Q.angle_between(sim["site_quat"], ref["site_quat"], jax.numpy))
by_hand = {"joint_pos": cfg.w_joint_pos * np.exp(-cfg.alpha_joint_pos * np.sum(err["joint_pos"] ** 2)),
           "joint_vel": cfg.w_joint_vel * np.exp(-cfg.alpha_joint_vel * np.sum(err["joint_vel"] ** 2)),
           "site_pos": cfg.w_site_pos * np.exp(-cfg.alpha_site_pos * np.sum(err["site_pos"] ** 2)),
           "site_quat": cfg.w_site_quat * np.exp(-cfg.alpha_site_quat * np.sum(angle ** 2)),
           "site_vel": cfg.w_site_vel * np.exp(-cfg.alpha_site_vel * np.sum(err["site_vel"] ** 2))}
library = RW.reward_terms(sim, ref, 0.0, cfg, jax.numpy)
loco = RW.reward_terms(sim, ref, 0.0, RW.locomujoco_config(), jax.numpy)
print(format_table([{"term": k, "by hand": round(float(v), 5), "library": round(float(library[k]), 5),
                     "LocoMuJoCo kernel": round(float(loco[k]), 5)} for k, v in by_hand.items()]))
print(f"survival {float(library['survival'])} per step: {float(library['survival']) / sum(by_hand.values()):.0f}x "
      "all imitation terms together -- the policy is paid mostly for staying up")

# %% [markdown]
# ## 2 · The curriculum
#
# Five stages over the run (paper: every 100 M of 500 M steps); the `cpu` and `smoke` presets
# scale the boundaries with their step budgets.

# %%
print(format_table(CU.schedule_table(CU.CurriculumConfig())))

# %% [markdown]
# ## 3 · One episode with zero policy action
#
# With `action = 0` the servos track the reference alone: the reward is almost all survival (5.0
# per step) until the robot falls — the open-loop reference cannot keep H1 up (notebook 02).

# %%
print("observation size", env.observation_size, "| action size", env.action_size)
zero = E.rollout(env, lambda obs: jax.numpy.zeros(env.action_size), jax.random.PRNGKey(0), 100)
steps = int(np.argmax(zero["done"])) + 1 if zero["done"].any() else len(zero["done"])
fig, ax = plt.subplots(figsize=(9, 3))
for name in ("joint_pos", "site_pos", "site_quat"):
    ax.plot(zero["terms"][name][:steps], label=name)
ax.set(xlabel="control step", ylabel="weighted term", title=f"zero action: fell after {steps} steps")
ax.legend(); plt.show()

# %% [markdown]
# ## 4 · PPO, in the open (smoke preset, live)
#
# `husls_lib.train.train` is this brax call plus a CSV log, a progress bar, checkpoints and
# `run.json`. The PPO hyper-parameters of a preset are one dictionary, `T.ppo_settings(cfg)`:

# %%
from brax.training.agents.ppo import train as ppo

tcfg = T.preset("smoke")
print({k: v for k, v in T.ppo_settings(tcfg).items() if k != "network_factory"})
train_env = E.WalkEnv(E.EnvConfig(variant="sl", curriculum=CU.CurriculumConfig(total_steps=tcfg.num_timesteps),
                                  num_envs=tcfg.num_envs, episode_length=tcfg.episode_length))
curve = []
make_policy, params, _ = ppo.train(
    environment=train_env, num_timesteps=tcfg.num_timesteps, wrap_env_fn=E.wrap_for_training,
    **T.ppo_settings(tcfg), seed=0, eval_env=T.NoEvalEnv(train_env.observation_size, train_env.action_size),
    num_evals=2, run_evals=False, log_training_metrics=True,
    training_metrics_steps=tcfg.batch_size * tcfg.unroll_length * tcfg.num_minibatches,
    progress_fn=lambda step, m: curve.append((step, float(m.get("episode/sum_reward", np.nan)),
                                              float(m.get("episode/stage", np.nan)) / max(float(m.get("episode/length", 1)), 1))))
curve = [c for c in curve if np.isfinite(c[1])]
print(f"{len(curve)} logged updates; last mean episode return {curve[-1][1]:.1f}")
smoke_policy = make_policy(params, deterministic=True)

# %% [markdown]
# The shipped recipes are rows of `T.RECIPES`: `python -m husls_lib.train --recipe NAME --init-from
# FOLDER --out runs/NAME` fills every option left at its default (`curriculum` from a baseline seed,
# the study's laden policies; `envelope` from a curriculum seed, the walker for arm work). The line
# each one repeats as (what a run's `run.json` records):

# %%
for name in T.RECIPES:
    print(f"{name}:", T.RunConfig(out=f"runs/{name}_sK", recipe=name).command())

# %% [markdown]
# ## 5 · Training curves (thesis Fig. training_curves)
#
# Mean episode return and length against env steps of the shipped policies (their `log.csv`,
# written by `python -m husls_lib.train`; the full command is in each `run.json`), curriculum stage
# changes dashed. Per-term curves show what the policy was paid for: survival dominates.
#
# ![shipped training curves](../figures/training_curves.png)
#
# Videos of the shipped policies (side view, the first evaluation episode; written by `python -m
# husls_lib.evaluate --policy data/policies/<name>` and `python -m husls_lib.ship evaluation runs/eval/<name> data/policies/<name>`):
# [baseline](../data/policies/baseline/walk.mp4), [curriculum](../data/policies/curriculum/walk.mp4).

# %%
logs = {n: PF.read_log(PF.POLICIES_DIR / n) for n in ("baseline", "curriculum")}
boundaries = json.loads((PF.POLICIES_DIR / "curriculum" / PF.META_NAME).read_text())["curriculum_boundaries"]
fig = figures.training_curves(logs, boundaries, title="shipped logs")
plt.show()
fig, ax = plt.subplots(figsize=(9, 3))
for t in ("joint_pos", "site_pos", "site_quat"):
    ax.plot(logs["curriculum"]["env_steps"], logs["curriculum"][f"term_{t}"], label=t)
ax.set(xlabel="env steps", ylabel="per-step weighted term", title="curriculum policy: imitation terms")
ax.legend(); plt.show()

# %% [markdown]
# ## 6 · Does the shipped policy walk? The walking bar on a short run
#
# `husls_lib.evaluate` checks survival, speed, heading and drift, and — from the simulated contact
# forces — the gait: flight (neither foot loaded), touchdowns per foot per second against the
# reference's, the GRF phase-plane angle, and the leg tracking error. A policy that hops passes the
# first four and fails the gait. Here a short run of each shipped policy (the full bar: 100 × 10 s,
# `python -m husls_lib.evaluate --policy data/policies/<name>`; its result is the folder's
# `evaluation.json`).

# %%
from husls_lib import evaluate as EV
from husls_lib import walking_bar as WB

short = WB.EvalConfig(episodes=pick(full=20, fast=4), duration=pick(full=10.0, fast=3.0))
bar = {}
for name, conds in (("baseline", ["baseline"]), ("curriculum", ["neutral", "random_arms"])):
    res = EV.evaluate(PF.POLICIES_DIR / name, short, video=False, progress=False,
                      out=RUNS_DIR / "notebook_03" / name, conditions=conds)
    bar.update({r["condition"]: r for r in res["conditions"]})
print(WB.format_table(list(bar.values()), short))
walk = E.rollout(E.WalkEnv(E.EnvConfig(variant="baseline")), PF.load_policy(PF.POLICIES_DIR / "baseline"),
                 jax.random.PRNGKey(1), int(VIDEO_SECONDS / C.CONTROL_DT))
frames = render_frames(build_robot("baseline"), walk["qpos"], view="three_quarter", width=VIDEO[0], height=VIDEO[1])
mediapy.show_video(frames, fps=50)

# %% [markdown]
# ## Try this
#
# **A kernel width.** Section 1's state with the site-position kernel 10x stricter
# (`alpha_site_pos` x 10): that term drops toward 0 while the others stay.

# %%
strict = RW.RewardConfig(alpha_site_pos=10 * cfg.alpha_site_pos)
strict_terms = RW.reward_terms(sim, ref, 0.0, strict, jax.numpy)
print(format_table([{"term": k, "default": round(float(library[k]), 5), "site_pos 10x stricter": round(float(strict_terms[k]), 5)}
                    for k in by_hand]))

# %% [markdown]
# ## Check

# %%
for k, v in by_hand.items():                                     # by hand = library
    assert abs(v - float(library[k])) < 1e-6, k
assert zero["terms"]["survival"][0] == 5.0
assert len(curve) >= 2 and np.isfinite([c[1] for c in curve]).all()
assert np.isfinite(np.asarray(smoke_policy(train_env.reset(jax.random.PRNGKey(0)).obs, jax.random.PRNGKey(0))[0])).all()
for cond in ("baseline", "neutral"):                             # the shipped policies walk, not hop
    r = bar[cond]
    assert r["pass"]["survival"] and r["pass"]["flight"] and r["pass"]["grf"], (cond, r["pass"])
assert frames.shape[0] == len(walk["qpos"]) and np.isfinite(walk["qpos"]).all()
assert float(strict_terms["site_pos"]) < float(library["site_pos"])             # stricter kernel, lower term
assert all(float(strict_terms[k]) == float(library[k]) for k in by_hand if k != "site_pos")
print("notebook 03 checks passed")
