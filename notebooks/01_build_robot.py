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
# # 01 · Building the composite robot
#
# Thesis §2.1.1: a **Unitree H1** humanoid carries a backpack with two **Kinova Gen3** 7-DoF arms,
# each with a **Robotiq 2F-85** gripper — the *supernumerary limbs* (SLs). This notebook builds the
# model step by step with `husls_lib.robot`, prints its degrees of freedom and masses, renders it,
# and shows the named arm poses used by the curriculum, the balancer and the static-payload
# scenario.
#
# Run it top to bottom. With `HUSLS_FAST=1` (the test run sets it) images are smaller and the
# simulation shorter; nothing else changes.
#
# ![the composite robot and its arm poses (figures/robot.png, `python -m husls_lib.robot --render runs/robot`, published with `python -m husls_lib.ship figure runs/robot robot`)](../figures/robot.png)
#
# *Run time on a 2-core laptop-class CPU: 14 s at full size (`HUSLS_FAST=0`), less in fast mode (bench/README.md).*

# %%
import husls_lib  # first: picks a headless renderer (EGL) when there is no display
from husls_lib import constants as C
from husls_lib import robot as R
from husls_lib.fast import fast_mode, pick

import matplotlib.pyplot as plt
import mediapy
import numpy as np

SIZE = pick(full=480, fast=160)        # rendered image side, px
HOLD_SECONDS = pick(full=2.0, fast=1.0)  # PD-hold simulation length, s
print("fast mode:", fast_mode())

# %% [markdown]
# ## 1 · H1 from MuJoCo Menagerie
#
# The H1 model is Menagerie's `unitree_h1`, found in an installed package (no download). Its 8
# arm joints are **welded** at 0 rad (the bodies and their mass stay): the policy controls the
# 10 leg joints and the torso, and the SLs do the arm work. Menagerie's H1 has 5 joints per leg
# (hip yaw/roll/pitch, knee, ankle — no ankle roll), so legs + torso give **11** actuated
# joints, one fewer than the thesis's "12".

# %%
print("H1 assets:", R.h1_asset_dir())
baseline = R.build_robot("baseline")
print(R.format_table(R.dof_table(baseline)))

# %% [markdown]
# ## 2 · The assembly, step by step (MjSpec)
#
# Our own MJCF (`assets/kinova_gen3_2f85.xml`, `assets/sl_backpack.xml`) uses primitive geometry
# with the published Gen3 link frames, masses and inertias. `mujoco.MjSpec` edits and combines
# models before compiling; these are the steps `husls_lib.robot.build_robot` takes (it adds the
# imitation sites, the scene and the solver options on top):

# %%
import mujoco

spec = mujoco.MjSpec.from_file(str(R.h1_asset_dir() / "h1.xml"))
for name in C.H1_WELDED_ARM_JOINTS:     # 1. weld H1's arms: no joint, no actuator; bodies and mass stay
    spec.delete(spec.actuator(name))
    spec.delete(spec.joint(name))
for name in C.H1_POLICY_JOINTS:         # 2. legs + torso: position servos with H1's PD gains
    key = R.joint_key(name)
    spec.actuator(name).set_to_position(kp=C.H1_KP[key], kv=C.H1_KD[key])
pack = mujoco.MjSpec.from_file(str(R.ASSETS_DIR / "sl_backpack.xml"))
backpack = C.SL_BACKPACK                # 3. the declared arms (husls_lib.backpack.TWO_ARMS): a mount site each
for m in backpack.mounts:
    pack.body("backpack").add_site(name=f"mount_{m.name}", pos=list(m.pos), quat=list(m.quat), size=[0.01])
spec.attach(pack, prefix="sl_", frame=spec.body(C.TORSO_BODY).add_frame())  #    backpack on the torso
for m in backpack.mounts:               # 4. a Gen3 + 2F-85 on each mount; the left one is the mirror image
    arm = mujoco.MjSpec.from_file(str(R.ASSETS_DIR / "kinova_gen3_2f85.xml"))
    if m.mirrored:
        R.mirror_spec(arm)              #    y -> -y, rotations and hinge axes reflected
    spec.attach(arm, prefix=m.prefix, site=spec.site(f"sl_mount_{m.name}"))
spec.worldbody.add_geom(name=C.FLOOR_GEOM, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05])
load_geoms = set(backpack.bodies("load").values())
for g in spec.geoms:                    # 5. contacts: the floor against the robot, no self-collision
    robot_part = g.group == 3 or (g.name.startswith("sl_") and g.name not in load_geoms)
    g.contype, g.conaffinity = (1, 0) if g.name == C.FLOOR_GEOM else (0, int(robot_part))
