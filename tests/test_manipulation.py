"""Loco-manipulation tasks (husls_lib.manipulation): the IK reaches what the tasks ask, a contrast
changes one thing, the arm stream is feasible, the metrics and the study's summary."""
import dataclasses

import mujoco
import numpy as np
import pytest

from husls_lib import constants as C
from husls_lib import feasible as FE
from husls_lib import manipulation as MA
from husls_lib import manipulation_metrics as MM
from husls_lib import props as PR
from husls_lib import quat as Q
from husls_lib import scenarios as S
from husls_lib import balancers as BL
from husls_lib.robot import HELD_LOADS

WALKER = "data/experiments/envelope_seed0"


@pytest.fixture(scope="module")
def policy():
    from husls_lib.policy_files import load_any

    return load_any(WALKER)


def _tool(name: str):
    """The module of ``tools/<name>.py`` (the quick looks are scripts, not package modules)."""
    import importlib.util

    from husls_lib.paths import ROOT

    spec = importlib.util.spec_from_file_location(name, ROOT / "tools" / f"{name}.py")
    tool = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(tool)
    return tool


def _standing(cell):
    m = cell.robot.model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("stand").id)
    mujoco.mj_forward(m, d)
    return m, d


@pytest.mark.parametrize("arm", ["left", "right"])
def test_every_corner_of_the_reach_box_is_reached_standing(arm):
    cell = MA.task_cell(0, MA.ManipConfig(), 0.0)
    m, d = _standing(cell)
    torso = d.site_xpos[m.site("site_torso").id].copy()
    side = 1 if arm == "left" else -1
    for x in MA.REACH_BOX["x"]:
        for y in MA.REACH_BOX["y"]:
            for z in MA.REACH_BOX["z"]:
                p = torso + np.array([x, side * y, z])
                plan = MA.TouchPlan(p[None], np.array([1.0]), (arm,), m.site("site_torso").id)
                ctl = MA.TaskController(cell.robot, plan, feedforward=False)
                for _ in range(100):  # 2 s of commands at Gen3's speeds
                    q = ctl.targets(BL.ArmState(1.0, np.zeros(2), np.zeros(3), np.zeros(3), 0, m, d))
                dd = mujoco.MjData(m)
                dd.qpos[:] = d.qpos
                dd.qpos[cell.robot.idx.qpos_arm] = q
                mujoco.mj_kinematics(m, dd)
                assert np.linalg.norm(dd.site_xpos[m.site(MA.GRIP[arm]).id] - p) < 0.01, (x, y, z)
                assert ctl.failures == 0


@pytest.mark.parametrize("held", ["backpack", "grippers"])
def test_the_object_is_added_in_the_right_gripper_and_the_policy_sees_the_total(held):
    cfg = MA.ManipConfig(task="carry", held_load=held, object_mass=(0.5, 1.0))
    cell = MA.task_cell(0, cfg, 0.9)
    m, idx = cell.robot.model, cell.robot.idx
    load = (cfg.sl_mass - C.SL_BARE_MASS) / 2 if held == "grippers" else 0.0
    assert m.body_mass[m.body("sl_right_load").id] == pytest.approx(load + 0.9)
    assert m.body_mass[m.body("sl_left_load").id] == pytest.approx(load)
    backpack = m.body_mass[m.body(C.SL_BACKPACK_BODY).id]
    assert backpack == pytest.approx(C.BACKPACK_MASS + (cfg.sl_mass - C.SL_BARE_MASS) * (held == "backpack"))
    assert m.body_mass[idx.sl_bodies].sum() + m.body_mass[idx.load_bodies].sum() == pytest.approx(cfg.sl_mass + 0.9)
    scfg = cfg.scenario_config(0, MA.task_mass(cfg, 0.9))
    assert scfg.mass_of(S.get_scenario(MA.CELL)) == pytest.approx(25.9)


