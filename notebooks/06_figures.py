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
# # 06 · The thesis's figures, the study's results, and what they say
#
# Every results figure of thesis Ch. 3 plus the factorial of notebook 05, drawn from the shipped files
# only: the training logs (`data/policies/*/log.csv`, made by `python -m husls_lib.train`) and the
# scenario recordings (`data/study/<cell>.npz`, made by `python -m husls_lib.reproduce` and
# published with `python -m husls_lib.ship results runs/results runs/figures`, 30 trials of 10 s per cell). The reading at the end is built from
# those files, so it cannot go stale; figures drawn here go to `runs/`.
#
# ![the factorial at a glance](../figures/factorial.png)
#
# *Run time on a 2-core laptop-class CPU: 16 s at full size (`HUSLS_FAST=0`), less in fast mode (bench/README.md).*

# %%
import husls_lib  # first: headless rendering on machines without a display
import json

import matplotlib.pyplot as plt
import numpy as np
from IPython.display import Markdown, display

from husls_lib import analysis as A
from husls_lib import constants as C
from husls_lib import figures as F
from husls_lib import metrics as M
from husls_lib import replay as RL
from husls_lib import report as RE
from husls_lib import reproduce as RP
from husls_lib import scenarios as S
from husls_lib import recording as RC
from husls_lib import study as ST
from husls_lib.paths import POLICIES_DIR, RESULTS_DIR, RUNS_DIR
from husls_lib.policy_files import read_log

results = {name: RC.load_results(RESULTS_DIR / f"{name}.npz") for name in S.SCENARIOS}
print({n: (r["meta"].get("command"), len(r["meta"]["seeds"]), r["meta"]["duration_s"]) for n, r in results.items()})
OUT = RUNS_DIR / "notebook_06"

# %% [markdown]
# ## Training curves (thesis Fig. training_curves)
#
# Mean episode return and length of the two shipped policies; dashed: curriculum stage changes.

# %%
logs = {n: read_log(POLICIES_DIR / n) for n in ("baseline", "curriculum")}
bounds = json.loads((POLICIES_DIR / "curriculum" / "run.json").read_text())["curriculum_boundaries"]
fig = F.training_curves(logs, bounds, "shipped training logs"); plt.show()

# %% [markdown]
# ## CoM trajectories (thesis Fig. com_trajectory_final)
#
# Top view of seed 0's CoM path per cell; the legend gives the median DTW to the baseline's path.
# Thesis: static payload 123.71, dynamic balancing 65.54 (−47 %). Absolute-path DTW also counts
# sideways drift of the whole path, hence the detrended DTW and the lateral-drift row below.

# %%
fig = F.com_trajectories(results); plt.show()

# %% [markdown]
# Seed 0 of the shipped dynamic-balancing cell (`data/study/neutral_balanced.npz`, made by the
# command printed below) as an offline replay: the path above, seen from anywhere at any instant.

# %%
print(results["neutral_balanced"]["meta"].get("command"))
RL.show(results["neutral_balanced"])

# %% [markdown]
# ## CoM–CoS distance over a trial (thesis Fig. com_cos_distance_time_final)
#
# D(t) peaks at every contact switch (the CoS jumps to the new stance foot) and falls as the CoM
# travels over the support; grey bands: the baseline's double support. **Gaps** in a trace are steps
# with no foot loaded above 5 % of body weight (flight): there the CoS, and so D, is undefined.

# %%
fig = F.com_cos_distance_time(results); plt.show()

# %% [markdown]
# ## Stability (thesis Fig. stability_analysis_final)
#
# Left: GCSM per gait cycle (box: quartiles; whiskers: 1.5 IQR; **diamond: mean**). Cycles of one trial
# are not independent, so the tests below use one median per trial. Right: the averaged,
# time-normalised recovery cycle (shaded: ± 1 s.d.).

# %%
fig = F.stability_analysis(results); plt.show()

