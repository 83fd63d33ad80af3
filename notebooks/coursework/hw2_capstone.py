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
# # Coursework 2 · Capstone: a balancer of your own
#
# Design an arm controller for the backpack's two arms and run it through the scenario runner
# in the thesis's dynamic-balancing cell (`neutral_balanced`: the shipped curriculum policy walks,
# your controller sets the 14 arm targets every 20 ms). It is scored against the same cell with
# the balancer off (`neutral`) on the same seeds. The visible test runs seeds 100–101; the
# autograder runs four seeds it keeps back. Marks: 5.
#
# Your class gets the trial robot (`husls_lib.robot.Robot`, 25 kg of SLs) and implements the
# interface of `husls_lib.balancers.ArmController`: `reset()` (a new trial starts) and
# `targets(state)` → (14,) rad, where `state` is a `husls_lib.balancers.ArmState` (time, the
# masked CoM–CoS error `d_cmd`, CoM and its velocity, contact phase, read-only model and data).
# Notebook 04 derives the thesis's law (`q = q_b − g·pinv(J_xy)·d`) and the arms' momentum budget.
#
# *Optional, not graded:* train a walker that passes the walking bar (`python -m husls_lib.train
# --preset smoke ...` runs in minutes; `--preset cpu --bar-every 2000000` stops at the bar) and
# check it with `python -m husls_lib.evaluate --policy runs/NAME`.

# %%
import numpy as np

from husls_lib import balance as B
from husls_lib import constants as C
from husls_lib import metrics as M
from husls_lib import scenarios as S
from husls_lib.fast import pick
from husls_lib.paths import POLICIES_DIR
from husls_lib.policy_files import load_any

policy = load_any(POLICIES_DIR / "curriculum")
DURATION = pick(full=10.0, fast=5.0)  # s per trial (HUSLS_FAST=1: shorter)


def score(controller_class, seeds, duration=DURATION):
    """Your controller in the balanced cell vs the balancer off, on the same seeds: falls and
    the median per-trial GCSM (m; lower = the CoM comes closer to the support's centre each
    cycle, the thesis's reading of better) of each."""
    cfg = S.ScenarioConfig(duration=duration, seeds=tuple(seeds))
    cell = S.setup("neutral_balanced", cfg)
    cell = cell._replace(controller=controller_class(cell.robot))  # your controller drives the arms
    mine = S.run_scenario("neutral_balanced", policy, cfg, built=cell, progress=False)
    off = S.run_scenario("neutral", policy, cfg, progress=False)
    g = {k: float(np.median(M.scenario_gcsm_per_trial(r, C.CONTROL_DT))) for k, r in (("mine", mine), ("off", off))}
    return {"falls": int(mine["fell"].sum()), "falls_off": int(off["fell"].sum()),
            "gcsm": g["mine"], "gcsm_off": g["off"],
            "sl_target_range": float(np.nanmax(np.ptp(mine["sl_target"][mine["valid"]], axis=0)))}


def passes(s, tolerance=0.001):
    """The bar: no more falls than the balancer off, a median GCSM at most 1 mm above off's (no
    worse than off, within the noise of a few trials), and arms that move (peak-to-peak range of
    some arm target > 1e-4 rad)."""
    return s["falls"] <= s["falls_off"] and s["gcsm"] <= s["gcsm_off"] + tolerance and s["sl_target_range"] > 1e-4


# %% [markdown]
# ```otter
# # BEGIN QUESTION
# name: q1_my_balancer
# points: 5
# ```

# %% [markdown]
# ## Q1 · Your balancer
#
# Write `MyBalancer`. The reference solution is the thesis's law (`B.make_balancer(robot, ...)`
# gives its gains; `law.targets(d)` is `q_b − K d`); make it yours — a damping term on the CoM
# velocity, a capture-point error, momentum (notebook 04 §6) — and keep the arm offsets small (the
# walking policy was trained with arm motions up to 0.3 rad per joint). Measured on seeds 100–101,
# 10 s trials: median GCSM 18.5 mm with the balancer off, 15.7 mm with the law, 15.2 mm with the law
# plus 0.05 s of CoM velocity in `d`. On the study's 30 seeds (figures/results.md) the law lowers
# GCSM by 2.4 mm [1.7, 3.2], the QP controller by 2.5 mm, while the momentum law raises it by 1.1 mm
# and a static trim raises DTW to the baseline by 28: the bar is "no worse than off". Can yours beat the law?

# %% [markdown]
# ```otter
# # BEGIN SOLUTION
# ```

# %%
class MyBalancer:
    def __init__(self, robot):
        self.law = B.make_balancer(robot, B.BalanceConfig(gain=0.02))  # the thesis's law at g = 0.02  # SOLUTION

    def reset(self):
        pass  # SOLUTION

    def targets(self, state):
        return self.law.targets(state.d_cmd)  # q_b - K d  # SOLUTION


# %% [markdown]
# ```otter
# # END SOLUTION
# ```

# %% [markdown]
# ```otter
# # BEGIN TESTS
# ```

# %%
s = score(MyBalancer, seeds=(100, 101))
assert passes(s), s

# %%
""" # BEGIN TEST CONFIG
hidden: true
points: 4
""" # END TEST CONFIG
import time

t0 = time.perf_counter()
s = score(MyBalancer, seeds=(300, 301, 302, 303))
assert passes(s), s
assert time.perf_counter() - t0 < 600, "a controller step must not take longer than the physics"

# %% [markdown]
# ```otter
# # END TESTS
# ```

# %% [markdown]
# ```otter
# # END QUESTION
# ```
