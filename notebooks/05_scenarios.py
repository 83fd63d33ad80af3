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
# separate them — a 2 × 2 factorial, pose {reach, neutral} × balancer {off, on}; the first code cell
# prints it from `S.SCENARIO_TABLE` (the one place it is written, `husls_lib.scenario_table`).
#
# Every seed starts at the same reference phase in every cell, so trials pair across cells. Trials run
# on native MuJoCo with full robot–floor contacts and 50 solver iterations (faithful GRFs). The
# shipped results (`data/study/*.npz`, 30 seeds × 10 s, the trial count chosen by power) come from `python -m husls_lib.reproduce`,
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

from husls_lib import constants as C
from husls_lib import replay as RL
from husls_lib import scenarios as S
from husls_lib import recording as RC
from husls_lib.fast import fast_mode, pick
from husls_lib.paths import POLICIES_DIR, RUNS_DIR
from husls_lib.robot import format_table
from husls_lib.policy_files import load_policy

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
    RC.save_results(res, OUT / f"{name}.npz", policy=f"data/policies/{sc.policy}",
                   command=f"notebooks/05_scenarios.ipynb (seeds {len(SEEDS)}, {DURATION} s)")
    results[name] = RC.load_results(OUT / f"{name}.npz")
rows = [{"scenario": n, "trials": len(r["fell"]), "fell": int(r["fell"].sum()),
         "mean recorded s": round(float(r["valid"].sum(1).mean() * C.CONTROL_DT), 2)} for n, r in results.items()]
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
# The same seed-0 trial of the balanced cell, replayed where it happened (`husls_lib.replay`: drag
# to orbit, scrub the timeline; CoM red, centre of support blue, support polygon green, foot GRF
# orange, the balancer's arm targets purple). `python -m husls_lib.view --recording
# runs/notebook_05/neutral_balanced.npz --html replay.html` writes it as a file to open offline.

# %%
RL.show(results["neutral_balanced"])

# %% [markdown]
# ## The two headline metrics, written out
#
# **DTW** (thesis §3.2) aligns two CoM paths of different timing: with the local cost
# $c(i,j) = \lVert a_i - b_j \rVert$,
#
# $$D(i,j) = c(i,j) + \min\{D(i-1,j),\ D(i,j-1),\ D(i-1,j-1)\},\qquad D(0,0) = c(0,0),$$
#
# and the distance is $D(N-1, M-1)$, the summed cost along the best alignment. Seed 0's reach cell
# against the baseline, by hand, next to `metrics.dtw` (dtw-python):

# %%
from husls_lib import metrics as M

a = results["static_reach"]["com"][0][results["static_reach"]["valid"][0]]
b = results["baseline"]["com"][0][results["baseline"]["valid"][0]]
cost = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)      # (N, M) local costs
D = np.full((len(a) + 1, len(b) + 1), np.inf)
D[0, 0] = 0.0
for i in range(1, len(a) + 1):
    for j in range(1, len(b) + 1):
        D[i, j] = cost[i - 1, j - 1] + min(D[i - 1, j], D[i, j - 1], D[i - 1, j - 1])
dtw_by_hand = D[-1, -1]
print(f"DTW static_reach vs baseline, seed 0: by hand {dtw_by_hand:.4f}, library {M.dtw(a, b).distance:.4f}")

# %% [markdown]
# **GCSM** (thesis Eq. gcsm): the CoM–CoS distance $D(t) = \lVert \mathrm{CoM}_{xy} - \mathrm{CoS}_{xy} \rVert$
# peaks at every contact switch; the peaks split the trial into cycles, and each cycle's minimum,
# $\mathrm{GCSM}_i = \min_{t_{p,i} < t < t_{p,i+1}} D(t)$, says how far the robot re-stabilised. The
# peaks are found on a low-pass copy of $D$ (the CoS jumps between feet), the minima on $D$ itself:

# %%
from scipy import signal

bal_res = results["neutral_balanced"]
v = bal_res["valid"][0]
d_t = np.linalg.norm(bal_res["com"][0][v][:, :2] - bal_res["cos"][0][v][:, :2], axis=1)
d_t = d_t[np.isfinite(d_t)]                                          # flight: no CoS, no D
cc = M.CycleConfig()
b_lp, a_lp = signal.butter(4, cc.cutoff_hz / (0.5 / C.CONTROL_DT))
peaks, _ = signal.find_peaks(signal.filtfilt(b_lp, a_lp, d_t), distance=int(round(cc.min_period / C.CONTROL_DT)),
                             prominence=cc.prominence)
gcsm_by_hand = np.array([d_t[p + 1:q].min() for p, q in zip(peaks[:-1], peaks[1:]) if q - p > 1])
print(f"{len(peaks)} peaks, GCSM per cycle (mm):", np.round(gcsm_by_hand * 1e3, 1))
print("library:", np.round(M.trial_gcsm(bal_res, 0, C.CONTROL_DT) * 1e3, 1))

# %% [markdown]
# ## Try this
#
# The payload at the curriculum's top mass, 30 kg instead of 25 kg, in the reach cell (the reach pose
# moves the CoM forward, so it is the first to suffer): falls and the median GCSM per trial.

# %%
heavy = S.ScenarioConfig(duration=DURATION, seeds=SEEDS, sl_mass=30.0)
res30 = S.run_scenario("static_reach", policies["curriculum"], heavy, progress=False)
print(f"static_reach at 30 kg: {int(res30['fell'].sum())}/{len(res30['fell'])} fell; median GCSM per trial "
      f"{np.round(M.scenario_gcsm_per_trial(res30, C.CONTROL_DT) * 1e3, 1)} mm vs 25 kg "
      f"{np.round(M.scenario_gcsm_per_trial(results['static_reach'], C.CONTROL_DT) * 1e3, 1)} mm")

# %% [markdown]
# ## Check

# %%
for name, res in results.items():
    assert set(RC.FIELDS) <= set(res) and res["com"].shape[0] == len(SEEDS) == len(res["fell"])
    assert np.isfinite(res["com"][res["valid"]]).all()
    assert (res["fell"] == (res["fall_step"] >= 0)).all()
    assert (res["meta"]["balancer"] is not None) == S.SCENARIO_TABLE[name].balancer
    assert not res["fell"].any(), (name, res["fall_step"])  # the shipped policies walk every cell (none of 30 fell at full size)
starts = {name: tuple(res["start_frame"]) for name, res in results.items()}
assert len(set(starts.values())) == 1, starts  # same initial phase per seed in every cell
for name, r in one.items():                    # run_scenario's first trial is run_trial's
    np.testing.assert_allclose(results[name]["com"][0][r["valid"]], r["com"][r["valid"]], atol=1e-9)
assert abs(dtw_by_hand - M.dtw(a, b).distance) < 1e-6 * dtw_by_hand        # DTW by hand = library
np.testing.assert_allclose(gcsm_by_hand, M.trial_gcsm(bal_res, 0, C.CONTROL_DT))           # GCSM by hand = library
assert res30["meta"]["sl_mass_kg"] == 30.0
print("notebook 05 checks passed")