def test_held_loads_in_the_grippers_saturate_joint_1_and_in_the_backpack_do_not():
    """Why the study holds the SL mass in the backpack: at 25 kg, 2.9 kg in each gripper asks 0.83 of
    Gen3 joint 1's torque limit standing still at the base pose (walking's bob takes it past 1)."""
    ratio = {}
    for held in HELD_LOADS:
        robot = MA.task_cell(0, MA.ManipConfig(held_load=held), 0.0).robot
        ratio[held] = FE.gravity_ratio(robot, robot.stand_qpos(MA.CELL))
    assert ratio["grippers"][0] > 0.75 > 0.55 > ratio["backpack"][0]
    assert ratio["grippers"].max() > ratio["backpack"].max() + 0.2


def test_masses_outside_the_hardware_are_refused():
    with pytest.raises(ValueError, match=r"object_mass \(0.5, 5.0\) kg .* <= 4 \(Gen3's rated payload\)"):
        MA.ManipConfig(object_mass=(0.5, 5.0)).validated()
    with pytest.raises(ValueError, match=r"sl_mass 29.0 kg must be in 19.17..27.1"):
        MA.ManipConfig(sl_mass=29.0).validated()
    with pytest.raises(ValueError, match=r"2.92 kg in each gripper; with an object up to 2.9 kg that exceeds Gen3's 4"):
        MA.ManipConfig(task="carry", held_load="grippers").validated()
    MA.ManipConfig(task="touch", held_load="grippers").validated()  # no object: the thesis's layout is allowed
    with pytest.raises(ValueError, match=r"held_load 'hands' must be one of \['grippers', 'backpack'\]"):
        MA.ManipConfig(held_load="hands").validated()


@pytest.fixture(scope="module")
def carry(policy):
    cfg = MA.ManipConfig(task="carry", duration=2.0)
    return {c: MA.run_task_trial(policy, 0, dataclasses.replace(cfg, controller=c)) for c in ("locked", "ik")}


def test_ik_com_at_weight_zero_is_ik_bit_for_bit(policy, carry):
    rec = MA.run_task_trial(policy, 0, MA.ManipConfig(task="carry", duration=2.0, controller="ik_com", com_weight=0.0))
    np.testing.assert_array_equal(rec["qpos"], carry["ik"]["qpos"])
    with pytest.raises(ValueError, match="com_weight 1.0 needs controller 'ik_com'"):
        MA.ManipConfig(controller="ik", com_weight=1.0).validated()


def _walking_data(t: float, obj: np.ndarray):
    """A stand-in for MjData: the pelvis at 1 m/s along x, heading 0, the object at ``obj``."""
    from types import SimpleNamespace

    qpos = np.r_[t, 0.0, 1.0, 1.0, 0.0, 0.0, 0.0]
    return SimpleNamespace(qpos=qpos, qvel=np.r_[1.0, 0.0, 0.0], xpos=obj[None], xmat=np.eye(3).reshape(1, 9))


def test_repetitive_control_cancels_a_periodic_bob_through_a_delay_and_gain_zero_is_the_plain_path():
    """A plant that places the object where the target was REPEAT_DELAY steps before, plus a bob that repeats
    every gait cycle (two harmonics): the learned target cancels the bob to under 5 % within 15 cycles; at
    gain 0 the targets are the plain path's, and the object keeps the whole bob."""
    n, d = MA.load_default().n_frames, MA.REPEAT_DELAY
    assert MA.load_default().dt == C.CONTROL_DT  # a reference frame per control step: the cycle is n steps
    k = np.arange(15 * n)
    bob = np.c_[0.02 * np.sin(2 * np.pi * k / n), np.zeros(len(k)), 0.03 * np.sin(4 * np.pi * k / n + 1.0)]
    errs = {}
    for gain in (0.0, MA.REPEAT_GAIN):
        plan, plain = MA.CarryPlan(0, repeat=gain, period=n), MA.CarryPlan(0)
        offset = np.array([0.3, -0.4, 0.1])
        plan.reset(_walking_data(0.0, offset + [0.0, 0.0, 1.0]))
        plain.reset(_walking_data(0.0, offset + [0.0, 0.0, 1.0]))
        sent, obj, err = [], offset + [0.0, 0.0, 1.0], []
        for i in k:
            t = i * C.CONTROL_DT
            data = _walking_data(t, obj)
            [target] = plan.targets(t, data)
            [path] = plain.targets(t, data)
            err.append(obj - path.pos)
            sent.append(target.pos)
            if gain == 0:
                np.testing.assert_array_equal(target.pos, path.pos)
            obj = (sent[i + 1 - d] if i + 1 >= d else path.pos + [C.CONTROL_DT, 0.0, 0.0]) + bob[(i + 1) % len(k)]
        errs[gain] = np.sqrt(np.mean(np.sum(np.array(err[-n:]) ** 2, axis=1)))
    bob_rms = np.sqrt(np.mean(np.sum(bob ** 2, axis=1)))
    assert errs[0.0] > 0.5 * bob_rms
    assert errs[MA.REPEAT_GAIN] < 0.05 * bob_rms


