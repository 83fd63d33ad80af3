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
# # 07 · Loco-manipulation: the arms carry, touch, place and pick while the robot walks
#
# The thesis's stated goal is backpack arms that do work while the humanoid walks. Notebooks 04–06
# showed what the arms cannot do: balance the walker by more than millimetres. Here they do a task.
# The walker walks the reference as in the study. The arms either **carry** an object (0.5–2.9 kg,
# in the right gripper) on a smooth world path, or **touch** three world-fixed targets beside the
# path, each within 3 cm as the robot walks past, or **place** a held box on a table beside the
# path, or **pick** one from it. Four controllers sit behind the arm-controller
# interface:
#
# * `locked`: the arms held (no task; the reference);
# * `ik`: mink's differential IK, a frame task and a posture task;
# * `ik_com`: the same plus mink's CoM task at weight *w*;
# * `ik_thesis`: `ik` plus the thesis's balancer law.
#
# Every arm command goes through the hardware-feasibility filter (Gen3's joint speeds), with Gen3's
# torque limits on. The study measures the task error and the balance (falls, GCSM, GRF gait) on
# each of several trained walkers. The walker is the unit of replication.
#
# ![task error against balance](../data/experiments/manipulation_study/tradeoff.png)
#
# *Run time on a 2-core laptop-class CPU: about 90 s at full size (`HUSLS_FAST=0`), less in fast mode (bench/README.md).*

# %%
import husls_lib  # first: headless rendering on machines without a display
import json

import matplotlib.pyplot as plt
import mediapy
import mink
import mujoco
import numpy as np
from IPython.display import Markdown, display

from husls_lib import balancers as BL
from husls_lib import constants as C
from husls_lib import feasible as FE
from husls_lib import manipulation as MA
from husls_lib import manipulation_metrics as MM
from husls_lib import manipulation_study as MS
from husls_lib import metrics as M
from husls_lib import quat as Q
from husls_lib.fast import pick
from husls_lib.paths import DATA_DIR
from husls_lib.policy_files import load_any
from husls_lib.robot import render_frames

WALKER = DATA_DIR / "experiments" / "envelope_seed0"   # the envelope fine-tune (one seed; see docs/results.md)
SECONDS = pick(full=10.0, fast=2.0)
VIDEO = pick(full=(480, 360), fast=(160, 120))
policy = load_any(WALKER)

# %% [markdown]
# ## 1 · The IK step, written out
#
# One control step of `ik_com` at a standing state, with a fixed object goal 10 cm forward of where
# the object is. The QP finds the arm joint velocities *v*: the frame task pulls the object's pose to
# its goal; the posture task pulls the arms to the base pose; the CoM task holds the whole-body CoM
# where the base pose puts it, shifted by −g d. Every other joint is frozen. The limits are the joint
# ranges and Gen3's speeds. The servo command then adds the lag and gravity feed-forward,
# (K_d v + τ_bias) / K_p.

# %%
cfg = MA.ManipConfig(task="carry", controller="ik_com", com_weight=10.0, duration=SECONDS)
cell = MA.task_cell(0, cfg, 1.5)
robot, model = cell.robot, cell.robot.model
idx = robot.idx
data = mujoco.MjData(model)
mujoco.mj_resetDataKeyframe(model, data, model.key("stand").id)
mujoco.mj_forward(model, data)
body = model.body(MA.OBJECT_BODY).id
goal_pos = data.xpos[body] + np.array([0.10, 0.0, 0.0])
goal_rot = data.xmat[body].reshape(3, 3).copy()


class FixedGoal:  # a task plan whose one target never moves
    def reset(self, data): pass
    def targets(self, t, data): return [MA.Target(MA.OBJECT_BODY, "body", goal_pos, goal_rot)]


ctl = MA.TaskController(robot, FixedGoal(), ik=True, com_weight=10.0)
law, g, d = ctl.law, ctl.gain, np.array([0.01, -0.02])        # the thesis law's gains, an error d (m)

conf = mink.Configuration(model)
conf.update(data.qpos)                                          # the arms at the command (here: at rest)
frame = mink.FrameTask(MA.OBJECT_BODY, "body", position_cost=1.0, orientation_cost=0.3)
frame.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.from_matrix(goal_rot), goal_pos))
posture = mink.PostureTask(model, cost=0.03)
q_ref = robot.stand_qpos(); q_ref[idx.qpos_arm] = law.q_base
posture.set_target(q_ref)
com = mink.ComTask(cost=np.array([10.0, 10.0, 0.0]))
com.set_target(conf.data.subtree_com[0] - np.r_[g * d, 0.0])  # the base pose's CoM shifted by -g d
frozen = mink.DofFreezingTask(model, dof_indices=sorted(set(range(model.nv)) - set(idx.qvel_arm.tolist())))
speeds = dict(zip(robot.backpack.arm_joints, FE.joint_speeds(2).tolist()))
limits = [mink.ConfigurationLimit(model), mink.VelocityLimit(model, speeds)]
v = mink.solve_ik(conf, [posture, frame, com], C.CONTROL_DT, "daqp", damping=1e-3, limits=limits,
                  constraints=[frozen])[idx.qvel_arm]
