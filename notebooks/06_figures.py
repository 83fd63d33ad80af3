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
# # 06 · The thesis's figures and the results table
#
# Every results figure of thesis Ch. 3, drawn from the shipped files only: the training logs
# (`data/policies/*/log.csv`, made by `python -m husls_lib.train`) and the scenario recordings
# (`data/results/*.npz`, made by `python -m husls_lib.reproduce` — 10 trials of 10 s per scenario).
# The one command `python -m husls_lib.reproduce` regenerates all of it; this notebook explains each
# figure next to the thesis's claim. Fast mode draws the same figures from the same files.

# %%
import husls_lib  # first: headless rendering on machines without a display
import json
import tempfile
from pathlib import Path

import matplotlib.pyplot as plt
from IPython.display import Markdown, display

from husls_lib import figures as F
from husls_lib import reproduce as RP
from husls_lib import scenarios as S
from husls_lib.fast import fast_mode
from husls_lib.train import POLICIES_DIR, read_log

results = {name: S.load_results(S.RESULTS_DIR / f"{name}.npz") for name in S.SCENARIOS}
meta = {name: r["meta"] for name, r in results.items()}
print({n: (m.get("command"), m.get("seeds")) for n, m in meta.items()})
OUT = RP.FIGURES_DIR if not fast_mode() else Path(tempfile.mkdtemp(prefix="husls_figures_"))

# %% [markdown]
# ## Training curves (thesis Fig. training_curves)
#
# Mean episode return and length of the two shipped policies; curriculum stage changes dashed. The
# thesis shows return and length climbing with dips at stage changes as the payload grows.

# %%
logs = {n: read_log(POLICIES_DIR / n) for n in ("baseline", "curriculum")}
bounds = json.loads((POLICIES_DIR / "curriculum" / "run.json").read_text())["curriculum_boundaries"]
fig = F.training_curves(logs, bounds, "shipped training logs"); plt.show()

# %% [markdown]
# ## CoM trajectories (thesis Fig. com_trajectory_final)
#
# Thesis: the static payload's CoM path departs most from baseline walking (DTW 123.71), dynamic
# balancing brings it back towards it (65.54, −47 %).

# %%
fig = F.com_trajectories(results); plt.show()

# %% [markdown]
# ## CoM–CoS distance over a trial (thesis Fig. com_cos_distance_time_final)
#
# D(t) peaks at every contact switch (the CoS jumps to the new stance foot) and falls as the CoM
# travels over the support; double support shaded.

# %%
fig = F.com_cos_distance_time(results); plt.show()

# %% [markdown]
# ## Stability (thesis Fig. stability_analysis_final)
#
# GCSM per gait cycle (lower = the CoM came closer to its support); thesis: dynamic balancing has the
# lowest GCSM. Right: the averaged, time-normalised recovery cycle.

# %%
fig = F.stability_analysis(results); plt.show()

# %% [markdown]
# ## GRF phase plane (thesis Fig. grf_analysis_final)
#
# Left vs right vertical GRF; anti-phase loading lies along 135°. Thesis orientation errors:
# baseline 8.37°, static 5.59°, dynamic 1.95°. The eigenvalue ratio says how elongated the cloud is
# (near 1, the angle means little).

# %%
fig = F.grf_phase_plane(results); plt.show()

# %% [markdown]
# ## Beyond the thesis: SL joints over the gait cycle, and torque demand
#
# The thesis's future work asks how the arms move within a gait cycle; its main limitation is that
# torques were not limited in simulation — the second figure shows the 99th-percentile demand of
# each actuator against its real motor limit.

# %%
fig = F.sl_joint_angles(results["dynamic"]); plt.show()
fig = F.torque_demand(results, RP.torque_limits("sl")); plt.show()

# %% [markdown]
# ## The results table
#
# Our median and bootstrap 95 % CI per scenario next to the thesis's numbers, with a Mann–Whitney
# test of each claimed ordering.

# %%
rows = RP.results_table(results)
RP.write_table(rows, OUT, note="From the shipped data/results files (see their metadata).")
made = RP.make_figures(results, OUT)
display(Markdown(RP.format_markdown(rows)))

# %% [markdown]
# **Reading of the shipped files** (curriculum policy 40.14 M steps, balancer gain 0.05, no trial
# fell): the thesis's balancing claims are *not* reproduced. Dynamic balancing moves the CoM path
# further from baseline walking than the static payload does (DTW up, the thesis found −47 %), and
# its GCSM is the highest, not the lowest. Its GRF orientation error is lower than the static
# payload's (significant), as in the thesis, but both are far from anti-phase (~70–80° against the
# thesis's 2–6°). The gain had to stay small for the policy (trained with still arms) to keep
# walking, so dynamic vs static here is mostly neutral vs forward-reaching arms; see notebook 04.

# %% [markdown]
# ## Check

# %%
assert len(made) == 7 and all(p.stat().st_size > 1000 for p in made)
assert {r["scenario"] for r in rows} == set(S.SCENARIOS)
assert (OUT / "results.md").exists() and (OUT / "results.csv").exists()
print("notebook 06 checks passed")
