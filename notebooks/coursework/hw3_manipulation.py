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
# ```otter
# # ASSIGNMENT CONFIG
# init_cell: true
# check_all_cell: false
# export_cell: false
# run_tests: false
# generate: true
# ```

# %% [markdown]
# # Coursework 3 · Carrying while walking: task error against balance
#
# The backpack's right arm carries an object (0.5–2.9 kg) while the shipped envelope walker walks.
# In Q1 and Q2 the SL mass is the bare hardware's (19.2 kg), so the object is the arm's only
# payload, within Gen3's rated 4 kg. Q3 looks at the study's 25 kg and where that mass can sit.
# The object's goal is a smooth world path: the pelvis path, low-passed, at the grasp's offset.
# Notebook 07 shows the method, `husls_lib.manipulation` holds it. Q1 measures the task error by
# hand. Q2 picks an arm controller and its weights that carry better than locked arms without
# costing balance. Q3 finds where the 25 kg can sit. The autograder runs Q2 and Q3 on four seeds it
# keeps back. Marks: 8.

# %%
import dataclasses

import mujoco
import numpy as np

from husls_lib import manipulation as MA
from husls_lib import manipulation_metrics as MM
from husls_lib.fast import pick
from husls_lib.paths import DATA_DIR
from husls_lib.policy_files import load_any

policy = load_any(DATA_DIR / "experiments" / "envelope_seed0")
DURATION = pick(full=10.0, fast=4.0)  # s per trial (HUSLS_FAST=1: shorter)
BARE = MA.C.SL_BARE_MASS                # kg: no held load besides the object


def task_trial(cfg, seed):
    """(record, robot) of one task trial of ``cfg`` (a ManipConfig) at ``seed``."""
    rec = MA.run_task_trial(policy, seed, cfg)
    return rec, MA.task_cell(seed, cfg, rec["task"]["object_mass_kg"]).robot


def against_locked(cfg, seeds, **fixed):
    """{"mine": rows, "locked": rows}: the study's rows (``MM.trial_row``) of ``cfg`` and of locked
    arms in the same settings, on the same seeds; ``fixed`` (task, SL mass) is set in both, and so
    are the trial length and Gen3's torque limits."""
    out = {}
    for name, c in (("mine", cfg), ("locked", dataclasses.replace(cfg, controller="locked", com_weight=0.0))):
        c = dataclasses.replace(c, duration=DURATION, hardware_limits=True, **fixed)
        out[name] = [MM.trial_row(*task_trial(c, seed), c, "envelope_seed0", seed) for seed in seeds]
    return out


def score(cfg, seeds):
    """Your carry settings ``cfg`` against locked arms on the same seeds: falls, and the mean over
    seeds of the object's median error (cm) and of the median GCSM (mm)."""
    return {name: {"falls": sum(r["fell"] for r in rows),
                   "error_cm": float(np.mean([r["object_err_cm"] for r in rows])),
                   "gcsm_mm": float(np.mean([r["gcsm_mm"] for r in rows]))}
            for name, rows in against_locked(cfg, seeds, task="carry", sl_mass=BARE).items()}


def passes(s, gain_cm=1.0, gcsm_slack_mm=4.0):
    """The bar: no falls, the object at least ``gain_cm`` closer to its goal than with locked
    arms, and a GCSM at most ``gcsm_slack_mm`` above locked arms'."""
    m, lk = s["mine"], s["locked"]
    return m["falls"] == 0 and m["error_cm"] <= lk["error_cm"] - gain_cm and m["gcsm_mm"] <= lk["gcsm_mm"] + gcsm_slack_mm


example, example_robot = task_trial(MA.ManipConfig(task="carry", controller="ik", duration=2.0, sl_mass=BARE), 7)

# %% [markdown]
# ```otter
# # BEGIN QUESTION
# name: q1_object_error
# points: 2
# ```