kp, kd = model.actuator_gainprm[idx.ctrl_arm, 0], -model.actuator_biasprm[idx.ctrl_arm, 2]
by_hand = law.q_base + v * C.CONTROL_DT + (kd * v + data.qfrc_bias[idx.qvel_arm]) / kp

library = ctl.targets(BL.ArmState(0.0, d, data.subtree_com[0], np.zeros(3), 3, model, data))
print("largest joint speed asked / Gen3's:", np.max(np.abs(v) / FE.joint_speeds(2)).round(3))
print("by hand - library (rad):", np.abs(by_hand - library).max())

# %% [markdown]
# ## 2 · Carrying: locked arms against the IK
#
# The object's goal is the pelvis path through a lag-free low-pass filter, at the grasp's offset in
# the heading frame. With the arms locked, the object follows the trunk's bob, sway and lean. With
# the IK, the object follows its goal as closely as the arm allows. The IK's own error (its
# configuration's object against the goal) is the part the QP controls. Most of the rest is the
# command lagging the IK, because the feasibility filter limits its acceleration (below).

# %%
runs = {c: MA.run_task_trial(policy, 0, MA.ManipConfig(task="carry", controller=c, duration=SECONDS))
        for c in ("locked", "ik")}
mass = runs["ik"]["task"]["object_mass_kg"]
carry_robot = MA.task_cell(0, cfg, mass).robot
fig, ax = plt.subplots(1, 2, figsize=(11, 3.4))
for c, rec in runs.items():
    v_ = rec["valid"]
    pos = MM.frame_poses(carry_robot.model, rec["qpos"][v_], body=MA.OBJECT_BODY)[MA.OBJECT_BODY]
    t = np.arange(len(pos)) * C.CONTROL_DT
    ax[0].plot(t, pos[:, 2], label=f"object, {c}")
    ax[1].plot(t, 100 * np.linalg.norm(pos - rec["carry_target"], axis=1), label=c)
ax[0].plot(t, runs["ik"]["carry_target"][:, 2], "k--", label="goal")
ax[0].set(xlabel="time (s)", ylabel="height (m)", title=f"the carried object ({mass:.2f} kg)")
ax[1].set(xlabel="time (s)", ylabel="cm", title="distance from the goal")
for a in ax:
    a.legend(fontsize=8)
plt.tight_layout(); plt.show()
rows = {c: MM.trial_row(r, carry_robot, MA.ManipConfig(task="carry", controller=c), str(WALKER), 0) for c, r in runs.items()}
display(Markdown("| | " + " | ".join(rows) + " |\n|---|---|---|\n" + "\n".join(
    f"| {MS.SUMMARY_METRICS[k][0]} | " + " | ".join(f"{rows[c][k]:.3g}" for c in rows) + " |"
    for k in ("object_err_cm", "object_err_p95_cm", "tilt_p95_deg", "object_acc_rms", "commanded_cm", "gcsm_mm",
              "grf_error_deg", "speed_ratio_peak"))))

# %% [markdown]
# The IK brings the object closer to its goal, but its acceleration RMS stays where the locked arms
# leave it. The object's acceleration, split by frequency (`metrics.band_power`, after the first 0.5 s)
# shows why: nearly all of it is at 1–4 Hz, the gait's bob, and mostly vertical. To cancel it, the hand
# would have to move against the trunk at that rate. The IK is re-solved once per 20 ms control step
# from the measured trunk, and its servos follow with a lag, so it cancels none of it, even when the
# filter lets the command accelerate at 50 rad/s² (the third bar; see "Why a touch misses" below).
# Part of the lag is the servos' own: the holding arm's position servos (K_p 500 / 100 N m/rad) have
# their lowest modes inside the bob's band (`feasible.servo_modes`, the body held, at the carry's base
# pose). Stiffer servos are not the fix, though: they pass on more of the trunk's faster shake
# (docs/results.md, "Computed torque").