ours = spec.compile()

lib = R.build_robot("sl").model
print(f"ours: {ours.nbody} bodies, {ours.nq} qpos, {ours.nu} actuators, {ours.body_mass.sum():.2f} kg | "
      f"build_robot: {lib.nbody}, {lib.nq}, {lib.nu}, {lib.body_mass.sum():.2f} kg")

# %% [markdown]
# Every actuator is a position servo (`ctrl` = target angle); torques are **not** saturated
# unless `torque_limits=True` (the thesis's setting and its main stated limitation). The table
# lists the 25 actuated joints of the result:

# %%
sl = R.build_robot("sl", pose="neutral")
dof = R.dof_table(sl)
print(R.format_table(dof))
print(f"\nactuated joints: {len(dof)} = {len(C.H1_POLICY_JOINTS)} (H1 legs + torso) "
      f"+ {len(C.SL_ARM_JOINTS)} (SL arms)")

# %%
masses = R.mass_table(sl)
print(R.format_table(masses))

# %% [markdown]
# ## 3 · What "SL mass" means
#
# The thesis raises "the mass of the SLs' payload" from negligible to 19–30 kg, but the bare
# backpack system already weighs ~19 kg. We read it as the **total mass carried by the backpack
# system**: below the bare mass every SL body is scaled down (mass and inertia); above it the
# extra mass is a load held between the grippers. The curriculum changes it per environment at
# run time (`Robot.set_sl_mass`, or `sl_mass_arrays` inside JAX) without rebuilding the model.

# %%
rows = []
for mass in (0.0, 5.0, C.SL_BARE_MASS, 25.0, 30.0):
    sl.set_sl_mass(mass)
    table = {r["subsystem"]: r["mass_kg"] for r in R.mass_table(sl)}
    rows.append({"SL mass (kg)": round(mass, 2), "left arm (kg)": table["left Gen3 arm"],
                 "held load (kg)": table["held load"], "robot total (kg)": table["robot total"]})
sl.set_sl_mass(C.SL_BARE_MASS)
print(R.format_table(rows))

# %% [markdown]
# ## 4 · Front, side and back

# %%
views = {v: R.render(sl, view=v, width=SIZE, height=SIZE) for v in ("front", "side", "back")}
mediapy.show_images(views, height=SIZE)
mediapy.show_images({"baseline H1": R.render(baseline, view="three_quarter", width=SIZE, height=SIZE)},
                    height=SIZE)

# %% [markdown]
# ## 5 · Arm poses
#
# * `neutral` — the balancer's base pose $q^{arm}_{base}$: arms slightly forward and down.
# * `curriculum_1 … curriculum_3`, `static_reach` — the four curriculum phases, close to the body → forward-reaching;
#   the last one, `static_reach`, is also the static-payload scenario's fixed forward-reaching pose.
#
# Each pose was solved for a grip-site target in the torso frame (`constants.ARM_POSE_TARGETS`);
# the table shows where the grip actually is.

# %%
poses = list(C.POSE_NAMES)
robot = R.build_robot("sl")
images = {pose: R.render(robot, qpos=robot.stand_qpos(pose), view="side", width=SIZE, height=SIZE)
          for pose in poses}
rows = R.pose_grip_table(robot, poses)
mediapy.show_images(images, height=SIZE, columns=3)
print(R.format_table(rows))

# %% [markdown]
# ## 6 · The MJX training variant
#
# For training on MJX the model keeps only foot–floor contacts (6 foot capsules vs the floor) and
# uses 3 Newton iterations at the 4 ms timestep with the `implicitfast` integrator. The Kinova
# links are very light; the arm joints' **armature** (reflected rotor inertia of the harmonic
# drives) is what keeps this stable. Below: a PD hold of the standing pose, no policy. The arms
# hold their pose; the body tips over after a while because H1's ankle gain (40 N m/rad) is far
# below the ~450 N m/rad a stiff stand would need — walking is the policy's job (notebook 03).

# %%
train = R.build_robot("sl", sl_mass=30.0, pose="static_reach", training=True)
print("timestep", train.model.opt.timestep, "s, iterations", train.model.opt.iterations,
      "| colliding geoms:", sum(1 for g in range(train.model.ngeom)
                                if train.model.geom_contype[g] or train.model.geom_conaffinity[g]))
