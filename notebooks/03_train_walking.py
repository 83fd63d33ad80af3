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
#   ours and off by default: `root` (pelvis heading and velocity), see the README.
# * **Curriculum** `husls_lib.curriculum` — task $T_i = (m_i, p_i^{arm})$ per episode, from the
#   global step count; no re-compilation at a stage change.
# * **PPO** `husls_lib.train` — brax PPO, policy MLP [1024, 512, 256] tanh and γ = 0.99 in the
#   `paper` preset; `cpu` for a laptop (hours); `smoke` for CI (minutes).
#
# This notebook runs the `smoke` preset live (the learning it shows is a few thousand steps, not a
# walking policy), then draws the thesis's training-curves figure from shipped training logs when
# they exist (`data/policies/*/log.csv`, made by `python -m husls_lib.train --preset cpu --layers 512 256 128 ...`; each folder's `run.json` has the full command).

# %%
import husls_lib  # first: headless rendering on machines without a display
import json
import tempfile
from pathlib import Path

import jax
import matplotlib.pyplot as plt
import mediapy
import numpy as np

from husls_lib import curriculum as CU
from husls_lib import env as E
from husls_lib import figures
from husls_lib import reward as RW
from husls_lib import train as T
from husls_lib.robot import build_robot, format_table, render_frames
from husls_lib.fast import fast_mode, pick

VIDEO_SECONDS = pick(full=4.0, fast=1.0)
VIDEO = pick(full=(480, 360), fast=(160, 120))
print("fast mode:", fast_mode())

# %% [markdown]
# ## 1 · Reward weights (thesis) and kernel widths (ours)

# %%
cfg = RW.RewardConfig()
rows = [{"term": t, "weight": getattr(cfg, f"w_{t}"), "alpha": getattr(cfg, f"alpha_{t}", "-")}
        for t in RW.TERMS]
print(format_table(rows))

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
env = E.WalkEnv(E.EnvConfig(variant="sl", sl_mass=25.0, pose="static_reach"))
print("observation size", env.observation_size, "| action size", env.action_size)
zero = E.rollout(env, lambda obs: jax.numpy.zeros(env.action_size), jax.random.PRNGKey(0), 100)
steps = int(np.argmax(zero["done"])) + 1 if zero["done"].any() else len(zero["done"])
fig, ax = plt.subplots(figsize=(9, 3))
for name in ("joint_pos", "site_pos", "site_quat"):
    ax.plot(zero["terms"][name][:steps], label=name)
ax.set(xlabel="control step", ylabel="weighted term", title=f"zero action: fell after {steps} steps")
ax.legend(); plt.show()

# %% [markdown]
# ## 4 · Train the smoke preset (live)

# %%
run_dir = Path(tempfile.mkdtemp(prefix="husls_smoke_"))
meta = T.train("smoke", "sl", run_dir, seed=0)
log = T.read_log(run_dir)
print(f"{meta['final_step']} steps in {meta['wall_time_s']:.0f} s "
      f"(first update after {meta['time_to_first_update_s']:.0f} s, mostly JIT); "
      f"checkpoints at {meta['checkpoints']}")

# %% [markdown]
# ## 5 · Training curves (thesis Fig. training_curves)
#
# Mean episode return and length against env steps, curriculum stage changes dashed. Drawn from the
# shipped logs of the trained policies when present, else from the smoke run above.

# %%
shipped = [p for p in sorted(T.POLICIES_DIR.glob("*/log.csv")) if len(T.read_log(p)["env_steps"]) >= 2]
if shipped:  # the trained policies' own logs and curriculum boundaries (run.json)
    logs = {p.parent.name: T.read_log(p) for p in shipped}
    boundaries = sorted({b for p in shipped if (p.parent / T.META_NAME).exists()
                         for b in json.loads((p.parent / T.META_NAME).read_text())["curriculum_boundaries"]})
    source = "shipped logs: " + ", ".join(p.parent.name for p in shipped)
else:
    logs, boundaries = {"smoke run": log}, meta["curriculum_boundaries"]
    source = "this notebook's smoke run (no shipped policies yet)"
fig = figures.training_curves(logs, boundaries, title=source)
plt.show()

# %% [markdown]
# ## 6 · A trained policy, as a video
#
# The shipped baseline policy (`data/policies/baseline`) walking unladen when it is there, else the
# smoke run's policy. Rendered with the full visual model (the training model has no meshes).

# %%
shipped_baseline = T.POLICIES_DIR / "baseline"
if (shipped_baseline / T.META_NAME).exists():
    policy, video_env = T.load_policy(shipped_baseline), E.WalkEnv(E.EnvConfig(variant="baseline"))
else:
    policy, video_env = T.load_policy(run_dir), env
walk = E.rollout(video_env, policy, jax.random.PRNGKey(1), int(VIDEO_SECONDS / 0.02))
frames = render_frames(build_robot(video_env.config.variant), walk["qpos"], view="three_quarter",
                       width=VIDEO[0], height=VIDEO[1])
mediapy.show_video(frames, fps=50)
print("episode return over the clip:", float(walk["reward"].sum()))

# %% [markdown]
# ## Check

# %%
assert len(log["env_steps"]) >= 3 and np.isfinite(log["mean_episode_return"]).all()
assert log["curriculum_stage"][-1] == 5  # the smoke run went through every stage
assert meta["checkpoints"][-1] == meta["final_step"]
assert frames.shape[0] == len(walk["qpos"]) and np.isfinite(walk["qpos"]).all()
assert zero["terms"]["survival"][0] == 5.0
print("notebook 03 checks passed")