# %% [markdown]
# ## Q1 · The task error by hand
#
# Write `object_error_cm(rec, model)`: the median over the recorded steps of the distance (cm)
# between the carried object and its goal. The object is body `MA.OBJECT_BODY`. Its goal at each
# recorded step is `rec["carry_target"]` (one row per step of `rec["qpos"][rec["valid"]]`). Put
# each recorded `qpos` into an `MjData`, run `mujoco.mj_kinematics`, and read the body's `xpos`.

# %% [markdown]
# ```otter
# # BEGIN SOLUTION
# ```

# %%
def object_error_cm(rec, model):
    data = mujoco.MjData(model)  # SOLUTION
    body = model.body(MA.OBJECT_BODY).id  # SOLUTION
    dist = []  # SOLUTION
    for q, goal in zip(rec["qpos"][rec["valid"]], rec["carry_target"]):  # SOLUTION
        data.qpos[:] = q  # SOLUTION
        mujoco.mj_kinematics(model, data)  # SOLUTION
        dist.append(np.linalg.norm(data.xpos[body] - goal))  # SOLUTION
    return 100 * float(np.median(dist))  # SOLUTION


# %% [markdown]
# ```otter
# # END SOLUTION
# ```

# %% [markdown]
# ```otter
# # BEGIN TESTS
# ```

# %%
cfg_ = MA.ManipConfig(task="carry", controller="ik")
want = MM.task_metrics(example, example_robot.model, cfg_)["object_err_cm"]
assert abs(object_error_cm(example, example_robot.model) - want) < 1e-6, want

# %%
""" # BEGIN TEST CONFIG
hidden: true
points: 1
""" # END TEST CONFIG
other, other_robot = task_trial(MA.ManipConfig(task="carry", controller="locked", duration=2.0, sl_mass=BARE), 11)
want = MM.task_metrics(other, other_robot.model, MA.ManipConfig(task="carry"))["object_err_cm"]
assert abs(object_error_cm(other, other_robot.model) - want) < 1e-6, want

# %% [markdown]
# ```otter
# # END TESTS
# ```

# %% [markdown]
# ```otter
# # END QUESTION
# ```

# %% [markdown]
# ```otter
# # BEGIN QUESTION
# name: q2_settings
# points: 3
# ```

# %% [markdown]
# ## Q2 · Carry better without costing balance
#
# Return a `MA.ManipConfig(task="carry", controller=..., com_weight=...)` that passes the bar
# (`passes`). The controllers are `MA.CONTROLLERS`; `com_weight` is for `ik_com` only.
# (`score` sets the SL mass and the duration.) The shipped study
# (`data/experiments/manipulation_study_bare/summary.md`) gives each controller's numbers over four
# walkers. Try a few settings on seeds 100–101 with `score(cfg, (100, 101))` before you
# choose.

# %% [markdown]
# ```otter
# # BEGIN SOLUTION
# ```

# %%
def my_settings():
    return MA.ManipConfig(task="carry", controller="ik_thesis")  # SOLUTION


# %% [markdown]
# ```otter
# # END SOLUTION
# ```

# %% [markdown]
# ```otter
# # BEGIN TESTS
# ```

# %%
s = score(my_settings(), seeds=(100, 101))
assert passes(s), s

# %%
""" # BEGIN TEST CONFIG
hidden: true
points: 2
""" # END TEST CONFIG
s = score(my_settings(), seeds=(300, 301, 302, 303))
assert passes(s), s

# %% [markdown]
# ```otter
# # END TESTS
# ```

# %% [markdown]
# ```otter
# # END QUESTION
# ```


# %% [markdown]
# ```otter
# # BEGIN QUESTION
# name: q3_where_the_load_sits
# points: 3
# ```