def test_carry_repeat_shares_carry_s_draws_and_with_the_arms_locked_is_carry(policy, carry):
    assert MA.task_rng(4, "carry_repeat").uniform() == MA.task_rng(4, "carry").uniform()
    rec = MA.run_task_trial(policy, 0, MA.ManipConfig(task="carry_repeat", duration=2.0, controller="locked"))
    np.testing.assert_array_equal(rec["qpos"], carry["locked"]["qpos"])
    ik = MA.run_task_trial(policy, 0, MA.ManipConfig(task="carry_repeat", duration=2.0))
    assert not np.array_equal(ik["sl_target"], carry["ik"]["sl_target"])
    np.testing.assert_array_equal(ik["sl_target"][:2], carry["ik"]["sl_target"][:2])  # no error learned yet


def test_a_lead_of_zero_is_no_lead_and_a_lead_solves_for_the_body_ahead(policy, carry):
    """lead 0 is the shipped IK bit for bit (and writes no row field); a lead changes the command, is
    recorded in the row, and is refused outside 0..LEAD_MAX."""
    cfg = MA.ManipConfig(task="carry", duration=2.0, lead=0.0)
    np.testing.assert_array_equal(MA.run_task_trial(policy, 0, cfg)["qpos"], carry["ik"]["qpos"])
    ahead = dataclasses.replace(cfg, lead=0.06)
    rec = MA.run_task_trial(policy, 0, ahead)
    assert not np.array_equal(rec["sl_target"], carry["ik"]["sl_target"])
    cell = MA.task_cell(0, cfg, rec["task"]["object_mass_kg"])
    assert MM.trial_row(rec, cell.robot, ahead, WALKER, 0)["lead"] == 0.06
    assert "lead" not in MM.trial_row(carry["ik"], cell.robot, cfg, WALKER, 0)
    # the controller integrates the measured velocities: its configuration is the state lead s ahead
    ctl = MA.TaskController(cell.robot, MA.CarryPlan(cell.robot.model.body(MA.OBJECT_BODY).id), lead=0.05)
    assert ctl.lead == 0.05
    for bad in (-0.01, MA.LEAD_MAX + 0.01, float("nan")):
        with pytest.raises(ValueError, match="lead"):
            MA.ManipConfig(lead=bad).validated()


def test_the_inertial_feedforward_adds_the_commanded_accelerations_torque():
    """inertia=True adds M_arm (v_k - v_{k-1}) / dt / K_p to the servo target (nothing at the first
    command, which has no previous speed); the IK's own command q_cmd is the same with and without."""
    cell = MA.task_cell(0, MA.ManipConfig(), 0.0)
    m, d = _standing(cell)
    idx = cell.robot.idx
    p = d.site_xpos[m.site("site_torso").id] + np.array([0.4, -0.45, -0.2])
    plan = MA.TouchPlan(p[None], np.array([1.0]), ("right",), m.site("site_torso").id)
    plain, fed = (MA.TaskController(cell.robot, plan, inertia=i) for i in (False, True))
    state = BL.ArmState(1.0, np.zeros(2), np.zeros(3), np.zeros(3), 0, m, d)
    M_arm = np.zeros((len(idx.qvel_arm),) * 2)
    for j, dof in enumerate(idx.qvel_arm):  # the mass matrix's arm block, column by column
        e, col = np.zeros(m.nv), np.zeros(m.nv)
        e[dof] = 1.0
        mujoco.mj_mulM(m, d, col, e)
        M_arm[:, j] = col[idx.qvel_arm]
    np.testing.assert_array_equal(plain.targets(state), fed.targets(state))  # the first command: no acceleration
    peak = 0.0
    for _ in range(50):  # at Gen3's speed toward the target, then slowing down onto it
        v_before = fed.v_arm
        a, b = plain.targets(state), fed.targets(state)
        np.testing.assert_array_equal(plain.q_cmd, fed.q_cmd)
        acc = (fed.v_arm - v_before) / C.CONTROL_DT
        peak = max(peak, np.abs(acc).max())
        np.testing.assert_allclose(b - a, M_arm @ acc / fed.kp, rtol=1e-9, atol=1e-12)
    assert peak > 1.0  # rad/s^2: some steps accelerate


