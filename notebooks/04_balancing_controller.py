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
#   the arm servos $\tau = K_p (q_{target} - q) - K_d \dot q$.
#
# This notebook derives the gain matrix, writes the control-fusion loop out for one trial (and
# checks it against the library's `run_trial`), measures **how much the arms can actually move the
# CoM** (the balancer's authority), and shows the variant × gain sweep behind the default gain.
# Policy: the shipped curriculum policy (`data/policies/curriculum`, see its `run.json` for the
# command that trained it).
#
# ![the shipped dynamic-balancing SL joint angles](../figures/sl_joint_angles.png)
#
# *Run time on a 2-core laptop-class CPU: 35 s at full size (`HUSLS_FAST=0`), less in fast mode (bench/README.md).*

# %%
import husls_lib  # first: headless rendering on machines without a display
import json

import matplotlib.pyplot as plt
import mediapy
import mujoco
import numpy as np

from husls_lib import balance as B
from husls_lib import constants as C
from husls_lib import metrics as M
from husls_lib import replay as RL
from husls_lib import scenarios as S
from husls_lib import study as ST
from husls_lib import recording as RC
from husls_lib.native import imitation_site_ids, readings
from husls_lib.fast import fast_mode, pick
from husls_lib.paths import POLICIES_DIR, RESULTS_DIR
from husls_lib.robot import format_table, render_frames
from husls_lib.policy_files import load_policy

TRIAL_SECONDS = pick(full=10.0, fast=2.0)
SWEEP_GAINS = pick(full=(0.05, 0.2), fast=(0.05,))
SWEEP_SEEDS = pick(full=(100, 101, 102), fast=(100,))
SWEEP_SECONDS = pick(full=5.0, fast=1.0)
VIDEO = pick(full=(480, 360), fast=(160, 120))
print("fast mode:", fast_mode())
policy = load_policy(POLICIES_DIR / "curriculum")

# %% [markdown]
# ## 1 · The gain matrix, derived
#
# The arms should shift the whole-body CoM by $-g\,d_{xy}$. To first order a change $\delta q$ of the
# 14 arm joints moves the CoM by $J_{xy}\,\delta q$, with $J_{xy}$ (2 × 14) the CoM Jacobian of the arm
# joints at the base pose. The smallest joint motion that asks for $-g\,d$ is
# $\delta q = -g\,J_{xy}^{+} d$, so $K_p^{arm} = g\,J_{xy}^{+}$. MuJoCo gives $J$ directly
# (`mj_jacSubtreeCom` of the world body); the servo damping is chosen critically damped,
# $K_d = 2\zeta\sqrt{K_p M_{ii}}$, from the joint-space inertia:

# %%
cfg = S.ScenarioConfig(duration=TRIAL_SECONDS, seeds=(0,))
built = S.setup("neutral_balanced", cfg)        # a Cell: task, robot (25 kg), pose, balancer, controller
task, robot, pose, bal = built.task, built.robot, built.pose, built.balancer
model, idx = robot.model, robot.idx
g = cfg.balance.gain

data = mujoco.MjData(model)
data.qpos[:] = robot.stand_qpos(pose)
mujoco.mj_forward(model, data)
jac = np.zeros((3, model.nv))
mujoco.mj_jacSubtreeCom(model, data, jac, 0)    # body 0: the CoM of the whole model
J_xy = jac[:2, idx.qvel_arm]                    # (2, 14) m/rad
K = g * np.linalg.pinv(J_xy)                    # (14, 2) rad/m
M_full = np.zeros((model.nv, model.nv))
mujoco.mj_fullM(model, data, M_full)
kd = 2.0 * cfg.balance.damping_ratio * np.sqrt(bal.kp * np.diag(M_full)[idx.qvel_arm])

print("largest |K| entries (rad per m of error):", np.round(np.abs(K).max(0), 2), "for (x, y)")
print("library agrees:", np.allclose(K, bal.K), np.allclose(kd, bal.kd))
rows = [{"joint": C.SL_ARM_JOINTS[j], "K x (rad/m)": round(float(K[j, 0]), 3), "K y (rad/m)": round(float(K[j, 1]), 3),
         "K_p": float(bal.kp[j]), "K_d": round(float(kd[j]), 2)} for j in range(14)]
