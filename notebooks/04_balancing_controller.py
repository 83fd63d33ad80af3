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
# # 04 · The balancing controller
#
# Thesis §2.3–2.4 (Fig. balancing_logic): the walking policy drives legs and torso; a model-based
# controller moves the two SLs to keep the whole-body centre of mass (CoM) over the centre of support
# (CoS).
#
# * **Estimation** (`husls_lib.balance`): CoM from the body masses; each foot's vertical ground
#   reaction force (GRF) gives its contact state (above 5 % of body weight); its wrench gives a CoP;
#   the CoS is the stance foot's contact-area centre in single support and the force-weighted mean
#   of the CoPs in double support — averaged over the 5 physics steps of a control step.
# * **Control**: $q_{target} = q_{base} - K_p^{arm} d_{xy}$, $d_{xy} = CoM_{xy} - CoS_{xy}$, tracked by
#   the arm servos $\tau = K_p (q_{target} - q) - K_d \dot q$; $K_p^{arm} = g\,\mathrm{pinv}(J_{xy})$ from
#   the CoM Jacobian of the arm joints, $K_d$ critically damped.
#
# This notebook runs one dynamic-balancing trial with the shipped curriculum policy
# (`data/policies/curriculum`, made by `python -m husls_lib.train --variant sl ...`), shows what the
# estimator and the controller do in it, and tunes the gain $g$ with a small sweep whose objective
# is stated.

# %%
import husls_lib  # first: headless rendering on machines without a display
import matplotlib.pyplot as plt
import mediapy
import numpy as np

from husls_lib import balance as B
from husls_lib import constants as C
from husls_lib import metrics as M
from husls_lib import scenarios as S
from husls_lib.fast import fast_mode, pick
from husls_lib.robot import build_robot, format_table, render_frames
from husls_lib.train import POLICIES_DIR, load_policy

TRIAL_SECONDS = pick(full=10.0, fast=2.0)
SWEEP_GAINS = pick(full=S.SWEEP_GAINS, fast=(0.0, 0.05))
SWEEP_SEEDS = pick(full=(0, 1, 2), fast=(0,))
SWEEP_SECONDS = pick(full=5.0, fast=1.0)
VIDEO = pick(full=(480, 360), fast=(160, 120))
print("fast mode:", fast_mode())
policy = load_policy(POLICIES_DIR / "curriculum")

# %% [markdown]
# ## 1 · The controller's gains
#
# $K_p^{arm}$ (14 × 2, rad per m of CoM–CoS error) at the neutral base pose, and the servo gains.

# %%
robot = build_robot("sl", pose="neutral")
robot.set_sl_mass(25.0)
bal = B.make_balancer(robot, B.BalanceConfig())
rows = [{"joint": C.SL_ARM_JOINTS[j], "K_arm x (rad/m)": round(float(bal.K[j, 0]), 3),
         "K_arm y (rad/m)": round(float(bal.K[j, 1]), 3), "K_p": float(bal.kp[j]),
         "K_d": round(float(bal.kd[j]), 2)} for j in range(14)]
print(format_table(rows))

# %% [markdown]
# ## 2 · One dynamic-balancing trial

# %%
cfg = S.ScenarioConfig(duration=TRIAL_SECONDS, seeds=(0,))
trial = S.run_trial("dynamic", policy, 0, cfg)
v = trial["valid"]
t = trial["time"][v]
print(f"{v.sum()} control steps recorded, fell: {trial['fell']}")
fig, ax = plt.subplots(3, 1, figsize=(10, 7), sharex=True)
ax[0].plot(t, trial["com"][v, 1], label="CoM y"); ax[0].plot(t, trial["cos"][v, 1], label="CoS y")
ax[0].set(ylabel="m", title="lateral CoM and CoS"); ax[0].legend()
ax[1].plot(t, trial["grf_z"][v, 0] / 1e3, label="left"); ax[1].plot(t, trial["grf_z"][v, 1] / 1e3, label="right")
ds = trial["phase"][v] == B.DOUBLE
ax[1].fill_between(t, 0, 1, where=ds, transform=ax[1].get_xaxis_transform(), alpha=0.15, color="k",
                   label="double support")
ax[1].set(ylabel="vertical GRF (kN)"); ax[1].legend(fontsize=8)
q0 = trial["sl_q"][v][0]
for j in (1, 3, 8, 10):
    ax[2].plot(t, np.degrees(trial["sl_q"][v, j] - q0[j]), label=C.SL_ARM_JOINTS[j])
ax[2].set(xlabel="time (s)", ylabel="deg from start", title="arm response"); ax[2].legend(fontsize=8)
plt.tight_layout(); plt.show()

# %% [markdown]
# The CoS jumps from foot to foot at every contact switch; the CoM moves smoothly between them.
# $D(t) = \lVert CoM_{xy} - CoS_{xy} \rVert$ and its per-cycle minimum (GCSM, thesis Eq. gcsm):

# %%
d = M.com_cos_distance(trial["com"][v][:, :2], trial["cos"][v][:, :2])
ok = np.isfinite(d)
peaks = M.cycle_peaks(d[ok], C.CONTROL_DT)
print("cycles:", max(len(peaks) - 1, 0), "| GCSM (m):", np.round(M.gcsm(d[ok], peaks), 3))

# %% [markdown]
# ## 3 · Video

# %%
frames = render_frames(robot, trial["qpos"][v][::2], view="three_quarter", width=VIDEO[0], height=VIDEO[1])
mediapy.show_video(frames, fps=25)

# %% [markdown]
# ## 4 · Tuning the gain g
#
# A small sweep over $g$ on dynamic-balancing trials, same seeds for every gain; the objective is
# printed below (`husls_lib.scenarios.SWEEP_OBJECTIVE`). As in the thesis, start from low values:
# a policy trained with still arms is thrown by large arm swings. The default `BalanceConfig.gain`
# is the best gain of the shipped full-size sweep shown after this one.

# %%
sweep = S.gain_sweep(policy, SWEEP_GAINS, S.ScenarioConfig(duration=SWEEP_SECONDS, seeds=SWEEP_SEEDS))
print("objective:", sweep["objective"])
print(format_table([{k: (round(v, 4) if isinstance(v, float) else v) for k, v in r.items()} for r in sweep["rows"]]))
print("best gain:", sweep["best_gain"], "| default:", B.BalanceConfig().gain)

# %% [markdown]
# The full-size sweep shipped with the package (`data/results/gain_sweep.json`; the command
# that wrote it is printed with it):

# %%
import json

shipped = json.loads((S.RESULTS_DIR / S.SWEEP_FILE).read_text())
print(shipped["command"], "| policy:", shipped["policy"], "| git", shipped["git_revision"])
print(format_table([{k: (round(v, 4) if isinstance(v, float) else v) for k, v in r.items()} for r in shipped["rows"]]))
print("best gain:", shipped["best_gain"], "| default:", B.BalanceConfig().gain)

# %% [markdown]
# ## Check

# %%
assert v[0] and np.isfinite(trial["com"][v]).all() and np.isfinite(trial["sl_tau"][v]).all()
assert len(sweep["rows"]) == len(SWEEP_GAINS) and shipped["objective"] == S.SWEEP_OBJECTIVE
assert frames.ndim == 4 and frames.shape[0] >= 1
assert np.all(np.abs(trial["sl_q"][v] - trial["sl_q"][v][0]).max(0) < 0.5 + 0.2)  # offsets capped (+ tracking)
print("notebook 04 checks passed")