# %%
BANDS = (0.0, 1.0, 4.0, 8.0, 25.1)  # Hz; 25 Hz is the control rate's Nyquist frequency
fast_carry = MA.run_task_trial(policy, 0, MA.ManipConfig(task="carry", controller="ik", duration=SECONDS, arm_accel=50.0))
shake = {}
for c, rec in {**runs, "ik, 50 rad/s²": fast_carry}.items():
    pos = MM.frame_poses(carry_robot.model, rec["qpos"][rec["valid"]], body=MA.OBJECT_BODY)[MA.OBJECT_BODY]
    acc = M.acceleration(pos, C.CONTROL_DT)[25:]  # m/s^2, from 0.5 s on
    shake[c] = (M.band_power(acc, C.CONTROL_DT, BANDS), np.sqrt(np.mean(acc ** 2, axis=0)))
fig, ax = plt.subplots(figsize=(6, 2.8))
for k, (c, (share, _)) in enumerate(shake.items()):
    ax.bar(np.arange(len(share)) + 0.27 * k, share, width=0.27, label=c)
ax.set_xticks(np.arange(len(BANDS) - 1) + 0.27, [f"{a:g}–{b:g} Hz" for a, b in zip(BANDS[:-1], BANDS[1:])])
ax.set(ylabel="share of the power", title="the carried object's acceleration, by frequency")
ax.legend(fontsize=8); plt.show()
for c, (share, rms) in shake.items():
    print(f"{c}: {100 * share[1]:.0f} % of the power at 1-4 Hz; RMS per axis (x, y, z) {np.round(rms, 2)} m/s^2")

# %%
right = carry_robot.idx.qvel_arm[7:]  # the holding (right) arm's joints
for m_obj in (0.5, 2.9):  # the object mass range's ends
    r = MA.task_cell(0, cfg, m_obj).robot
    q = r.stand_qpos(MA.CELL)
    modes = FE.servo_modes(r.model, q, right, r.model.actuator_gainprm[r.idx.ctrl_arm[7:], 0])
    print(f"object {m_obj:g} kg: the holding arm's servo modes {np.round(modes[:3], 2)} Hz (lowest three)")

# %% [markdown]
# ## Learning the bob: repetitive control
#
# The bob repeats every gait cycle (0.8 s, the reference's 40 frames), so the target can learn it.
# `carry_repeat` keeps a correction u_j for each control step j of the cycle (heading frame). At step i
# it adds the object's error from its path, k Rᵀ (x_i − path_i), to the correction of the step d
# earlier (the command's lag to the object), keeps u's first H harmonics, and aims the IK at
# path_i − R u_(i mod n). Below it is written out by hand and fed the states of a recorded trial beside
# the library's `CarryPlan`; then carry and `carry_repeat` run at the study's settings (50 rad/s², the
# 0.06 s lead, the computed torque), and the object's acceleration RMS is shown cycle by cycle.
# docs/results.md "Learning the bob" has the full-size study.

# %%
k_, d_, H_, n_ = MA.REPEAT_GAIN, MA.REPEAT_DELAY, MA.REPEAT_HARMONICS, MA.load_default().n_frames
body = carry_robot.model.body(MA.OBJECT_BODY).id


def learned_targets(states):
    """By hand: the plain path (k = 0) and the learned correction on top of it, one target per state."""
    path, u, out = MA.CarryPlan(body), np.zeros((n_, 3)), []
    for i, data in enumerate(states):
        if i == 0:
            path.reset(data)
        [p] = path.targets(i * C.CONTROL_DT, data)
        R = Q.rot_z(path.state[2])
        u[(i - d_) % n_] += k_ * R.T @ (data.xpos[body] - p.pos)        # learn from this step's error
        u = np.fft.irfft(np.fft.rfft(u, axis=0)[:H_ + 1], n=n_, axis=0)  # keep the first H harmonics
        out.append(p.pos - R @ u[i % n_])                                # aim against the learned bob
    return np.array(out)


def recorded_states(rec):
    data = mujoco.MjData(carry_robot.model)
    for q, v in zip(rec["qpos"][rec["valid"]], rec["qvel"][rec["valid"]]):
        data.qpos[:], data.qvel[:] = q, v
        mujoco.mj_kinematics(carry_robot.model, data)
        yield data


plan = MA.CarryPlan(body, k_, n_)
lib_learned = []
for i, data in enumerate(recorded_states(runs["ik"])):
    if i == 0:
        plan.reset(data)
    lib_learned.append(plan.targets(i * C.CONTROL_DT, data)[0].pos)
own_learned = learned_targets(recorded_states(runs["ik"]))
print(f"by hand against the library: largest difference {np.abs(own_learned - np.array(lib_learned)).max():.1e} m")