print(format_table(rows))

# %% [markdown]
# **Sign check.** A CoM ahead of and left of the support ($d = (+5, +2)$ cm) must ask the arms for a
# shift back and right:

# %%
d_test = np.array([0.05, 0.02])
asked = B.requested_shift(bal, bal.targets(d_test))
print("requested CoM shift (m):", np.round(asked, 4), "= -g d:", np.round(-g * d_test, 4))

# %% [markdown]
# ## 2 · The control-fusion loop, written out
#
# Each 20 ms: the policy sees the native-MuJoCo observation and sets the legs' targets (reference plus
# residual); the balancer overrides the arm targets from the last error; physics runs 5 substeps with
# the estimator at each; the new error is masked / filtered by the balancer's settings. This is
# `husls_lib.scenarios.run_trial` without the bookkeeping:

# %%
data, k0 = S.trial_start(robot, task, seed=0, pose=pose)
bw, ids = B.body_weight(model), imitation_site_ids(model)
last_action, d_cmd, prev_com, coms = np.zeros(task.action_size), np.zeros(2), None, []
for i in range(int(round(TRIAL_SECONDS / C.CONTROL_DT))):
    k = k0 + i
    obs = task.observe(readings(model, data, ids), k, last_action, cfg.mass_of(S.get_scenario("neutral_balanced")), np)
    action = np.asarray(policy(obs), dtype=float)
    data.ctrl[idx.ctrl_policy] = task.reference.frame(k + 1)["qpos"][7:] + task.action_scale * action  # legs: policy
    data.ctrl[idx.ctrl_arm] = bal.targets(d_cmd)                                                      # arms: balancer
    est = S.step_and_estimate(robot, data, bw, cfg.balance)                   # 5 physics substeps + estimator
    com_vel = np.zeros(3) if prev_com is None else (est.com - prev_com) / C.CONTROL_DT
    prev_com = est.com
    d_cmd = B.command_error(cfg.balance, B.balance_error(est.com, com_vel, est.cos), d_cmd, C.CONTROL_DT)
    last_action = action
    coms.append(est.com)
    if task.fallen({"qpos": data.qpos}, task.reference.frame(k + 1), np) > 0:
        break
coms = np.array(coms)

trial = S.run_trial("neutral_balanced", policy, 0, cfg, built=built)
v = trial["valid"]
print(f"{len(coms)} steps written out, {v.sum()} from run_trial; same CoM path:",
      np.allclose(coms[: v.sum()], trial["com"][v], atol=1e-9))

# %%
t = trial["time"][v]
fig, ax = plt.subplots(3, 1, figsize=(10, 7), sharex=True)
ax[0].plot(t, trial["com"][v, 1], label="CoM y"); ax[0].plot(t, trial["cos"][v, 1], label="CoS y")
ax[0].set(ylabel="m", title="lateral CoM and CoS (the CoS jumps at every contact switch)"); ax[0].legend()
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
# ## 3 · How much can the arms move the CoM? (the balancer's authority)
#
# Requested shift $J_{xy}(q_{target} - q_{base})$ against the shift the arms actually make (the CoM
# minus the CoM with the arms put back at $q_{base}$, exact kinematics), and the largest shift the arms
# can reach per direction within the ±0.5 rad offset cap. Then $d$ split into its sagittal and lateral
# parts per contact phase: in single support most of $d$ is the normal sideways offset of the stance
# foot, which the thesis's law answers by swinging the arms sideways at every step.

