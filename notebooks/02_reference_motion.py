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
# # 02 · The walking reference motion
#
# The thesis imitates a LAFAN1 walking clip retargeted to H1 (§2.2.2). Those clips cannot be
# downloaded here and their licence (CC BY-NC-ND) forbids shipping them, so `husls_lib.reference`
# has both:
#
# * a **loader** for Unitree's LAFAN1-H1 CSV layout (26 columns, 30 fps, quaternion `x y z w`), with
#   resampling to the 50 Hz control rate, velocities and forward-kinematics features;
# * an **offline generator** of our own: footsteps → ZMP reference → CoM from the linear inverted
#   pendulum with ZMP preview control (Kajita et al. 2003) → swing feet with toe-off → whole-body
#   inverse kinematics (mink) → one periodic gait cycle, validated.
#
# The shipped files in `data/reference/` were written by `python -m husls_lib.reference generate --out data/reference`.
# Generating takes ~10 s, so fast mode generates the same walk; it shortens the PD replay and the
# video.

# %%
import husls_lib  # first: headless rendering on machines without a display
import json
import matplotlib.pyplot as plt
import mediapy
import numpy as np

from husls_lib import constants as C
from husls_lib import reference as ref
from husls_lib.reference import files
from husls_lib.robot import build_robot, render_frames
from husls_lib.fast import fast_mode, pick

REPLAY_SECONDS = pick(full=10.0, fast=2.0)            # PD replay length, s
VIDEO = pick(full=(480, 360), fast=(160, 120))        # video size, px
print("fast mode:", fast_mode())

# %% [markdown]
# ## 1 · Generate
#
# Straight walking at 1 m/s, 0.8 s gait cycle, 15 % double support, 8 cm swing apex, feet under the
# hip-pitch joints (y = ±0.203 m), CoM height 0.92 m. Two measured pitfalls shape the generator:
# the initial ZMP is held for one preview horizon before stepping, and — because H1 has no ankle
# roll — the IK leaves pelvis roll free (lateral CoM sway needs it) instead of forcing an
# infeasible flat-foot solution. Toe-off (heel rising about the toe before lift-off) keeps the
# trailing ankle inside its range.

# %%
cfg = ref.GaitConfig()
walk = ref.generate_walk(cfg, progress=True)
cycle, full = ref.make_references(walk)
print(f"walk: {full.duration:.1f} s, {full.n_frames} frames at {1 / full.dt:.0f} Hz; "
      f"cycle: {cycle.n_frames} frames = {cycle.duration:.2f} s, stride {cycle.cycle_shift[0]:.2f} m")

# %% [markdown]
# ## 2 · Top view: footsteps, ZMP and CoM

# %%
fig, ax = plt.subplots(figsize=(11, 3.2))
ax.plot(walk.plan.zmp[:, 0], walk.plan.zmp[:, 1], "k--", lw=1, label="ZMP reference")
ax.plot(walk.zmp_xy[:, 0], walk.zmp_xy[:, 1], color="tab:orange", lw=1, label="ZMP (cart-table)")
ax.plot(walk.com_xy[:, 0], walk.com_xy[:, 1], color="tab:blue", lw=2, label="CoM")
for f, colour in ((0, "tab:green"), (1, "tab:red")):
    down = walk.plan.contact[:, f] & (walk.plan.pitch[:, f] == 0)
    ax.scatter(walk.plan.feet[down, f, 0], walk.plan.feet[down, f, 1], s=4, color=colour,
               label=("left" if f == 0 else "right") + " foot (stance)")
ax.set(xlabel="x (m)", ylabel="y (m)", aspect="equal", title="Generated walk, top view")
ax.legend(loc="upper left", fontsize=7, ncol=3); plt.tight_layout(); plt.show()

# %% [markdown]
# ## 3 · Joint angles over one gait cycle, and foot heights

# %%
phase = np.arange(cycle.n_frames) / cycle.n_frames
fig, axes = plt.subplots(1, 3, figsize=(13, 3.2), sharex=True)
for ax, joint in zip(axes, ("hip_pitch", "knee", "ankle")):
    for side, style in (("left", "-"), ("right", "--")):
        j = C.H1_POLICY_JOINTS.index(f"{side}_{joint}")
        ax.plot(phase, np.degrees(cycle.joint_pos[:, j]), style, label=side)
    ax.set(title=joint, xlabel="gait phase", ylabel="deg")
