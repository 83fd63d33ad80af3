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
# # 05 · The three scenarios
#
# Thesis §2.4: the same starting reference phase per seed in each of
#
# 1. **baseline walking** — H1 without SLs, the baseline policy (`data/policies/baseline`);
# 2. **static payload** — SLs locked in the forward-reaching pose, 25 kg, the curriculum policy,
#    balancer off;
# 3. **dynamic balancing** — the curriculum policy plus the balancer (notebook 04), neutral base pose.
#
# Trials run on native MuJoCo with full robot–floor contacts and 50 solver iterations (faithful
# GRFs). At full size (10 seeds × 10 s, as `python -m husls_lib.scenarios --seeds 10`) this notebook
# writes `data/results/<scenario>.npz`, the files notebook 06 draws from; in fast mode it runs 2
# short seeds into a temporary folder and leaves the shipped files alone.

# %%
import husls_lib  # first: headless rendering on machines without a display
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from husls_lib import scenarios as S
from husls_lib.fast import fast_mode, pick
from husls_lib.robot import format_table
from husls_lib.train import POLICIES_DIR, load_policy

SEEDS = pick(full=tuple(range(10)), fast=(0, 1))
DURATION = pick(full=10.0, fast=3.0)
OUT = S.RESULTS_DIR if not fast_mode() else Path(tempfile.mkdtemp(prefix="husls_results_"))
print("fast mode:", fast_mode(), "| writing to", OUT)
policies = {"baseline": load_policy(POLICIES_DIR / "baseline"),
            "curriculum": load_policy(POLICIES_DIR / "curriculum")}

# %% [markdown]
# ## Run

# %%
cfg = S.ScenarioConfig(duration=DURATION, seeds=SEEDS)
results = {}
for name in S.SCENARIOS:
    policy = policies["baseline" if name == "baseline" else "curriculum"]
    res = S.run_scenario(name, policy, cfg)
    S.save_results(res, OUT / f"{name}.npz", policy="baseline" if name == "baseline" else "curriculum",
                   command=f"notebooks/05_scenarios.ipynb (seeds {len(SEEDS)}, {DURATION} s)")
    results[name] = S.load_results(OUT / f"{name}.npz")
rows = [{"scenario": n, "trials": len(r["fell"]), "fell": int(r["fell"].sum()),
         "mean recorded s": round(float(r["valid"].sum(1).mean() * 0.02), 2)} for n, r in results.items()]
print(format_table(rows))

# %% [markdown]
# ## CoM paths (top view)

# %%
fig, ax = plt.subplots(figsize=(9, 3))
for name, res in results.items():
    v = res["valid"][0]
    ax.plot(res["com"][0][v, 0], res["com"][0][v, 1], label=name)
ax.set(xlabel="x (m)", ylabel="y (m)", title="seed 0 CoM path", aspect="equal"); ax.legend(); plt.show()

# %% [markdown]
# ## Check

# %%
for name, res in results.items():
    assert set(S.FIELDS) <= set(res) and res["com"].shape[0] == len(SEEDS)
    assert np.isfinite(res["com"][res["valid"]]).all()
starts = {name: tuple(res["start_frame"]) for name, res in results.items()}
assert len(set(starts.values())) == 1, starts  # same initial phase per seed in every scenario
print("notebook 05 checks passed")