study_cfg = dict(controller="ik", duration=SECONDS, arm_accel=50.0, lead=0.06, inertia=True)
learn = {t: MA.run_task_trial(policy, 0, MA.ManipConfig(task=t, **study_cfg)) for t in ("carry", "carry_repeat")}
learn["locked"] = runs["locked"]
fig, ax = plt.subplots(figsize=(6, 2.8))
cycle_rms = {}
for name, rec in learn.items():
    pos = MM.frame_poses(carry_robot.model, rec["qpos"][rec["valid"]], body=MA.OBJECT_BODY)[MA.OBJECT_BODY]
    acc = M.acceleration(pos, C.CONTROL_DT)
    cycles = len(acc) // n_
    cycle_rms[name] = np.sqrt(np.mean(np.sum(acc[:cycles * n_].reshape(cycles, n_, 3) ** 2, axis=2), axis=1))
    ax.plot(np.arange(1, cycles + 1), cycle_rms[name], "o-", label=name)
ax.set(xlabel="gait cycle", ylabel="m/s²", title="the carried object's acceleration RMS, cycle by cycle")
ax.legend(fontsize=8); plt.show()

# %%
rec = runs["ik"]
frames = render_frames(carry_robot, rec["qpos"][rec["valid"]][::2], view="three_quarter", width=VIDEO[0], height=VIDEO[1])
mediapy.show_video(frames, fps=25)

# %% [markdown]
# ## Where the 25 kg sits
#
# The thesis's SL mass puts the 5.8 kg above the bare hardware into the grippers, 2.9 kg each, and
# every walker trained that way. But a gripper that holds 2.9 kg has little torque left for a task.
# Gen3's joint 1 turns the whole arm about an axis that points sideways out of the backpack, so it
# carries the arm's weight. The study holds the same mass in the backpack frame instead
# (`ManipConfig.held_load`). Standing at the base pose, gravity alone asks this much of each joint's
# torque limit:

# %%
from husls_lib.robot import HELD_LOADS

ratio = {}
for held in HELD_LOADS:
    r = MA.task_cell(0, MA.ManipConfig(held_load=held), 0.0).robot
    d = mujoco.MjData(r.model)
    d.qpos[:] = r.stand_qpos(MA.CELL)
    mujoco.mj_forward(r.model, d)  # zero velocity: qfrc_bias is gravity alone
    ratio[held] = np.abs(d.qfrc_bias[r.idx.qvel_arm]) / r.model.actuator_forcerange[r.idx.ctrl_arm, 1]
fig, ax = plt.subplots(figsize=(8, 2.8))
for k, held in enumerate(HELD_LOADS):
    ax.bar(np.arange(7) + 0.4 * k, ratio[held][:7], 0.4, label=f"extra in the {held}")
ax.axhline(1.0, color="k", lw=1, ls="--")
ax.set(xticks=np.arange(7) + 0.2, xticklabels=[f"joint {j}" for j in range(1, 8)], ylabel="gravity / limit",
       title="left arm at the base pose, 25 kg of SL mass, standing still")
ax.legend(fontsize=8); plt.show()
print({h: np.round(v[:7], 2).tolist() for h, v in ratio.items()})

# %% [markdown]
# Walking's bob adds to this. In the shipped touch studies (`manipulation_study` and
# `manipulation_touch_grippers`, 4 walkers × 5 seeds), with `ik` the worst arm joint asked for more than its
# limit in 57 % of the control steps with the load in the grippers and in 13 % with it in the backpack.
# The hand's closest approach to its targets was 14.8 cm against 7.4 cm (medians, mean over walkers).

# %% [markdown]
# ## Why a touch misses: how fast the command may change its speed
#
# The feasibility filter keeps every arm command within Gen3's joint speeds. It also limits how fast
# the command's speed may change (`FE.ACCEL`, 6 rad/s²), a smoothing choice that keeps the servos from
# overshooting when a stream is ramped in. To meet a world-fixed point, the hand must also cancel the
# trunk's bob at 2–3 Hz, and that asks for more. Below is the same IK on the same seed, with the
# filter's acceleration at its default and at 50 rad/s² (`ManipConfig.arm_accel`). The torque limits
# bind in both, and the realised speed and acceleration are measured in both.