# %%
req = B.requested_shift(bal, trial["sl_target"][v])
real = B.realised_shift(model, trial["qpos"][v], idx.qpos_arm, bal.q_base)
reach = B.reachable_shift(robot, pose, bal.max_offset)
D = M.com_cos_distance(trial["com"][v][:, :2], trial["cos"][v][:, :2])
print(f"requested |shift| mean {np.nanmean(np.linalg.norm(req, axis=1)) * 1e3:.1f} mm, realised mean "
      f"{np.nanmean(np.linalg.norm(real, axis=1)) * 1e3:.1f} mm (max {np.nanmax(np.linalg.norm(real, axis=1)) * 1e3:.1f}); "
      f"CoM-CoS distance D mean {np.nanmean(D) * 1e3:.0f} mm")
print("reachable CoM shift at 25 kg (mm):", {k: round(v_ * 1e3, 1) for k, v_ in reach.items()})
print(format_table([{"phase": ph, **{k: (round(x, 3) if isinstance(x, float) else x) for k, x in r.items()}}
                    for ph, r in B.d_by_phase({k: trial[k][None] for k in ("d_xy", "phase", "valid")}).items()]))
fig, ax = plt.subplots(1, 2, figsize=(11, 3.2), sharey=True)
for a, axis in zip(ax, "xy"):
    j = "xy".index(axis)
    a.plot(t, req[:, j] * 1e3, label="requested"); a.plot(t, real[:, j] * 1e3, label="realised")
    a.set(xlabel="time (s)", title=f"CoM shift by the arms, {axis}", ylabel="mm"); a.legend(fontsize=8)
plt.tight_layout(); plt.show()

# %% [markdown]
# ## 4 · Video, and the same cell as a replay you can turn round
#
# The replay (`husls_lib.replay`, offline HTML: drag to orbit, scrub the timeline, 0.5–4× speed) draws
# the CoM (red), the centre of support (blue), the support polygon (green), the foot GRF (orange) and
# the balancer's arm targets as purple stick arms: watch them lead the arms at each step.

# %%
frames = render_frames(robot, trial["qpos"][v][::2], view="three_quarter", width=VIDEO[0], height=VIDEO[1])
mediapy.show_video(frames, fps=25)
RL.show(S.run_scenario("neutral_balanced", policy, cfg, progress=False))

# %% [markdown]
# ## 5 · Choosing the balancer: variant × gain, objective stated first
#
# `husls_lib.scenarios.gain_sweep` runs the balancer-off control and every variant × gain on the
# tuning seeds (100…, disjoint from the study's seeds 0…29), rejects any setting with a fall, and keeps
# the best only if a paired test says it beats the balancer off. Below a small sweep; then the shipped
# full-size one (`data/study/gain_sweep.json`, its command printed with it).

# %%
sweep = S.gain_sweep(policy, ["thesis", "lowpass_0.8s"], SWEEP_GAINS,
                     S.ScenarioConfig(duration=SWEEP_SECONDS, seeds=SWEEP_SEEDS), progress=False)
print("objective:", sweep["objective"])
table = lambda rows: format_table([{k: (round(x, 4) if isinstance(x, float) else x) for k, x in r.items()  # noqa: E731
                                    if k != "gcsm_per_trial"} for r in rows])
print(table(sweep["rows"]))
shipped = json.loads((RESULTS_DIR / S.SWEEP_FILE).read_text())
print("\nshipped:", shipped["command"], "| policy:", shipped["policy"], "| git", shipped["git_revision"])
print(table(shipped["rows"]))
print("best:", shipped["best"], "| BalanceConfig default gain:", B.BalanceConfig().gain)

# %% [markdown]
# The sweep's pick, tested on the study's seeds (independent of the tuning seeds it was picked on):
# the shipped confirmatory run `data/experiments/sagittal_g0.2_study_seeds` (its command printed)
# against the shipped balancer-off cell `data/study/neutral.npz`, by the same objective.

# %%
confirm = RC.load_results(RESULTS_DIR.parent / "experiments" / "sagittal_g0.2_study_seeds" / "neutral_balanced.npz")
off_row = ST.gcsm_row(RC.load_results(RESULTS_DIR / "neutral.npz"))
on_row = ST.gcsm_row(confirm, off_row["gcsm_per_trial"])
print(confirm["meta"]["command"])
print(f"median GCSM {on_row['median_gcsm_m']:.4f} m (sagittal, g = {confirm['meta']['balancer']['gain']:g}) vs "
      f"{off_row['median_gcsm_m']:.4f} m (off); paired Wilcoxon p = {on_row['p_vs_off']:.3g}; "
      f"falls {on_row['falls']}/{on_row['trials']}")