def test_locked_is_the_plain_held_trial(policy, carry):
    cfg = MA.ManipConfig(task="carry", duration=2.0)
    mass = carry["locked"]["task"]["object_mass_kg"]
    plain = S.run_trial(MA.CELL, policy, 0, cfg.scenario_config(0, MA.task_mass(cfg, mass)),
                        built=MA.task_cell(0, cfg, mass))
    np.testing.assert_array_equal(plain["qpos"], carry["locked"]["qpos"])


def test_the_arm_command_is_feasible_from_the_first_step(carry):
    rec = carry["ik"]
    cmd = rec["sl_target"][rec["valid"]]
    speed = np.abs(np.diff(cmd, axis=0)) / C.CONTROL_DT
    assert np.all(speed <= FE.joint_speeds(2) * (1 + 1e-9))


def test_the_ik_tracks_the_object_path_and_beats_the_locked_arms(policy, carry):
    cfg = MA.ManipConfig(task="carry", duration=2.0)
    cell = MA.task_cell(0, cfg, carry["ik"]["task"]["object_mass_kg"])
    rows = {c: MM.trial_row(r, cell.robot, dataclasses.replace(cfg, controller=c), WALKER, 0) for c, r in carry.items()}
    assert 0.5 <= rows["ik"]["object_mass_kg"] <= 2.9 and rows["ik"]["object_mass_kg"] == rows["locked"]["object_mass_kg"]
    assert rows["ik"]["commanded_cm"] < 3.0      # the IK's own error: it solves what it is asked
    assert rows["ik"]["object_err_cm"] < rows["locked"]["object_err_cm"]
    assert np.isnan(rows["locked"]["commanded_cm"]) and not rows["ik"]["fell"]
    assert len(carry["ik"]["carry_target"]) == carry["ik"]["valid"].sum()


def test_touch_targets_are_beside_the_locked_path_and_the_same_for_every_controller(policy):
    cfg = MA.ManipConfig(task="touch", duration=2.0)
    a = MA.run_task_trial(policy, 3, cfg)
    b = MA.run_task_trial(policy, 3, dataclasses.replace(cfg, controller="ik_thesis"))
    assert a["task"]["points"] == b["task"]["points"] and a["task"]["arms"] == b["task"]["arms"]
    locked = MA.run_task_trial(policy, 3, dataclasses.replace(cfg, controller="locked"))
    cell = MA.task_cell(3, cfg, 0.0)
    m = cell.robot.model
    d = mujoco.MjData(m)
    for p, tk, arm in zip(np.array(a["task"]["points"]), a["task"]["times"], a["task"]["arms"]):
        d.qpos[:] = locked["qpos"][int(round(tk / C.CONTROL_DT))]
        mujoco.mj_kinematics(m, d)
        off = Q.rot_z(-Q.heading(d.qpos)) @ (p - d.site_xpos[m.site("site_torso").id])
        side = 1 if arm == "left" else -1
        assert MA.REACH_BOX["x"][0] <= off[0] <= MA.REACH_BOX["x"][1]
        assert MA.REACH_BOX["y"][0] <= side * off[1] <= MA.REACH_BOX["y"][1]
        assert MA.REACH_BOX["z"][0] <= off[2] <= MA.REACH_BOX["z"][1]
    row = MM.trial_row(a, cell.robot, cfg, WALKER, 3)
    assert 0 <= row["touched"] <= 1 and row["touch_cm"] > 0