# %%
touch_cfg = MA.ManipConfig(task="touch", controller="locked", duration=SECONDS)
touch_robot = MA.task_cell(1, touch_cfg, 0.0).robot
locked_touch = MA.run_task_trial(policy, 1, touch_cfg)  # the path the targets are placed beside
touch_rows, command_acc = {}, {}
fig, ax = plt.subplots(figsize=(9, 3))
for a in (FE.ACCEL, 50.0):
    cfg_a = MA.ManipConfig(task="touch", controller="ik", duration=SECONDS, arm_accel=a)
    rec = MA.run_task_trial(policy, 1, cfg_a, locked=locked_touch)
    for k, (t, dist) in enumerate(MM.touch_distances(rec, touch_robot.model)):  # one segment per target's window
        ax.plot(t, 100 * dist, color="C0" if a == FE.ACCEL else "C1",
                label=f"filter acceleration {a:g} rad/s²" if k == 0 else None)
    touch_rows[a] = MM.trial_row(rec, touch_robot, cfg_a, str(WALKER), 1)
    command_acc[a] = np.abs(np.diff(rec["sl_target"][rec["valid"]], 2, axis=0)).max() / C.CONTROL_DT ** 2
ax.axhline(100 * touch_cfg.touch_radius, color="k", ls="--", lw=1, label="3 cm")
ax.set(xlabel="time (s)", ylabel="cm", title="hand to its target, while the target's window is open")
ax.legend(fontsize=8); plt.show()
display(Markdown("| filter acceleration (rad/s²) | " + " | ".join(f"{a:g}" for a in touch_rows) + " |\n|---|---|---|\n"
                 + "\n".join(f"| {MS.SUMMARY_METRICS[k][0]} | " + " | ".join(f"{r[k]:.3g}" for r in touch_rows.values())
                              + " |" for k in ("touched", "touch_cm", "commanded_cm", "speed_ratio_peak",
                                               "arm_acc_p95", "arm_saturated_share"))))

# %% [markdown]
# ## Waiting on the target's line
#
# At 50 rad/s² the IK still chases each target back through the reach box at about the walking speed
# (the target is world-fixed, the trunk walks past it), and the hand lags a goal that moves. A person
# pressing a button while walking past it holds the hand where the button will pass and lets the walk
# bring it. The task row `touch_intercept` (touch's draws, one change) does that: in the heading frame
# the hand holds the x offset the target was drawn at (its offset at its pass time, `meet_x`) and tracks
# the target's world y and z, so what is left to cancel is the trunk's sway and bob. Written out:

# %%
def intercept_goal(point, meet_x, data, torso):
    """(3,) m: the hand's world goal for one touch target, before the reach-box clamp."""
    R = Q.rot_z(Q.heading(data.qpos))
    rel = R.T @ (point - data.site_xpos[torso])  # the target in the heading frame
    rel[0] = min(rel[0], meet_x)                  # wait at its pass offset until it has come to the hand
    return data.site_xpos[torso] + R @ rel


intercept_cfg = MA.ManipConfig(task="touch_intercept", controller="ik", duration=SECONDS, arm_accel=50.0)
chase_rec = rec  # the loop's last trial above: touch at 50 rad/s²
rec_i = MA.run_task_trial(policy, 1, intercept_cfg, locked=locked_touch)
touch_rows["intercept"] = MM.trial_row(rec_i, touch_robot, intercept_cfg, str(WALKER), 1)
fig, ax = plt.subplots(figsize=(9, 3))
for name, r in (("chase (touch)", chase_rec), ("wait on the line (touch_intercept)", rec_i)):
    for k, (t, dist) in enumerate(MM.touch_distances(r, touch_robot.model)):
        ax.plot(t, 100 * dist, color="C1" if r is chase_rec else "C2", label=name if k == 0 else None)
ax.axhline(100 * touch_cfg.touch_radius, color="k", ls="--", lw=1, label="3 cm")
ax.set(xlabel="time (s)", ylabel="cm", title="hand to its target, filter acceleration 50 rad/s²")
ax.legend(fontsize=8); plt.show()
display(Markdown("| | chase | wait on the line |\n|---|---|---|\n" + "\n".join(
    f"| {MS.SUMMARY_METRICS[k][0]} | {touch_rows[50.0][k]:.3g} | {touch_rows['intercept'][k]:.3g} |"
    for k in ("touched", "touch_cm", "commanded_cm", "speed_ratio_peak", "gcsm_mm"))))

# the library's plan gives the goal written out above (check below)
intercept_plan = MA.TASKS["touch_intercept"].plan(MA.task_rng(1, "touch_intercept"), locked_touch, SECONDS,
                                                  touch_robot.model)
probe = mujoco.MjData(touch_robot.model)
t_probe = intercept_plan.times[-1] - 0.3  # inside the last target's window, before its pass time
probe.qpos[:] = rec_i["qpos"][int(round(t_probe / C.CONTROL_DT))]
mujoco.mj_kinematics(touch_robot.model, probe)
lib_goal = intercept_plan.targets(t_probe, probe)[-1]  # the last target's (windows may overlap)
own_goal = MA.in_reach(probe, intercept_goal(intercept_plan.points[-1], intercept_plan.meet_x[-1], probe,
                                             intercept_plan.torso), intercept_plan.arms[-1], intercept_plan.torso)