# %% [markdown]
# ## 6 · Where the arms have authority: momentum, and other controllers behind one interface
#
# Section 3 showed the thesis's law asks for millimetres of CoM shift. Arms are better used as
# *reaction masses*: their angular momentum about the CoM is $h = A_{xy}(q)\,\dot q$ with $A_{xy}$
# (2 × 14) the centroidal angular-momentum matrix of the arm joints. The momentum law
# (`balancers.MomentumLaw`) makes the arms' momentum follow the trunk's roll/pitch rate $\omega$,
# $h = k\,\omega$, through position targets on a washed-out tilt $\theta$:
#
# $$q = q_b + k\,A_{xy}^+\,\theta, \qquad \dot\theta = \omega - \theta/\tau_w,$$
#
# so $\frac{d}{dt}(I\omega + k\omega) = \tau_{ext}$: the trunk's effective inertia grows by $k$ and a
# push turns it less. Every controller (`thesis`, `momentum`, a slow CoM `trim`, `thesis+trim`, a
# mink `qp` with CoM and posture tasks under position and Gen3 speed limits) implements
# `reset()` / `targets(state)` and is one row of `balancers.CONTROLLERS`. First $A_{xy}$ by hand,
# then the **momentum budget**: what the two arms can hold at Gen3's top joint speeds (every joint
# at its limit, signs aligned). At the neutral pose, with the arms folded in, it is a few N m s:
# a small fraction of what a 60 N s push brings, so even as reaction masses the arms can only
# trim a push, not absorb it.

# %%
from husls_lib import balancers as BL

q_b = robot.stand_qpos()
q_b[idx.qpos_arm] = bal.q_base
data_b = mujoco.MjData(model)
data_b.qpos[:] = q_b
mujoco.mj_forward(model, data_b)
c = data_b.subtree_com[0]
A = np.zeros((3, model.nv))
jp, jr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
for b in range(1, model.nbody):                 # L = sum_b m_b (r_b - c) x v_b + I_b w_b
    mujoco.mj_jacBodyCom(model, data_b, jp, jr, b)
    R_b = data_b.ximat[b].reshape(3, 3)
    A += model.body_mass[b] * np.cross(data_b.xipos[b] - c, jp.T).T + R_b @ np.diag(model.body_inertia[b]) @ R_b.T @ jr
A_arm = A[:, idx.qvel_arm]
speed = np.tile(C.GEN3_SPEED_LIMITS, 2)         # rad/s
budget = np.abs(A_arm[:2]) @ speed              # N m s, every joint at top speed, signs aligned per axis
push_l = 60.0 * data_b.xpos[model.body(C.PELVIS_BODY).id][2]    # N m s: a 60 N s push at pelvis height
print(f"arm momentum budget at top speed, neutral pose: roll {budget[0]:.1f}, pitch {budget[1]:.1f} N m s; "
      f"a 60 N s lateral push at the pelvis brings {push_l:.0f} N m s about the feet")
ctl = {name: BL.make_controller(robot, cfg.balance, BL.ArmControlConfig(name), pose) for name in BL.CONTROLLERS}
print(format_table([{"controller": n, "law": BL.CONTROLLERS[n][1]} for n in ctl]))

# %% [markdown]
# Each controller in the balanced cell, one trial each (the same seed); the arm motion it makes and
# its hardware-limit report (requested torque / Gen3 limit, joint speed / Gen3 limit). The push
# protocol that compares them where they could matter is `python -m husls_lib.push --controllers off
# thesis momentum qp` (docs/results.md).