axes[0].legend(); plt.tight_layout(); plt.show()

feet = [ref.SITE_KEYS.index("left_foot"), ref.SITE_KEYS.index("right_foot")]
robot = build_robot("baseline")
fig, ax = plt.subplots(figsize=(11, 2.6))
t = np.arange(walk.qpos.shape[0]) / cfg.rate
ax.plot(t, walk.plan.feet[:, 0, 2], label="left foot target")
ax.plot(t, walk.plan.feet[:, 1, 2], label="right foot target")
ax.fill_between(t, 0, cfg.swing_height, where=walk.plan.contact.all(1), color="0.85",
                label="double support")
ax.set(xlabel="time (s)", ylabel="foot-site height (m)"); ax.legend(fontsize=7); plt.show()

# %% [markdown]
# ## 4 · Validation
#
# Kinematic checks (joint limits, rates at the control rate, jumps at touchdown, stance-foot slip,
# floor penetration, cycle closure), inverse-dynamics torques with contacts disabled (an
# indication: the free joint takes the ground's share), and a replay on the PD servos with zero
# policy action — how long the open-loop reference alone keeps H1 up (dynamic plausibility;
# longer is better; the policy has to do the rest).

# %%
report = ref.validate(walk, cycle, full, replay_seconds=REPLAY_SECONDS)
print(ref.format_report(report))
shipped_meta = json.loads((files.DATA_DIR / files.META_NAME).read_text())
print("\nshipped file made by:", shipped_meta["command"], "at git", shipped_meta["git_revision"],
      "\nits PD replay stayed up", shipped_meta["validation"]["pd_replay_seconds"], "s",
      f"(this notebook's replay is capped at {REPLAY_SECONDS:g} s; below the cap both are the same run)")

# %% [markdown]
# ## 5 · Kinematic replay (video)

# %%
seconds = pick(full=4.0, fast=1.0)
frames = [full.frame(i)["qpos"] for i in range(int(seconds / full.dt))]
qpos = np.tile(robot.stand_qpos(), (len(frames), 1))
qpos[:, np.r_[0:7, robot.idx.qpos_policy]] = frames
video = render_frames(robot, qpos, view="three_quarter", width=VIDEO[0], height=VIDEO[1])
mediapy.show_video(video, fps=1 / full.dt)

# %% [markdown]
# ## 6 · The loader on the shipped CSV
#
# `data/reference/h1_walk.csv` uses the LAFAN1-H1 layout, so the same loader reads a real LAFAN1
# clip. Loading it at 30 fps and resampling to 50 Hz reproduces the generator's own 50 Hz frames up
# to the linear-interpolation error of 30 fps.

# %%
clip = ref.load_csv(files.DATA_DIR / files.CSV_NAME)
loaded = ref.build_reference(clip, dt=C.CONTROL_DT)
print(f"{clip.n_frames} frames at {clip.fps:.0f} fps -> {loaded.n_frames} at 50 Hz")
shipped_cycle = files.load_default()
print("shipped cycle:", shipped_cycle.n_frames, "frames, source:", shipped_cycle.source)

# %% [markdown]
# ## Check

# %%
assert all(report["passed"].values()), [k for k, ok in report["passed"].items() if not ok]
assert report["max_joint_rate_rad_s"] <= 10 and report["stance_slip_m"] < 0.005
assert report["pd_replay_steps"] >= 10
assert report["pd_replay_seconds"] == min(shipped_meta["validation"]["pd_replay_seconds"], REPLAY_SECONDS)
assert shipped_cycle.loop and shipped_cycle.n_frames == 40
np.testing.assert_allclose(cycle.qpos, shipped_cycle.qpos, atol=1e-6)  # same as shipped
n = min(loaded.n_frames, full.n_frames)
assert np.abs(loaded.joint_pos[:n] - full.joint_pos[:n]).max() < 0.06  # 30 fps interpolation
print("notebook 02 checks passed")