# %% [markdown]
# Over four walkers and five seeds each (`data/experiments/manipulation_touch_intercept`, docs/results.md
# "Waiting on the target's line"), `ik` touches 37 of 60 targets waiting on their lines against 31
# chasing them, still short of the 95 % goal: most misses are by less than 4 cm, the trunk's sway and bob.

# %% [markdown]
# Both studies at 50 rad/s² are shipped beside the ones at the default:
# `data/experiments/manipulation_study_accel50` (touch, carry) and `manipulation_place_pick_accel50`.
# docs/results.md, "The command's acceleration", compares them.

# %% [markdown]
# ## 3 · Placing and picking at a table beside the path
#
# The props model adds a table top and a free box (`husls_lib.props`). The box's spot is drawn
# beside the seed's arms-locked path, like a touch target. The grasp is a weld, because this model's
# 2F-85 has no finger joints: place lets go when the box's centre is within 3 cm of its spot (or at
# t_p + 0.3 s, "late"), and pick takes the box when the hand comes within 3 cm of it. The hand comes
# down onto the spot along a 45-degree cone: no lower than its sideways distance from it, so that the
# held box does not land on the table short of its spot and get dragged (`place_upright`, a task row of
# its own, also turns the box upright). The plots show the distance the trigger watches: for place,
# the box from its spot; for pick, the hand from the box.

# %%
from husls_lib import props as PR

fig, ax = plt.subplots(1, 2, figsize=(11, 3.2))
table = {}
for a, task in zip(ax, ("place", "pick")):
    cfg_t = MA.ManipConfig(task=task, controller="ik", duration=SECONDS)
    rec = MA.run_task_trial(policy, 0, cfg_t)
    info = rec["task"]
    table_robot = MA.task_cell(0, cfg_t, info["object_mass_kg"]).robot
    q = rec["qpos"][rec["valid"]]
    box = MM.frame_poses(table_robot.model, q, body=C.PROP_BOX_BODY)[C.PROP_BOX_BODY]
    hand = MM.frame_poses(table_robot.model, q, body=C.PROP_GRASP_BODY)[C.PROP_GRASP_BODY]
    gap = np.linalg.norm((hand - box) if task == "pick" else (box - info["point"]), axis=1)
    t = np.arange(len(q)) * C.CONTROL_DT
    a.plot(t, 100 * gap)
    a.axhline(100 * MA.GRASP_RADIUS, color="k", ls="--", lw=1, label="trigger (3 cm)")
    a.axvspan(info["time"] + MA.APPROACH[1], info["time"] + MA.LATEST, color="C1", alpha=0.2, label="window")
    a.set(xlabel="time (s)", ylabel="cm", title=f"{task}: {'hand to box' if task == 'pick' else 'box to its spot'}")
    a.legend(fontsize=8)
    table[task] = (rec, MM.trial_row(rec, table_robot, cfg_t, str(WALKER), 0))
plt.tight_layout(); plt.show()
for task, (rec, row) in table.items():
    keys = ("placed", "place_err_cm", "late") if task == "place" else ("picked", "pick_cm")
    print(task, {k: round(row[k], 3) for k in keys}, "grasp at", rec["task"]["grasp_s"], "s, let go at",
          rec["task"]["release_s"], "s")

# %% [markdown]
# ## Why a place falls: the hand is on the table, its command above it
#
# In the place study at 50 rad/s² (`data/experiments/manipulation_place_pick_accel50`), the trials that
# fell are nearly all late ones, and in them the holding hand touched the table top for longer (the row's
# `hand_table_s`; the counts from the shipped rows are printed first). One of them is rerun here: the
# envelope walker, seed 3, `ik`. The plot gives
# the table top's distance from the hand's collision geoms (`props.hand_gaps`) twice: for the arm as it
# is, and for the arm posed at its servos' targets (what the arm is told, sag compensation included).

# %%
import dataclasses

placed_rows = [r for r in json.loads((DATA_DIR / "experiments" / "manipulation_place_pick_accel50" / "trials.json")
                                    .read_text())["rows"] if r["task"] == "place" and r["controller"] != "locked"]
fell_rows = [r for r in placed_rows if r["fell"]]
on_table = {k: np.median([r["hand_table_s"] for r in placed_rows if r["fell"] == k]) for k in (True, False)}
print(f"{len(fell_rows)} of {len(placed_rows)} task-controller place trials fell; {sum(r['late'] for r in fell_rows):.0f} "
      f"of them let go late; the hand on the table, median: {on_table[True]:.2f} s in those that fell, "
      f"{on_table[False]:.2f} s in the others")