def test_touch_intercept_draws_touchs_targets_and_waits_on_each_targets_line(policy):
    """``touch_intercept`` is ``touch`` with one change: the hand holds each target's pass offset in x
    (the target comes to it) where ``touch`` clamps the target into the reach box and chases it."""
    cell = MA.task_cell(0, MA.ManipConfig(), 0.0)
    m, d = _standing(cell)
    walk = np.repeat(d.qpos[None], 300, axis=0)
    walk[:, 0] += 0.02 * np.arange(300)  # 1 m/s forward
    locked = {"qpos": walk, "valid": np.ones(300, bool)}
    a = MA.TASKS["touch"].plan(MA.task_rng(3, "touch"), locked, 6.0, m)
    b = MA.TASKS["touch_intercept"].plan(MA.task_rng(3, "touch_intercept"), locked, 6.0, m)
    assert np.array_equal(a.points, b.points) and np.array_equal(a.times, b.times) and a.arms == b.arms
    assert a.meet_x is None and len(b.meet_x) == len(b.points)
    torso_site = m.site("site_torso").id
    for p, tk, x in zip(b.points, b.times, b.meet_x):  # meet_x is the target's offset at its pass time
        dd = mujoco.MjData(m)
        dd.qpos[:] = walk[int(round(tk / C.CONTROL_DT))]
        mujoco.mj_kinematics(m, dd)
        assert np.isclose((Q.rot_z(-Q.heading(dd.qpos)) @ (p - dd.site_xpos[torso_site]))[0], x)
    torso, R = d.site_xpos[torso_site].copy(), Q.rot_z(Q.heading(d.qpos))
    for ahead, chase, wait in ((0.45, 0.45, 0.30), (0.70, 0.50, 0.30), (0.25, 0.25, 0.25)):
        p = torso + R @ np.array([ahead, 0.45, -0.2])
        track = MA.TouchPlan(p[None], np.array([1.0]), ("left",), torso_site)
        meet = MA.TouchPlan(p[None], np.array([1.0]), ("left",), torso_site, np.array([0.30]))
        for plan, x in ((track, chase), (meet, wait)):
            (target,) = plan.targets(1.0, d)
            assert np.allclose(R.T @ (target.pos - torso), [x, 0.45, -0.2]), (ahead, x)
    rec = MA.run_task_trial(policy, 3, MA.ManipConfig(task="touch_intercept", duration=2.0))
    row = MM.trial_row(rec, cell.robot, MA.ManipConfig(task="touch_intercept", duration=2.0), WALKER, 3)
    assert 0 <= row["touched"] <= 1 and row["touch_cm"] > 0