# %%
rows = []
for name in BL.CONTROLLERS:
    c_cfg = S.ScenarioConfig(duration=TRIAL_SECONDS, seeds=(0,), controller=BL.ArmControlConfig(name))
    tr = S.run_trial("neutral_balanced", policy, 0, c_cfg)
    vv = tr["valid"]
    rows.append({"controller": name, "fell": bool(tr["fell"]),
                 "max |q - q_b| (rad)": round(float(np.nanmax(np.abs(tr["sl_target"][vv] - bal.q_base))), 3),
                 "peak torque / limit": round(float(tr["torque_ratio_peak"][idx.ctrl_arm].max()), 2),
                 "peak speed / limit": round(float(tr["speed_ratio_peak"].max()), 2)})
print(format_table(rows))

# %% [markdown]
# **A push threshold, by bisection.** Where one impulse level separates the survivors from the falls,
# a logistic fit of survival against impulse has no maximum, so the shipped push study finds each
# seed's own threshold instead: a trial at the bracket's top (a survivor there is censored), one at
# its bottom, then halve the bracket until it is `tolerance` wide. Seeds pair across controllers, so
# the per-seed differences to the balancer off give a paired test and an equivalence test (±5 N s).
# Written out for one seed, next to the library's `analysis.seed_threshold`:

# %%
from husls_lib import analysis as A
from husls_lib import push as PU
from husls_lib import report as RE

search = A.ThresholdSearch(low=20.0, high=160.0, tolerance=pick(full=1.0, fast=20.0))
p_cfg = S.ScenarioConfig(duration=pick(full=6.0, fast=5.0), seeds=(0,), trial_scheme="distinct")
p_cell = S.setup("neutral", p_cfg)


def survives(impulse):
    return PU.run_push_trial("neutral", policy, 0, PU.PushConfig(impulse=impulse), p_cfg, built=p_cell)["survived"]


lo, hi, tried = search.low, search.high, []
for imp in (hi, lo):                                   # the bracket's ends (this seed survives 20, falls at 160)
    tried.append((imp, survives(imp)))
while hi - lo > search.tolerance:                      # halve it: keep the end that still brackets
    mid = (lo + hi) / 2
    ok = survives(mid)
    tried.append((mid, ok))
    lo, hi = (mid, hi) if ok else (lo, mid)
lib = A.seed_threshold(survives, search)
print("by hand:", [(round(i, 2), ok) for i, ok in tried], f"-> threshold in ({lo:g}, {hi:g}] N s")
print("library:", lib["low"], lib["high"])
shipped_push = {row: json.loads((RESULTS_DIR.parent / "experiments" / "push_thresholds_curriculum" /
                                 f"push_thresholds_{row}.json").read_text()) for row in PU.PUSH_PROTOCOL}
print(RE.threshold_markdown(shipped_push))             # the shipped study: 20 seeds x 4 controllers x 3 rows

# %% [markdown]
# **What a policy's envelope has to hold.** A momentum strategy swings the arms hard, so the walking
# policy must tolerate large, fast arm motion (the bar's `arm_corner`: every SL joint at ±0.5 rad).
# Inverse dynamics of that commanded motion, with no policy and the trunk held still
# (`evaluate.corner_demand`), says what it asks of the arms and what it does to the trunk at each
# speed band: at Gen3's own speeds (≤ 0.39 Hz) the loaded arms already need about their rated torque;
# at 1–2 Hz they need an order of magnitude more and shove the trunk with roughly the robot's weight.
# The measured survival per band is `data/experiments/envelope_seed0/corner_bands.json` (docs/results.md).

# %%
from husls_lib import evaluate as EV

BANDS = ((0.2, 0.39), (0.5, 1.0), (1.0, 2.0), (2.0, 3.0))  # Hz
demand = [EV.corner_demand(b, draws=pick(full=50, fast=4), duration=pick(full=5.0, fast=2.0), sl_mass=25.0)
          for b in BANDS]