fall_cfg = MA.ManipConfig(task="place", controller="ik", duration=pick(full=10.0, fast=7.0), arm_accel=50.0)
fall_policy = load_any(DATA_DIR / "policies" / "envelope")
fall_locked = MA.run_task_trial(fall_policy, 3, dataclasses.replace(fall_cfg, controller="locked"))  # as the study
fall = MA.run_task_trial(fall_policy, 3, fall_cfg, locked=fall_locked)
fall_robot = MA.task_cell(3, fall_cfg, fall["task"]["object_mass_kg"]).robot
fall_row = MM.trial_row(fall, fall_robot, fall_cfg, "data/policies/envelope", 3)
PR.set_table_under(fall_robot.model, np.array(fall["task"]["point"]), fall["task"]["psi"])  # this trial's table
real = fall["qpos"][fall["valid"]]
told = real.copy()
told[:, fall_robot.idx.qpos_arm] = fall["sl_target"][fall["valid"]]
gap_real, gap_told = PR.hand_gaps(fall_robot.model, real), PR.hand_gaps(fall_robot.model, told)
t = np.arange(len(real)) * C.CONTROL_DT
fig, ax = plt.subplots(figsize=(9, 3))
ax.plot(t, 100 * gap_real, label="the hand as it is")
ax.plot(t, 100 * gap_told, label="the hand at its servos' targets")
ax.axvline(fall["task"]["release_s"], color="k", ls="--", lw=1, label="let go (late)")
if fall["fell"]:
    ax.axvline(fall["fall_step"] * C.CONTROL_DT, color="C3", lw=1, label="fell")
ax.set(xlabel="time (s)", ylabel="cm", ylim=(-2, 30), title="the table top's distance from the holding hand")
ax.legend(fontsize=8); plt.show()
on = gap_real <= 1e-3
print({k: fall_row[k] for k in ("fell", "late", "hand_table_s", "arm_saturated_share")},
      f"the servos' targets meanwhile {100 * np.median(gap_told[on]):.1f} cm above the table (median)")

# %% [markdown]
# The hand sits on the table, pinned under or against its edge for more than a second, while its command stays
# centimetres above it. The arm asks for more than its torque limits in over half of the steps, so the
# hand hangs below its command. Keeping the *command* clear of the table does not help: in a quick look,
# a mink `CollisionAvoidanceLimit` of 3 cm between the hand and the table top left this trial's contact
# and fall unchanged. The table holds the hand, and the walker is pulled by it.

# %% [markdown]
# ## 4 · The study: task error against balance, the walker as the unit
#
# The shipped study is `data/experiments/manipulation_study`, made by the command it records (printed
# below). It ran 5 seeds × 10 s per walker, controller and task. In the figure, each colour is a
# walker and each marker a controller; the `ik_com` weights are joined by a line. The tables give
# each number as the mean over walkers, with their range. Each difference from `locked` treats the
# walker as the unit.

# %%
study = json.loads((DATA_DIR / "experiments" / "manipulation_study" / "trials.json").read_text())
print(study["meta"]["command"])
fig = MS.tradeoff_figure(study["rows"]); plt.show()
display(Markdown(MS.format_summary(study["summary"])))

# %% [markdown]
# Place, place upright and pick have their own shipped study, `data/experiments/manipulation_place_pick`
# (the command it records is printed below; the envelope walker and three curriculum seeds, 5 seeds each).

# %%
table_study = json.loads((DATA_DIR / "experiments" / "manipulation_place_pick" / "trials.json").read_text())
print(table_study["meta"]["command"])
fig = MS.tradeoff_figure(table_study["rows"]); plt.show()
display(Markdown(MS.format_summary(table_study["summary"])))

# %% [markdown]
# ## Try this
#
# Raise the CoM task's weight and watch the object error and the GCSM of one trial move. Then try a
# touch trial: the hand waits at the edge of its reach box until the target comes into reach. Last, let
# the IK aim for the body 0.06 s ahead (`lead`, docs/results.md "Leading the body"), then also give
# the servos the torque of the commanded acceleration (`inertia`, "Computed torque" there), and compare
# the object's acceleration RMS with the carry rows above.

# %%
for w in (1.0, 100.0):
    r = MA.run_task_trial(policy, 0, MA.ManipConfig(task="carry", controller="ik_com", com_weight=w, duration=SECONDS))
    row = MM.trial_row(r, carry_robot, MA.ManipConfig(task="carry", controller="ik_com", com_weight=w), str(WALKER), 0)
    print(f"w = {w:g}: object error {row['object_err_cm']:.1f} cm, GCSM {row['gcsm_mm']:.1f} mm, fell {row['fell']}")