@pytest.mark.parametrize("task", ["place", "pick"])
def test_place_and_pick_run_beside_the_locked_path_with_their_metrics(policy, task):
    """A short trial of each table task: the spot is beside the arms-locked path at the pass time (as the
    reach box says, right side), the box starts in the hand (place) or on the table (pick), and the
    trial's row carries the task's numbers and the study's balance numbers."""
    # the thesis's layout (loads in the grippers, the walkers' training), where a box counted on the table doubled the GCSM
    cfg = MA.ManipConfig(task=task, duration=3.0, held_load="grippers", object_mass=(0.5, 1.0))
    rec = MA.run_task_trial(policy, 1, cfg)
    info = rec["task"]
    assert 0.5 <= info["object_mass_kg"] <= 1.0 and np.isclose(info["time"], 2.0)  # TABLE_TIME clipped to the trial
    cell = MA.task_cell(1, cfg, info["object_mass_kg"])
    m = cell.robot.model
    assert np.isclose(m.body_mass[m.body(C.PROP_BOX_BODY).id], info["object_mass_kg"])
    locked = MA.run_task_trial(policy, 1, dataclasses.replace(cfg, controller="locked"))
    assert locked["task"]["point"] == info["point"]  # the same draw for every controller
    rng = MA.task_rng(1, task)  # and beside the locked task trial's own path (the study reuses it): the same spot
    rng.uniform(*cfg.object_mass)
    np.testing.assert_allclose(MA.TASKS[task].plan(rng, locked, cfg.duration, m).point, info["point"], rtol=0,
                               atol=1e-9)  # round-off apart: the still trial's table stands elsewhere

    qa, _ = PR.box_adr(m)
    box0 = rec["qpos"][0, qa:qa + 3]
    d = mujoco.MjData(m)
    d.qpos[:] = rec["qpos"][0]
    mujoco.mj_kinematics(m, d)
    hand = d.xpos[m.body(C.PROP_GRASP_BODY).id]
    if task == "pick":
        assert np.linalg.norm(box0 - info["point"]) < 0.01
        ended = MM.table_metrics(rec, m, rec["qpos"][:50])  # a trial over (a fall) before the window: no distance
        assert np.isnan(ended["pick_cm"]) and ended["picked"] == 0.0
        assert info["grasp_s"] is None or info["grasp_s"] >= 2.0 + MA.APPROACH[1]
    else:
        assert np.linalg.norm(box0 - hand) < 0.01 and info["grasp_s"] == 0.0 and info["release_s"] is not None
    row = MM.trial_row(rec, cell.robot, cfg, WALKER, 1)
    keys = {"place": ("placed", "place_err_cm", "tilt_end_deg", "late"), "pick": ("picked", "pick_cm")}[task]
    assert all(k in row for k in keys) and row[keys[0]] in (0.0, 1.0) and np.isfinite(row[keys[1]])
    assert np.isfinite(row["gcsm_mm"]) and not row["fell"] and row["gcsm_mm"] < 40.0  # the box on the table is not in the CoM
    assert MA.task_rng(4, "place_upright").uniform(size=3).tolist() == MA.task_rng(4, "place").uniform(size=3).tolist()
    assert MA.task_rng(4, "pick").uniform() != MA.task_rng(4, "place").uniform()
    with pytest.raises(ValueError, match="'place', 'pick', 'place_upright'"):
        MA.ManipConfig(task="stack").validated()


def test_the_quick_looks_stiffer_servos_keep_the_damping_ratio():
    """tools/carry_quick_look.py --servo-scale s (docs/results.md "Stiffer servos"): K_p x s and
    K_d x sqrt(s) on the arm servos only, so K_d / sqrt(K_p) (the damping ratio at fixed inertia) holds."""
    tool = _tool("carry_quick_look")
    cfg = MA.ManipConfig(task="carry")
    plain, stiff = MA.task_cell(0, cfg, 1.0), tool.stiffen(MA.task_cell(0, cfg, 1.0), 4.0)
    act, legs = plain.robot.idx.ctrl_arm, np.setdiff1d(np.arange(plain.robot.model.nu), plain.robot.idx.ctrl_arm)
    a, b = plain.robot.model, stiff.robot.model
    np.testing.assert_allclose(b.actuator_gainprm[act, 0], 4 * a.actuator_gainprm[act, 0])
    np.testing.assert_allclose(-b.actuator_biasprm[act, 1], b.actuator_gainprm[act, 0])  # still a position servo
    np.testing.assert_allclose(b.actuator_biasprm[act, 2] / np.sqrt(b.actuator_gainprm[act, 0]),
                               a.actuator_biasprm[act, 2] / np.sqrt(a.actuator_gainprm[act, 0]))
    np.testing.assert_array_equal(b.actuator_gainprm[legs], a.actuator_gainprm[legs])


def test_the_pick_quick_look_measures_the_closest_approach_in_the_heading_frame():
    """tools/pick_quick_look.py (docs/results.md "Why picks miss"): a box 2 cm under the still hand is
    missed by 2 cm with the hand above it, and the line says the trial's outcome."""
    tool = _tool("pick_quick_look")
    cell = MA.task_cell(0, MA.ManipConfig(task="pick"), 1.0)
    m, d = _standing(cell)
    load = d.xpos[m.body(C.PROP_GRASP_BODY).id]
    rec = {"qpos": np.repeat(d.qpos[None], 50, axis=0), "valid": np.ones(50, bool),
           "task": {"point": (load - [0.0, 0.0, 0.02]).tolist(), "time": 0.5, "grasp_s": None}}
    rec["qvel"] = np.zeros((50, m.nv))
    picked, closest, err, share, line = tool.trial_line(rec, m)
    assert not picked and np.isclose(closest, 0.02) and line.startswith("missed") and np.allclose(err, [0, 0, 0.02])
    assert share == 0.0  # a body at rest asks nothing of the arm
    right = np.array([m.jnt_dofadr[m.joint(f"sl_right_joint_{k}").id] for k in range(1, 8)])
    qvel = np.zeros(m.nv)
    qvel[0] = 1.0  # the pelvis moving forward at 1 m/s carries the hand at 1 m/s
    need, can = tool.hold_still(m, d.qpos, qvel, right)
    assert np.isclose(need, 1.0) and 0.3 < can < 3.0
    assert "hand error [0.0, 0.0, 2.0] cm" in line, line