# %% [markdown]
# ## GRF phase plane (thesis Fig. grf_analysis_final), and the angle by hand
#
# Left vs right vertical GRF per cell, in body weights. Perfect anti-phase loading lies on the dashed
# **135° line**; the ellipse is the PCA fit (2 s.d.) on *contact* samples — flight samples sit at (0, 0)
# and would tilt it toward the in-phase diagonal, so they are dropped and counted. "Variance ratio" =
# major / minor variance: near 1 the cloud is round and its angle means little. The angle is the first
# principal component's direction; computed here by hand for the baseline, next to the library's value:

# %%
fig = F.grf_phase_plane(results); plt.show()
r = results["baseline"]
grf = np.concatenate([r["grf_z"][s][r["valid"][s]] for s in range(len(r["valid"]))]) / float(r["body_weight"])
grf = grf[(grf > 0.05).any(axis=1) & np.isfinite(grf).all(axis=1)]        # contact samples
vals, vecs = np.linalg.eigh(np.cov((grf - grf.mean(0)).T))
major = vecs[:, np.argmax(vals)]
angle = np.degrees(np.arctan2(major[1], major[0])) % 180.0
by_hand = min(abs(angle - 135.0) % 180.0, 180.0 - abs(angle - 135.0) % 180.0)
library = M.scenario_grf_pca(r).orientation_error_deg
print(f"baseline orientation error: by hand {by_hand:.3f}°, library {library:.3f}°")

# %% [markdown]
# **What the orientation error measures.** With perfect anti-phase loading the cloud's major axis
# lies on the 135° line only if both feet carry the same share and vary alike. Our policy leans on
# its right foot (a little over half the load) and that foot's force varies more, which tilts the
# axis away from 135° whatever the arms do. The error tracks that left/right asymmetry, not
# balance: read the two asymmetry metrics beside it, per cell (medians of per-trial values):

# %%
share, asym = zip(*(M.scenario_grf_asymmetry(results[c]) for c in S.SCENARIOS))
err = [np.nanmedian(ST.per_trial_grf_error(results[c])) for c in S.SCENARIOS]
for c, a_, v_, e_ in zip(S.SCENARIOS, share, asym, err):
    print(f"{c:>22}: right-foot share {np.nanmedian(a_):.3f}, variance asymmetry {np.nanmedian(v_):+.3f}, "
          f"orientation error {e_:.1f}°")

# %% [markdown]
# ## Beyond the thesis: SL joints over the gait cycle, and torque demand
#
# First: SL joint angles time-locked to the gait cycle in the balanced neutral cell (**shaded bands:
# ± 1 s.d. over cycles**). Second: each actuator's 99th-percentile |torque| over its real motor limit
# (dashed line = the limit). The Gen3's joint 7 (wrist) carries almost no load, so its bars are near
# zero. The thesis does not limit torques in simulation (its first limitation); the figure shows by
# how much the demand exceeds real motors.

# %%
fig = F.sl_joint_angles(results["neutral_balanced"]); plt.show()
limits = RP.torque_limits("sl")
fig = F.torque_demand(results, limits); plt.show()
worst = {}
for res in results.values():
    for a, r in F.torque_ratios(res, limits).items():
        worst[a] = max(worst.get(a, 0.0), r)
top = max(worst, key=worst.get)
print(f"largest demand: {top} at {worst[top]:.1f}x its motor limit")

# %% [markdown]
# ## The results table
#
# Declared metrics, per-cell medians with bootstrap CIs, the factorial's contrasts (paired Wilcoxon
# on per-trial values), and a verdict per thesis claim.

# %%
tables = ST.results_tables(results)
RE.write_table(tables, OUT, note="From the shipped data/study files (see their metadata).")
made = RP.make_figures(results, OUT, tables=tables)
display(Markdown(RE.format_markdown(tables)))

# %% [markdown]
# ## Reading of the shipped files (built from them)