touch = MA.run_task_trial(policy, 1, MA.ManipConfig(task="touch", controller="ik", duration=SECONDS))
print("touch targets (world, m):", np.round(touch["task"]["points"], 2).tolist(), "arms", touch["task"]["arms"])
lead_cfg = MA.ManipConfig(task="carry", controller="ik", duration=SECONDS, lead=0.06)
lead_row = MM.trial_row(MA.run_task_trial(policy, 0, lead_cfg), carry_robot, lead_cfg, str(WALKER), 0)
print(f"lead 0.06 s: object acceleration RMS {lead_row['object_acc_rms']:.2f} m/s^2 "
      f"(no lead {rows['ik']['object_acc_rms']:.2f}, locked {rows['locked']['object_acc_rms']:.2f})")
fed_cfg = MA.ManipConfig(task="carry", controller="ik", duration=SECONDS, lead=0.06, inertia=True)
fed_row = MM.trial_row(MA.run_task_trial(policy, 0, fed_cfg), carry_robot, fed_cfg, str(WALKER), 0)
print(f"lead 0.06 s + inertia: object acceleration RMS {fed_row['object_acc_rms']:.2f} m/s^2")

# %% [markdown]
# ## Check

# %%
assert np.allclose(by_hand, library, atol=1e-9)                                # by hand = library
assert np.allclose(own_learned, lib_learned, rtol=0, atol=1e-12)               # the learned targets, by hand = library
assert cycle_rms["carry_repeat"][-1] < cycle_rms["locked"][-1]                 # learning the bob steadies the object
assert np.all(np.abs(v) <= FE.joint_speeds(2) * (1 + 1e-6))                    # within Gen3's speeds
assert rows["ik"]["commanded_cm"] < 3.0 and rows["ik"]["object_err_cm"] < rows["locked"]["object_err_cm"]
assert not rows["ik"]["fell"] and frames.ndim == 4
for share, rms in shake.values():  # the bob holds the largest share, and most of it is vertical
    assert share[1] == share.max() and rms[2] == rms.max()
assert 1.0 < modes[0] < 4.0                                                    # the servos' lowest mode in the bob's band
assert {r["controller"] for r in study["rows"]} == set(MA.CONTROLLERS) and len(study["summary"]) > 0
assert len({r["policy"] for r in study["rows"]}) >= 3                           # several walkers
assert {r["task"] for r in table_study["rows"]} == {"place", "place_upright", "pick"}
assert len({r["policy"] for r in table_study["rows"]}) >= 3
assert ratio["grippers"][0] > 0.75 > 0.55 > ratio["backpack"][0]                 # the load saturates joint 1
for held in HELD_LOADS:                                                           # by hand = library
    r = MA.task_cell(0, MA.ManipConfig(held_load=held), 0.0).robot
    assert np.allclose(ratio[held], FE.gravity_ratio(r, r.stand_qpos(MA.CELL)), rtol=1e-12, atol=0)
place_rec, place_row = table["place"]
assert place_rec["task"]["release_s"] is not None and place_row["placed"] in (0.0, 1.0)  # it let go
assert np.isfinite(table["pick"][1]["pick_cm"]) and 0.5 <= place_rec["task"]["object_mass_kg"] <= 2.9
for a, acc in command_acc.items():  # the command never changes speed faster than the filter allows
    assert acc <= a * (1 + 1e-6) + 1e-9, (a, acc)
assert command_acc[50.0] > FE.ACCEL  # and the faster filter used what it was given
assert np.allclose(lib_goal.pos, own_goal, atol=1e-12)                        # the intercept rule as written
assert touch_rows["intercept"]["commanded_cm"] > 0 and 0 <= touch_rows["intercept"]["touched"] <= 1
assert fall_row["late"] and fall_row["hand_table_s"] >= 0.5                    # the hand was on the table
assert on_table[True] > on_table[False]                                        # and longer where they fell
assert np.median(gap_told[on]) > 0.02 and fall_row["arm_saturated_share"] > 0.5  # its command above it
if fall_cfg.duration == 10.0:  # full size: the study's own row, bit for bit
    shipped = next(r for r in placed_rows if (r["policy"], r["seed"], r["controller"]) == ("data/policies/envelope", 3, "ik"))
    assert all(fall_row[k] == v for k, v in shipped.items() if k != "policy"), "the rerun differs from the shipped row"
print("notebook 07 checks passed")
