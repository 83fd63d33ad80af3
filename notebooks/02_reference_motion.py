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
# The shipped files in `data/reference/` were written by `python -m husls_lib.reference generate` (into `runs/reference`) and published with `python -m husls_lib.ship reference runs/reference`.
# Generating takes ~10 s, so fast mode generates the same walk; it shortens the PD replay and the
# video.
#
# ![one gait cycle of the shipped reference (figures/reference_cycle.png, `python -m husls_lib.reference plot`, published with `python -m husls_lib.ship figure runs/reference/reference_cycle reference_cycle`)](../figures/reference_cycle.png)
#
# *Run time on a 2-core laptop-class CPU: 22 s at full size (`HUSLS_FAST=0`), less in fast mode (bench/README.md).*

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
# ## 1b · The method, written out: ZMP preview control and one IK solve
#
# The CoM comes from the **cart-table model** (Kajita et al. 2003): state $x = [c, \dot c, \ddot c]$
# per horizontal axis, jerk input $u$, ZMP output $p = c - \tfrac{z_c}{g}\ddot c$. Preview control
# picks the jerk from the integrated ZMP error, the state and the *future* ZMP reference over a
# horizon (1.6 s here). `preview_gains` solves the Riccati equation for the gains; the loop is:

# %%
from husls_lib.reference import generator as G

dt, zc, horizon = 1.0 / cfg.rate, cfg.com_height, int(round(cfg.preview * cfg.rate))
Gi, Gx, Gd = G.preview_gains(dt, zc, horizon, cfg.qe, cfg.r)
A = np.array([[1, dt, dt ** 2 / 2], [0, 1, dt], [0, 0, 1]])   # cart-table dynamics, per axis
B = np.array([dt ** 3 / 6, dt ** 2 / 2, dt])
Cz = np.array([1, 0, -zc / C.GRAVITY])                         # ZMP = c - zc/g c''
p_ref = walk.plan.zmp                                          # (N, 2) footstep ZMP reference
future = np.concatenate([p_ref, np.repeat(p_ref[-1:], horizon, axis=0)])
x, err, com_xy = np.zeros((3, 2)), np.zeros(2), []
x[0] = p_ref[0]
for k in range(len(p_ref)):
    com_xy.append(x[0].copy())
    err += Cz @ x - p_ref[k]                                   # integrated ZMP error
    u = -Gi * err - Gx @ x - Gd @ future[k + 1:k + 1 + horizon]  # jerk: error, state, preview
    x = A @ x + np.outer(B, u)
com_xy = np.array(com_xy)
print("largest difference to the generator's CoM:", np.abs(com_xy - walk.com_xy).max(), "m")

# %% [markdown]
# Whole-body IK (mink) then turns feet and CoM targets into joint angles, frame by frame. One
# solve, for the first frame, from the standing pose: both feet at their targets (flat, heading
# +x), the CoM over the preview CoM at 0.92 m, pelvis pitch and yaw level (roll free: H1 has no
# ankle roll, so lateral sway needs it), a weak posture prior; joint limits hard.

# %%
import mink

robot = build_robot("baseline")
config = mink.Configuration(robot.model)
config.update(robot.stand_qpos())
feet_tasks = [mink.FrameTask(C.SITE_PREFIX + f"{s}_foot", "site", position_cost=10.0, orientation_cost=10.0)
              for s in ("left", "right")]
com_task = mink.ComTask(cost=10.0)
pelvis = mink.FrameTask(C.PELVIS_BODY, "body", position_cost=0.0, orientation_cost=[0.0, 1.0, 1.0])
pelvis.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.identity(), np.zeros(3)))
prior = np.zeros(robot.model.nv)
prior[robot.idx.qvel_policy] = 1e-3
prior[robot.idx.qvel_policy[C.H1_POLICY_JOINTS.index("torso")]] = 1.0
posture = mink.PostureTask(robot.model, cost=prior)
posture.set_target(robot.stand_qpos())
for i, task in enumerate(feet_tasks):
    task.set_target(mink.SE3.from_rotation_and_translation(mink.SO3.from_y_radians(walk.plan.pitch[0, i]),
                                                           walk.plan.feet[0, i]))
com_task.set_target(np.array([*com_xy[0], cfg.com_height]))
for _ in range(20 * cfg.ik_iterations):
    v = mink.solve_ik(config, [*feet_tasks, com_task, pelvis, posture], 1.0, solver="daqp", damping=1e-6,
                      limits=[mink.ConfigurationLimit(robot.model)])
    config.integrate_inplace(v, 1.0)
    if np.linalg.norm(np.concatenate([t.compute_error(config) for t in (*feet_tasks, com_task)])) < cfg.ik_tol:
        break
q0 = config.q[np.r_[0:7, robot.idx.qpos_policy]]
print("first frame, largest difference to the generator's IK:", np.abs(q0 - walk.qpos[0]).max(), "rad")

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
# ## Try this
#
# **Preview horizon.** Section 1b's loop with a 0.4 s preview instead of the full one: the CoM starts
# moving too late and the cart-table ZMP (`Cz @ x`) strays further from the footstep reference. Also
# try `ref.GaitConfig(cycle=0.7)` (or `double_support=0.25`) and rerun sections 1–4: a shorter cycle
# raises the joint rates; more double support shrinks the CoM's lateral sway.

# %%
def zmp_error(n_preview: int) -> float:
    """Largest |ZMP - reference| (m) of section 1b's preview loop with ``n_preview`` frames."""
    gi, gx, gd = G.preview_gains(dt, zc, n_preview, cfg.qe, cfg.r)
    ahead = np.concatenate([p_ref, np.repeat(p_ref[-1:], n_preview, axis=0)])
    xs, e, worst = np.zeros((3, 2)), np.zeros(2), 0.0
    xs[0] = p_ref[0]
    for k in range(len(p_ref)):
        zmp = Cz @ xs
        worst, e = max(worst, float(np.abs(zmp - p_ref[k]).max())), e + zmp - p_ref[k]
        xs = A @ xs + np.outer(B, -gi * e - gx @ xs - gd @ ahead[k + 1:k + 1 + n_preview])
    return worst


short_err, full_err = zmp_error(int(round(0.4 * cfg.rate))), zmp_error(horizon)
print(f"largest ZMP error: {short_err * 100:.1f} cm with a 0.4 s preview, {full_err * 100:.1f} cm with {cfg.preview:g} s")

# %% [markdown]
# ## Check

# %%
assert np.abs(com_xy - walk.com_xy).max() < 1e-9    # the loop above is the generator's preview control
assert np.abs(q0 - walk.qpos[0]).max() < 1e-6       # and the one IK solve its first frame
assert all(report["passed"].values()), [k for k, ok in report["passed"].items() if not ok]
assert report["max_joint_rate_rad_s"] <= 10 and report["stance_slip_m"] < 0.005
assert report["pd_replay_steps"] >= 10
assert report["pd_replay_seconds"] == min(shipped_meta["validation"]["pd_replay_seconds"], REPLAY_SECONDS)
assert shipped_cycle.loop and shipped_cycle.n_frames == 40
np.testing.assert_allclose(cycle.qpos, shipped_cycle.qpos, atol=1e-6)  # same as shipped
n = min(loaded.n_frames, full.n_frames)
assert np.abs(loaded.joint_pos[:n] - full.joint_pos[:n]).max() < 0.06  # 30 fps interpolation
assert short_err > full_err                                                    # a short preview tracks worse
print("notebook 02 checks passed")