mjx_model = train.mjx_model()
print("MJX model on", mjx_model.body_mass.devices())
run = R.hold_rollout(train, HOLD_SECONDS)
arm_err = run["qpos"][:, train.idx.qpos_arm] - R.arm_pose("static_reach")
# Only the feet collide in this model, so once the body tips over it sinks through the floor:
# only the part before the pelvis drops below 0.6 m (the training env's fall height) means anything.
upright = np.logical_and.accumulate(run["qpos"][:, 2] > 0.6)
fig, ax = plt.subplots(1, 2, figsize=(10, 3))
for a in ax:
    a.axvspan(run["time"][upright][-1], run["time"][-1], color="0.85", label="fallen (not meaningful)")
ax[0].plot(run["time"], run["qpos"][:, 2]); ax[0].set(xlabel="time (s)", ylabel="pelvis height (m)")
ax[0].legend(fontsize=8)
ax[1].plot(run["time"], np.degrees(np.abs(arm_err).max(1)))
ax[1].set(xlabel="time (s)", ylabel="max arm tracking error (deg)")
fig.suptitle("PD hold, SL mass 30 kg, static_reach pose"); plt.tight_layout(); plt.show()
print(f"upright for {run['time'][upright][-1]:.2f} s; largest arm error while upright "
      f"{np.degrees(np.abs(arm_err[upright]).max()):.1f} deg")

# %% [markdown]
# ## Try this
#
# **Payload mass.** Section 6 again at 10 kg and at the maximum: the arm servos' gains are fixed, so
# a heavier load sags further (the largest arm tracking error while upright grows). Also try
# attaching the left arm in section 2 without `R.mirror_spec(arm)`: it then bends the same way as
# the right one, and the same joint angles no longer give a symmetric pose.
#
# **More arms.** The backpack is a table of mounts (`husls_lib.backpack`): `FOUR_ARMS` adds a lower
# pair, and the assembly, index groups, poses, mass layout and balancer follow (no policy is
# trained for it). Add a row of your own to a `Backpack(...)` and build it the same way.

# %%
four = R.build_robot("sl", backpack="four_arms", pose="static_reach")
print(f"four arms: {len(four.idx.qpos_arm)} SL joints, {four.model.nu} actuators, "
      f"{four.sl_mass:.1f} kg on the back")
mediapy.show_images({"four arms": R.render(four, view="three_quarter", width=SIZE, height=SIZE)}, height=SIZE)

# %%
sag = {}
for mass in (10.0, C.SL_MASS_MAX):
    held = R.hold_rollout(R.build_robot("sl", sl_mass=mass, pose="static_reach", training=True), HOLD_SECONDS)
    up = np.logical_and.accumulate(held["qpos"][:, 2] > 0.6)
    sag[mass] = np.degrees(np.abs(held["qpos"][up][:, train.idx.qpos_arm] - R.arm_pose("static_reach")).max())
    print(f"SL mass {mass:g} kg: largest arm tracking error while upright {sag[mass]:.2f} deg")

# %% [markdown]
# ## Check

# %%
assert (ours.nbody, ours.nq, ours.nu) == (lib.nbody, lib.nq, lib.nu)  # the steps above = build_robot
np.testing.assert_allclose(ours.body_mass, lib.body_mass)
np.testing.assert_allclose(ours.actuator_gainprm[:, 0], lib.actuator_gainprm[:, 0])
assert [ours.joint(i).name for i in range(ours.njnt)] == [lib.joint(i).name for i in range(lib.njnt)]
assert len(dof) == 25 and sum(r["group"].startswith("SL") for r in dof) == 14
assert baseline.model.nu == 11 and sl.model.nu == 25
m = {r["subsystem"]: r["mass_kg"] for r in masses}
assert abs(m["left Gen3 arm"] - 8.19) < 0.01 and abs(m["right 2F-85 gripper"] - 0.9) < 0.01
assert abs(m["SL system total"] - C.SL_BARE_MASS) < 1e-3 and 18.5 < m["SL system total"] < 19.5
assert rows[0]["pose"] == "neutral" and rows[4]["grip x (m)"] > rows[1]["grip x (m)"]  # reach grows
assert max(r["error to target (m)"] for r in rows) < 0.01  # every pose reaches its target
assert np.isfinite(run["qpos"]).all() and upright.sum() * train.model.opt.timestep > 0.3
assert np.abs(arm_err[upright]).max() < 0.2  # the arm servos hold 30 kg while the body stands
assert sag[C.SL_MASS_MAX] > sag[10.0]                                          # heavier load, larger sag
assert len(four.idx.qpos_arm) == 28 and four.model.nu == 11 + 28                # four arms, declared
print("notebook 01 checks passed")
