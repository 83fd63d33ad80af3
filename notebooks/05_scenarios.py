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
# # 05 · The scenarios, as a controlled study
#
# Thesis §2.4 compares **baseline walking**, a **static payload** (SLs held in the forward-reaching
# pose, balancer off) and **dynamic balancing** (neutral pose, balancer on). Between the last two,
# *two* things change: the arm pose and the balancer. The scenario table adds the cells that
# separate them — a 2 × 2 factorial, pose {reach, neutral} × balancer {off, on}:
#
# | cell | pose | balancer | thesis name |
# |---|---|---|---|
# | `baseline` | (no SLs) | — | baseline walking |
# | `static_reach` | forward reach | off | static payload |
# | `static_reach_balanced` | forward reach | on | — |
# | `neutral` | neutral | off | — |
# | `neutral_balanced` | neutral | on | dynamic balancing |
#
# Every seed starts at the same reference phase in every cell, so trials pair across cells. Trials run
# on native MuJoCo with full robot–floor contacts and 50 solver iterations (faithful GRFs). The
# shipped results (`data/results/*.npz`, 30 seeds × 10 s, the trial count chosen by power) come from `python -m husls_lib.reproduce`,
# published with `python -m husls_lib.ship results runs/results runs/figures`; this notebook runs a small version into `runs/` and leaves
# the shipped files alone.
#
# ![CoM paths of the shipped results](../figures/com_trajectories.png)
#
# *Run time on a 2-core laptop-class CPU: about 1 minute at full size (`HUSLS_FAST=0`), less in fast mode (bench/README.md).*

# %%
import husls_lib  # first: headless rendering on machines without a display
import matplotlib.pyplot as plt
import numpy as np

from husls_lib import scenarios as S
from husls_lib.fast import fast_mode, pick
from husls_lib.paths import POLICIES_DIR, RUNS_DIR
from husls_lib.robot import format_table
from husls_lib.train import load_policy

SEEDS = pick(full=tuple(range(10)), fast=(0, 1))
DURATION = pick(full=10.0, fast=3.0)
OUT = RUNS_DIR / "notebook_05"
print("fast mode:", fast_mode(), "| writing to", OUT)
print(format_table([{"cell": n, "variant": s.variant, "pose": s.pose, "balancer": s.balancer,
                     "SL mass (kg)": s.sl_mass, "policy": s.policy, "thesis": s.thesis or "—"}
                    for n, s in S.SCENARIO_TABLE.items()]))
policies = {name: load_policy(POLICIES_DIR / name) for name in ("baseline", "curriculum")}

# %% [markdown]
# ## One trial, by hand
#
# `run_scenario` is `run_trial` over the seeds. A trial: start at the seed's reference phase, then for
# each 20 ms step observe → act → (balancer) → 5 physics substeps with the estimator → check for a fall
# (notebook 04 writes that loop out). Here one trial per cell, and the arm motion it leads to:

# %%
cfg = S.ScenarioConfig(duration=DURATION, seeds=SEEDS)
one = {name: S.run_trial(name, policies[sc.policy], SEEDS[0], cfg) for name, sc in S.SCENARIO_TABLE.items()}
print(format_table([{"cell": n, "steps": int(r["valid"].sum()), "fell": bool(r["fell"]),
                     "arm motion (rad, max |q - q0|)": round(float(np.nanmax(np.abs(r["sl_q"] - r["sl_q"][:1]),
                                                                             initial=0.0)), 3)}
                    for n, r in one.items()]))

# %% [markdown]
# ## All seeds of every cell

# %%
results = {}
for name, sc in S.SCENARIO_TABLE.items():
    res = S.run_scenario(name, policies[sc.policy], cfg)
    S.save_results(res, OUT / f"{name}.npz", policy=f"data/policies/{sc.policy}",
                   command=f"notebooks/05_scenarios.ipynb (seeds {len(SEEDS)}, {DURATION} s)")
    results[name] = S.load_results(OUT / f"{name}.npz")
rows = [{"scenario": n, "trials": len(r["fell"]), "fell": int(r["fell"].sum()),
         "mean recorded s": round(float(r["valid"].sum(1).mean() * 0.02), 2)} for n, r in results.items()]
print(format_table(rows))

# %% [markdown]
# ## CoM paths (top view)
#
# Seed 0 in every cell. Sideways drift of the whole path is one thing the absolute-path DTW of the
# thesis measures; notebook 06 separates it (detrended DTW, lateral drift).

# %%
fig, ax = plt.subplots(figsize=(9, 3.5))
for name, res in results.items():
    v = res["valid"][0]
    ax.plot(res["com"][0][v, 0], res["com"][0][v, 1], label=name)
ax.set(xlabel="x (m)", ylabel="y (m)", title="seed 0 CoM path", aspect="equal"); ax.legend(fontsize=7); plt.show()

# %% [markdown]
# ## Try this
#
# * **Payload mass:** `S.ScenarioConfig(duration=DURATION, seeds=SEEDS, sl_mass=35.0)` — above the
#   curriculum's 30 kg. Expect more falls in the reach cells first (the reach pose moves the CoM forward).

# %% [markdown]
# ## Check

# %%
for name, res in results.items():
    assert set(S.FIELDS) <= set(res) and res["com"].shape[0] == len(SEEDS) == len(res["fell"])
    assert np.isfinite(res["com"][res["valid"]]).all()
    assert (res["fell"] == (res["fall_step"] >= 0)).all()
    assert (res["meta"]["balancer"] is not None) == S.SCENARIO_TABLE[name].balancer
    assert not res["fell"].any(), (name, res["fall_step"])  # the shipped policies walk every cell (none of 30 fell at full size)
starts = {name: tuple(res["start_frame"]) for name, res in results.items()}
assert len(set(starts.values())) == 1, starts  # same initial phase per seed in every cell
for name, r in one.items():                    # run_scenario's first trial is run_trial's
    np.testing.assert_allclose(results[name]["com"][0][r["valid"]], r["com"][r["valid"]], atol=1e-9)
print("notebook 05 checks passed")