def test_the_touch_quick_look_measures_each_target_in_the_heading_frame():
    """tools/touch_quick_look.py (docs/results.md "Waiting on the target's line"): a target 2 cm above
    the still hand is missed by 2 cm straight down; the reach box's test and its widening."""
    tool = _tool("touch_quick_look")
    cell = MA.task_cell(0, MA.ManipConfig(), 0.0)
    m, d = _standing(cell)
    hand = d.site_xpos[m.site(MA.GRIP["left"]).id]
    rec = {"qpos": np.repeat(d.qpos[None], 50, axis=0), "valid": np.ones(50, bool),
           "task": {"points": [(hand + [0.0, 0.0, 0.02]).tolist()], "times": [0.5], "arms": ["left"]}}
    ((closest, line),) = tool.target_lines(rec, m)
    assert np.isclose(closest, 0.02) and "error [0.0, 0.0, -2.0] cm" in line
    corner = np.array([MA.REACH_BOX["x"][1], MA.REACH_BOX["y"][0], MA.REACH_BOX["z"][0]])
    assert tool.in_box(corner, 1) and not tool.in_box(corner, -1) and not tool.in_box(corner + [0.01, 0, 0], 1)
    assert tool.widened(0.1)["y"] == (MA.REACH_BOX["y"][0] - 0.1, MA.REACH_BOX["y"][1] + 0.1)


def test_the_place_quick_look_takes_the_lead_out_of_the_servo_lag():
    """tools/place_quick_look.py (docs/results.md "Why place misses"): a load body that follows the IK's
    solution 3 steps (0.06 s) late and 3 cm low lags by 0 along the path and 3 cm down at the study's lead,
    by 6 cm back without it; the box's offset from its spot is read in the table's heading frame."""
    tool = _tool("place_quick_look")
    cell = MA.task_cell(0, MA.ManipConfig(task="place"), 1.0)
    m, d = _standing(cell)
    box = d.xpos[m.body(C.PROP_BOX_BODY).id]
    psi = np.pi / 2  # the table's heading: its x is the world's y
    rec = {"qpos": np.repeat(d.qpos[None], 50, axis=0), "valid": np.ones(50, bool),
           "task": {"point": (box - [0.0, 0.10, 0.0]).tolist(), "psi": psi, "time": 0.5, "release_s": 0.6,
                    "late": False, "contact": True}}
    rec["qvel"] = np.zeros((50, m.nv))
    rec["qvel"][:, 2] = 2.0 * 0.02 * np.arange(50)  # the pelvis rising at 2 m/s^2
    rec["qvel"][:, PR.box_adr(m)[1]] = 0.5  # the box moving at 0.5 m/s
    R = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # rot_z(psi)
    cmd = [R @ [0.02 * k, 0.0, 1.0] for k in range(50)]
    trace = [(0.02 * k, cmd[k], cmd[max(k - 3, 0)] + [0.0, 0.0, -0.03], 0.25) for k in range(50)]
    n = tool.trial_numbers(rec, trace, 0.06, m)
    assert n["how"] == "contact" and np.isclose(n["release"], 0.1) and np.allclose(n["box"], [10.0, 0.0, 0.0])
    assert np.isclose(n["lag_x"], 0.0, atol=1e-9) and np.isclose(n["lag_z"], -3.0) and np.isclose(n["at_limit"], 0.25)
    assert np.isclose(n["acc_z"], 2.0) and n["acc_x"] == 0.0 and np.isclose(n["speed"], 0.5)
    assert np.isclose(tool.trial_numbers(rec, trace, 0.0, m)["lag_x"], -6.0)