# %% [markdown]
# ## Q3 · Where the load sits
#
# At the study's 25 kg, 5.8 kg sit above the bare hardware. The thesis puts them in the grippers,
# 2.9 kg each (`held_load="grippers"`, every walker's training); the study puts them in the
# backpack frame (`held_load="backpack"`, the default). Gen3's joint 1 turns the whole arm about
# an axis that points sideways out of the backpack, so it carries the arm's weight.
#
# 1. Write `gravity_ratio(held_load)`: the robot of `MA.task_cell(0, MA.ManipConfig(held_load=held_load), 0.0)`
#    standing at the base pose (`robot.stand_qpos(MA.CELL)`, velocities zero), the gravity torque on
#    each arm joint (`data.qfrc_bias` at `robot.idx.qvel_arm` after `mujoco.mj_forward`) over its
#    torque limit (`model.actuator_forcerange[robot.idx.ctrl_arm, 1]`), absolute values, shape (14,).
# 2. Return from `touch_settings()` a `MA.ManipConfig(task="touch", ...)` (a controller and a
#    `held_load`) that passes `touch_passes` on `touch_score`. Try both layouts on seeds 100–101.

# %%
def touch_score(cfg, seeds):
    """Your touch settings ``cfg`` and locked arms in the same layout, on the same seeds: falls, and
    the mean over seeds of the median closest approach of the hand to its targets (cm)."""
    return {name: {"falls": sum(r["fell"] for r in rows), "closest_cm": float(np.mean([r["touch_cm"] for r in rows]))}
            for name, rows in against_locked(cfg, seeds, task="touch").items()}


def touch_passes(s, within_cm=12.0, gain_cm=3.0):
    """The bar: no falls, the hand within ``within_cm`` of its targets (median closest approach, mean
    over seeds) and at least ``gain_cm`` closer than with locked arms."""
    m, lk = s["mine"], s["locked"]
    return m["falls"] == 0 and m["closest_cm"] <= within_cm and m["closest_cm"] <= lk["closest_cm"] - gain_cm

# %% [markdown]
# ```otter
# # BEGIN SOLUTION
# ```

# %%
def gravity_ratio(held_load):
    robot = MA.task_cell(0, MA.ManipConfig(held_load=held_load), 0.0).robot  # SOLUTION
    model, idx = robot.model, robot.idx  # SOLUTION
    data = mujoco.MjData(model)  # SOLUTION
    data.qpos[:] = robot.stand_qpos(MA.CELL)  # SOLUTION
    mujoco.mj_forward(model, data)  # SOLUTION
    return np.abs(data.qfrc_bias[idx.qvel_arm] / model.actuator_forcerange[idx.ctrl_arm, 1])  # SOLUTION


def touch_settings():
    return MA.ManipConfig(task="touch", controller="ik", held_load="backpack")  # SOLUTION


# %% [markdown]
# ```otter
# # END SOLUTION
# ```

# %% [markdown]
# ```otter
# # BEGIN TESTS
# ```

# %%
r = gravity_ratio("grippers")
assert r.shape == (14,) and 0.75 < r[0] < 0.9 and gravity_ratio("backpack")[0] < 0.55, r

# %%
""" # BEGIN TEST CONFIG
hidden: true
points: 1
""" # END TEST CONFIG
from husls_lib.feasible import gravity_ratio as library_ratio
from husls_lib.robot import HELD_LOADS
for held in HELD_LOADS:
    robot = MA.task_cell(0, MA.ManipConfig(held_load=held), 0.0).robot
    want = library_ratio(robot, robot.stand_qpos(MA.CELL))
    assert np.allclose(gravity_ratio(held), want, rtol=1e-9, atol=1e-12), held

# %%
s = touch_score(touch_settings(), seeds=(100, 101))
assert touch_passes(s), s

# %%
""" # BEGIN TEST CONFIG
hidden: true
points: 1
""" # END TEST CONFIG
s = touch_score(touch_settings(), seeds=(300, 301, 302, 303))
assert touch_passes(s), s

# %% [markdown]
# ```otter
# # END TESTS
# ```

# %% [markdown]
# ```otter
# # END QUESTION
# ```