# %%
def reading(tables: dict) -> str:
    s = tables["summaries"]
    lines = [f"* {v['thesis']}: **{v['verdict']}**" for v in tables["verdicts"]]
    lines.append(f"* DTW (absolute) static_reach {s['dtw']['static_reach']['median']:.1f} vs neutral_balanced "
                 f"{s['dtw']['neutral_balanced']['median']:.1f} (thesis 123.71 vs 65.54); detrended "
                 f"{s['dtw_detrended']['static_reach']['median']:.1f} vs {s['dtw_detrended']['neutral_balanced']['median']:.1f}.")
    f = tables["falls"]
    lines.append("* trials that fell: " + ", ".join(f"{c} {n}/{k}" for c, (n, k) in f.items()) + ".")
    lines.append(f"* the largest torque demand is {top} at {worst[top]:.1f}x its motor limit.")
    return "\n".join(lines)


text = reading(tables)
display(Markdown(text))

# %% [markdown]
# ## One paired test, written out
#
# Trials pair across cells (same seed, same start phase), so a contrast is tested on the per-seed
# differences $d_i$ of per-trial medians: the **Wilcoxon signed-rank** statistic $T^+$ is the sum of
# the ranks of $|d_i|$ over the positive $d_i$. Under "no effect" each sign is a coin flip: without
# tied $|d_i|$ the exact null of $T^+$ counts the subsets of ranks $\{1..n\}$ with each sum
# (`analysis.signed_rank_null`); with ties the normal approximation with the tie-corrected
# variance $\sigma^2 = n(n+1)(2n+1)/24 - \sum_k (t_k^3 - t_k)/48$ and $z = (T^+ - n(n+1)/4)/\sigma$,
# two-sided $p = 2\,\Phi(-|z|)$ — scipy's rule. The shipped cells' trials are all distinct
# (`--trial-scheme distinct`), so their differences have no ties and the exact null applies; the copied
# trials of the older draw scheme tied and forced the approximation. The balancer's effect on GCSM at
# the neutral pose, by hand, next to the library's test:

# %%
from scipy import stats as st

on = M.scenario_gcsm_per_trial(results["neutral_balanced"], C.CONTROL_DT)
off = M.scenario_gcsm_per_trial(results["neutral"], C.CONTROL_DT)
d = (on - off)[np.isfinite(on - off) & (on != off)]
n = len(d)
ranks = st.rankdata(np.abs(d))
t_plus = ranks[d > 0].sum()
_, ties = np.unique(np.abs(d), return_counts=True)
if (ties > 1).any():                                               # normal approximation, tie-corrected
    sigma = np.sqrt(n * (n + 1) * (2 * n + 1) / 24 - np.sum(ties ** 3 - ties) / 48)
    p_by_hand = 2 * st.norm.sf(abs(t_plus - n * (n + 1) / 4) / sigma)
else:                                                              # exact: P(T+ = t), t = 0..n(n+1)/2
    null = A.signed_rank_null(n)
    p_by_hand = min(1.0, 2 * min(null[: int(t_plus) + 1].sum(), null[int(t_plus):].sum()))
_, p_library, n_pairs = A.wilcoxon_paired(on, off)
print(f"n = {n_pairs} pairs ({'ties' if (ties > 1).any() else 'no ties'}), T+ = {t_plus:g}, median difference "
      f"{np.median(d) * 1e3:+.2f} mm; p by hand {p_by_hand:.3g}, library {p_library:.3g}")

# %% [markdown]
# ## The trained policy as the unit: the claims over policy pairs
#
# Trials of one policy are not a sample of the method: the policy varies most (I² > 0.9). So the
# claims over the shipped policy pairs (`data/study/seed_level.json`, made by `python -m
# husls_lib.reproduce --policy-sets ...` and published with `python -m husls_lib.ship seeds`) take one
# effect per policy and pool them with random effects: τ² by DerSimonian–Laird, the mean's CI by
# Hartung–Knapp (a t with k − 1 df), and the prediction interval for a *new* policy,
# μ ± t_(k−2) √(τ² + se²). When that interval holds an effect of the claim's size both ways, the
# verdict is "depends on the policy". The DTW claim, by hand:

# %%
from scipy import stats as st

record = json.loads((RESULTS_DIR / "seed_level.json").read_text())
row = next(r for r in record["claims"] if r["claim"] == "dtw")
y, v = np.array(list(row["per_policy"].values())), np.array(row["per_policy_variance"])
k, w0 = len(y), 1 / v
q_cochran = np.sum(w0 * (y - np.sum(w0 * y) / np.sum(w0)) ** 2)
tau2 = max(0.0, (q_cochran - (k - 1)) / (w0.sum() - (w0 ** 2).sum() / w0.sum()))      # DerSimonian-Laird
w = 1 / (v + tau2)
mu = np.sum(w * y) / w.sum()
se = np.sqrt(max(1.0, np.sum(w * (y - mu) ** 2) / (k - 1)) / w.sum())                # Hartung-Knapp
ci = mu + np.array([-1, 1]) * st.t.ppf(0.975, k - 1) * se
pi = mu + np.array([-1, 1]) * st.t.ppf(0.975, k - 2) * np.sqrt(tau2 + se ** 2)       # a new policy
both_ways = pi[0] <= row["smallest_effect"] and pi[1] >= -row["smallest_effect"]
print(f"k = {k}: effect {mu:.1f} [{ci[0]:.1f}, {ci[1]:.1f}], tau {np.sqrt(tau2):.1f}, PI [{pi[0]:.0f}, {pi[1]:.0f}]"
      f" -> {'depends on the policy' if both_ways else 'see the CI'}; library: {row['verdict']}")
print(f"the smallest p {k} policies can give (exact sign flip): {A.smallest_sign_flip_p(k):.3g}; "
      f"pairs needed for 80 % power: {row['policies_needed']} (alpha 0.05), {row['policies_needed_family']} (Holm's alpha / 15)")

# %% [markdown]
# ## Try this
#
# How much of the thesis's DTW is sideways motion? Seed 0's reach cell against the baseline with x, y
# and with y alone:

# %%
res, base = results["static_reach"], results["baseline"]
path = lambda r, cols: r["com"][0][r["valid"][0]][:, cols]  # noqa: E731
xy, y_only = M.dtw(path(res, slice(0, 2)), path(base, slice(0, 2))), M.dtw(path(res, slice(1, 2)), path(base, slice(1, 2)))
print(f"seed 0 DTW: x and y {xy.distance:.1f}, y alone {y_only.distance:.1f} ({y_only.distance / xy.distance:.0%})")

# %% [markdown]
# ## Check

# %%
assert abs(by_hand - library) < 1e-6                                          # by hand = library
shipped = (RESULTS_DIR.parent.parent / "figures" / "results.md").read_text()
for v in tables["verdicts"]:                                                   # prose = shipped table
    assert f"**{v['verdict']}**" in shipped, v["claim"]
assert f"{tables['summaries']['dtw']['static_reach']['median']:.4g}" in shipped
assert len(made) == 8 and all(p.stat().st_size > 1000 for p in made)
assert set(tables["summaries"]["gcsm"]) == set(S.SCENARIOS)
assert all(0.5 < np.nanmedian(a_) < 0.6 for a_ in share)                        # the right foot leans
assert abs(p_by_hand - p_library) <= 1e-9 + 1e-6 * p_library and n_pairs == n              # the test by hand = library
assert 0 < y_only.distance <= xy.distance
assert np.allclose([mu, *ci, *pi], [row["effect"], row["effect_low"], row["effect_high"], row["pi_low"], row["pi_high"]])
assert both_ways == (row["verdict"] == "depends on the policy")                  # random effects by hand = library
print("notebook 06 checks passed")