weight = model.body_mass.sum() * 9.81  # N, the whole robot at 25 kg
fig, ax = plt.subplots(1, 2, figsize=(9, 3))
labels = [f"{lo:g}-{hi:g}" for lo, hi in BANDS]
ax[0].bar(labels, [d["torque_over_gen3"][1] for d in demand])
ax[0].axhline(1.0, color="k", lw=0.8)
ax[0].set(yscale="log", xlabel="arm sine band (Hz)", ylabel="peak torque / Gen3 limit")
ax[1].bar(labels, [d["trunk_force_n"][1] for d in demand])
ax[1].axhline(weight, color="k", lw=0.8, label="robot weight")
ax[1].set(xlabel="arm sine band (Hz)", ylabel="peak trunk force (N)")
ax[1].legend()
fig.tight_layout()
plt.show()
print(format_table([{"band (Hz)": l, "torque / Gen3 limit": round(d["torque_over_gen3"][1], 1),
                     "trunk force (N)": round(d["trunk_force_n"][1])} for l, d in zip(labels, demand)]))

# %% [markdown]
# ## Try this
#
# Four times the default gain (section 2's trial again): the requested shift grows 4×, the realised one
# less, as offsets approach the ±0.5 rad cap; then the sagittal error alone (`axes="x"`): the arms stop
# swinging sideways.

# %%
for label, bcfg in (("gain 4x", B.BalanceConfig(gain=4 * g)), ("sagittal only", B.BalanceConfig(axes="x"))):
    t_cfg = S.ScenarioConfig(duration=TRIAL_SECONDS, seeds=(0,), balance=bcfg)
    t_cell = S.setup("neutral_balanced", t_cfg)
    tr = S.run_trial("neutral_balanced", policy, 0, t_cfg, built=t_cell)
    rq = B.requested_shift(t_cell.balancer, tr["sl_target"][tr["valid"]])
    print(f"{label}: fell {bool(tr['fell'])}, requested shift rms x {np.sqrt(np.mean(rq[:, 0] ** 2)) * 1e3:.2f} mm, "
          f"y {np.sqrt(np.mean(rq[:, 1] ** 2)) * 1e3:.2f} mm")

# %% [markdown]
# ## Check

# %%
assert np.allclose(K, bal.K) and np.allclose(kd, bal.kd)                      # derivation = library
assert np.allclose(asked, -g * d_test, atol=1e-9) and asked[0] < 0 and asked[1] < 0  # the sign reduces d
assert np.allclose(coms[: v.sum()], trial["com"][v], atol=1e-9)                # loop = run_trial
assert v[0] and np.isfinite(trial["com"][v]).all() and np.isfinite(trial["sl_tau"][v]).all()
assert np.nanmax(np.linalg.norm(real, axis=1)) <= max(reach.values()) + 0.01  # within what is reachable
assert shipped["objective"] == S.SWEEP_OBJECTIVE and sweep["rows"][0]["variant"] == "off"
assert confirm["meta"]["seeds"] == list(range(30)) and on_row["trials"] == off_row["trials"] == 30
assert frames.ndim == 4 and frames.shape[0] >= 1
assert np.allclose(A_arm, BL.centroidal_arm_momentum_matrix(model, q_b, idx), atol=1e-9)  # by hand = library
assert np.allclose(ctl["thesis"].targets(BL.ArmState(0.0, d_test, c, np.zeros(3), B.DOUBLE, model, data_b)),
                   bal.targets(d_test))                                        # interface = the law
assert 1 < budget.min() < 60 and len(rows) == len(BL.CONTROLLERS)         # real, and far below a 60 N s push
assert all(np.isfinite(r["peak torque / limit"]) and r["peak speed / limit"] > 0 for r in rows)
assert [list(t) for t in tried] == lib["outcomes"] and (lo, hi) == (lib["low"], lib["high"])  # by hand = library
tq = [d["torque_over_gen3"][1] for d in demand]
assert tq == sorted(tq) and tq[2] > 5 * tq[0]                  # the corner's demand grows with speed
assert demand[0]["trunk_force_n"][1] < 0.1 * weight < demand[2]["trunk_force_n"][1]
print("notebook 04 checks passed")
