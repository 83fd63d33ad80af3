"""The place/pick props (husls_lib.props, build_robot(props=True)): the model, the weld grasp, a box
set down on the table, and the CoM that counts the box only while it is held."""
import mujoco
import numpy as np
import pytest

from husls_lib import balance as B
from husls_lib import constants as C
from husls_lib import manipulation as MA
from husls_lib import manipulation_metrics as MM
from husls_lib import props as PR
from husls_lib import quat as Q
from husls_lib.robot import build_robot


@pytest.fixture(scope="module")
def robot():
    return build_robot("sl", pose="neutral", props=True, sl_mass=25.0)


def _standing(robot, gravity=True):
    m = robot.model
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("stand").id)
    mujoco.mj_forward(m, d)
    return m, d


def test_the_props_come_after_the_robot_and_change_nothing_of_it(robot):
    plain = build_robot("sl", pose="neutral", sl_mass=25.0)
    m, p = robot.model, plain.model
    assert (m.nq, m.nv) == (p.nq + 7, p.nv + 6) and PR.box_adr(m) == (p.nq, p.nv)
    for f in ("qpos_policy", "qvel_policy", "ctrl_policy", "qpos_arm", "qvel_arm", "ctrl_arm"):
        assert np.array_equal(getattr(robot.idx, f), getattr(plain.idx, f)), f
    assert m.body_mass[m.body(C.PROP_TABLE_BODY).id] == 0.0  # in no CoM and no body weight
    assert np.isclose(m.body_mass.sum() - m.body_mass[m.body(C.PROP_BOX_BODY).id], p.body_mass.sum())
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_IMPLICIT and not m.eq_active0[0]
    with pytest.raises(ValueError, match="props need variant 'sl'"):
        build_robot("baseline", props=True)
    with pytest.raises(ValueError, match="full contacts"):
        build_robot("sl", props=True, training=True)
    with pytest.raises(ValueError, match="no props"):
        PR.box_adr(p)
    with pytest.raises(ValueError, match="box mass 5.0 kg"):
        PR.set_box_mass(m, 5.0)


def test_the_grasp_welds_the_box_where_it_is_and_holds_it(robot):
    m, d = _standing(robot)
    PR.set_box_mass(m, 2.0)
    load = m.body(C.PROP_GRASP_BODY).id
    tilted = np.array([[1, 0, 0], [0, np.cos(0.3), -np.sin(0.3)], [0, np.sin(0.3), np.cos(0.3)]])
    PR.set_box(m, d, d.xpos[load] + [0.02, -0.01, -0.03], tilted)
    PR.grasp(m, d)
    rel_p, rel_R = PR.weld_pose(m)
    assert np.allclose(d.xpos[load] + d.xmat[load].reshape(3, 3) @ rel_p, PR.box_pose(m, d)[0])
    mujoco.mj_forward(m, d)
    eq = d.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY
    assert eq.sum() == 6 and np.abs(d.efc_pos[eq]).max() < 1e-9  # no jump when the weld engages
    start = PR.box_pose(m, d)[0]
    for _ in range(150):  # 0.6 s: the unpowered robot sags and tips; the box goes with the hand
        mujoco.mj_step(m, d)
        offset = PR.box_pose(m, d)[0] - (d.xpos[load] + d.xmat[load].reshape(3, 3) @ rel_p)
        assert np.linalg.norm(offset) < 5e-3
    assert np.linalg.norm(PR.box_pose(m, d)[0] - start) > 0.05  # it did move, with the hand
    PR.release(m, d)
    assert not PR.held(m, d)


def test_a_released_box_comes_to_rest_flat_on_the_table(robot):
    m, d = _standing(robot)
    PR.set_box_mass(m, 1.0)
    top = np.array([0.6, -0.9, 0.7])
    PR.set_table(m, top, 0.4)
    assert np.allclose(PR.table_top(m)[0], top) and np.isclose(PR.table_top(m)[1], 0.4)
    PR.set_box(m, d, top + [0.03, 0.02, C.BOX_SIZE / 2 + 0.03], Q.rot_z(0.1))  # 3 cm above the top
    for _ in range(250):
        mujoco.mj_step(m, d)
    pos, R = PR.box_pose(m, d)
    assert PR.on_table(PR.table_top(m), pos, R) and PR.tilt_deg(R) < 1.0
    PR.set_box(m, d, top + [0.5, 0.0, 0.5], np.eye(3))  # beside the table: it falls to the floor
    for _ in range(250):
        mujoco.mj_step(m, d)
    pos, R = PR.box_pose(m, d)
    assert not PR.on_table(PR.table_top(m), pos, R) and abs(pos[2] - C.BOX_SIZE / 2) < 0.01


def test_the_com_counts_the_box_only_while_it_is_held(robot):
    m, d = _standing(robot)
    PR.set_box_mass(m, 2.0)
    PR.set_box(m, d, d.xpos[m.body(C.PROP_GRASP_BODY).id], np.eye(3))
    free = B.estimate(m, d, robot.idx, B.body_weight(m))["com"]
    PR.grasp(m, d)
    held = B.estimate(m, d, robot.idx, B.body_weight(m))["com"]
    masses = m.body_mass.copy()
    masses[m.body(C.PROP_BOX_BODY).id] = 0.0
    assert np.allclose(free, B.whole_body_com(masses, d.xipos))
    assert np.allclose(held, B.whole_body_com(m.body_mass, d.xipos)) and np.linalg.norm(held - free) > 0.005


def test_the_plans_engage_and_let_go_on_their_triggers(robot):
    m, d = _standing(robot)
    load = d.xpos[m.body(C.PROP_GRASP_BODY).id].copy()
    pick = MA.TablePlan(m, True, load + [0, 0, -0.01], 0.0, 1.0)  # the box 1 cm under the hand
    pick.reset(d)
    assert not PR.held(m, d) and pick.targets(1.0 + MA.APPROACH[0] - 0.1, d) == []  # before the approach
    assert not PR.held(m, d)
    pick.targets(1.0 + MA.APPROACH[1] + 0.02, d)
    assert PR.held(m, d) and np.isclose(pick.events["grasp_s"], 1.0 + MA.APPROACH[1] + 0.02)
    far = MA.TablePlan(m, True, load + [0, -0.3, -0.01], 0.0, 1.0)  # out of the hand's 3 cm: missed
    far.reset(d)
    far.targets(1.0 + MA.LATEST + 0.01, d)
    assert not PR.held(m, d) and far.events["grasp_s"] is None
    place = MA.TablePlan(m, False, load + [0.2, -0.2, -0.1], 0.0, 1.0)  # the spot 30 cm away: let go late
    place.reset(d)
    assert PR.held(m, d) and place.events["grasp_s"] == 0.0
    place.targets(1.0, d)
    assert PR.held(m, d)
    place.targets(1.0 + MA.LATEST + 0.01, d)
    assert not PR.held(m, d) and place.events["late"]



@pytest.mark.parametrize("on_contact", [False, True])
def test_place_on_contact_lets_go_when_the_box_touches_the_table(robot, on_contact):
    """``place_contact`` (TablePlan.on_contact): the held box resting on the table top lets go at once,
    30 cm from its spot, not late; plain place holds on until the deadline. table_contact sees it."""
    m, d = _standing(robot)
    load = d.xpos[m.body(C.PROP_GRASP_BODY).id].copy()
    place = MA.TablePlan(m, False, load + [0.2, -0.2, -0.1], 0.0, 1.0, on_contact=on_contact)
    place.reset(d)
    mujoco.mj_forward(m, d)
    assert PR.held(m, d) and not PR.table_contact(m, d)  # the table under the spot, 30 cm away
    box = PR.box_pose(m, d)[0]
    PR.set_table(m, box - [0.0, 0.0, C.BOX_SIZE / 2 - 0.002], 0.0)  # now right under the held box (2 mm in)
    mujoco.mj_forward(m, d)
    assert PR.table_contact(m, d)
    place.targets(1.0 + MA.APPROACH[1] + 0.02, d)
    assert PR.held(m, d) != on_contact and place.events["late"] is False
    assert place.events.get("contact", False) == on_contact
    if on_contact:
        assert np.isclose(place.events["release_s"], 1.0 + MA.APPROACH[1] + 0.02)

def test_place_aims_the_box_centre_and_place_upright_also_turns_it_upright(robot):
    """``place`` asks for the box centre on its spot with the hand as it is (a position target whose
    offset is the weld's at the hand's current orientation); ``place_upright`` also asks for the box
    upright at the table's heading."""
    m, d = _standing(robot)
    spot = d.site_xpos[m.site("site_torso").id] + [0.35, -0.45, -0.25]  # inside the reach box: not clamped
    t = 1.0 + MA.APPROACH[1] + 0.02  # going down onto the spot
    for upright in (False, True):
        plan = MA.TablePlan(m, False, spot, 0.3, 1.0, upright)
        plan.reset(d)
        mujoco.mj_forward(m, d)
        PR.grasp(m, d)
        (goal,) = plan.targets(t, d)
        rel_p, R_rel = PR.weld_pose(m)
        R_load = goal.rot if upright else d.xmat[m.body(C.PROP_GRASP_BODY).id].reshape(3, 3)
        assert (goal.rot is None) == (not upright)
        box, _ = PR.box_pose(m, d)  # down a 45-degree cone: as high as the box is still away sideways
        hover = np.clip(np.linalg.norm((box - spot)[:2]) - MA.GRASP_RADIUS, 0.0, MA.HOVER)
        assert hover == MA.HOVER  # the box is far from its spot: the full hover height
        np.testing.assert_allclose(goal.pos + R_load @ rel_p, spot + [0.0, 0.0, hover], atol=1e-9)
        if upright:
            np.testing.assert_allclose(goal.rot @ R_rel, Q.rot_z(0.3), atol=1e-9)
    assert "place_upright" in MA.TASKS and MA.TASKS["place_upright"].props


@pytest.mark.parametrize("x", MA.TABLE_BOX["x"])
@pytest.mark.parametrize("y", MA.TABLE_BOX["y"])
@pytest.mark.parametrize("z", MA.TABLE_BOX["z"])
def test_a_table_anywhere_in_its_box_clears_the_standing_robot_and_its_carried_box(robot, x, y, z):
    """Walking past a table at its base pose, no part of the robot touches it (a first version put the
    table top at the wrist's height: the locked arms hit it in 10 of 12 pick trials), nor does the box
    the right gripper carries, on the built top or place_deep's; the table top is inside the reach box."""
    assert MA.REACH_BOX["z"][0] <= z and MA.REACH_BOX["y"][0] <= y <= MA.REACH_BOX["y"][1]
    for half in (C.TABLE_HALF[1], MA.DEEP_HALF):
        _clears(robot, np.array([x, -y, z]), half)


def _clears(robot, offset: np.ndarray, half_depth: float) -> None:
    m, d = _standing(robot)
    torso = d.site_xpos[m.site("site_torso").id]
    x, point = offset[0], torso + offset
    PR.set_table(m, point - [0.0, 0.0, C.BOX_SIZE / 2], 0.0, half_depth)
    PR.set_box(m, d, d.xpos[m.body(C.PROP_GRASP_BODY).id], np.eye(3))
    table = m.geom(C.PROP_TABLE_BODY).id
    for dx in np.linspace(-0.6, 0.6, 13):  # the torso passing the table along x
        d.qpos[0] = point[0] - x + dx
        mujoco.mj_forward(m, d)
        touching = [m.geom(c.geom[0] + c.geom[1] - table).name for c in d.contact[:d.ncon] if table in c.geom]
        assert not touching, f"{touching} touch the {2 * half_depth:g} m deep table {dx:+.1f} m from the pass"


def test_hand_gaps_measure_the_holding_hand_against_the_table_top(robot):
    """The gap is the table top's distance from the nearest hand geom: 0 or below when the top is set
    through the gripper, the geometric gap when it sits a known height under the lowest hand geom, and
    capped at ``reach`` when it is far away."""
    m, d = _standing(robot)
    hand = [m.geom(n).id for n in C.PROP_HAND_GEOMS]
    assert all(m.geom_bodyid[g] != 0 and m.geom_contype[m.geom(C.PROP_TABLE_GEOM).id] & m.geom_conaffinity[g]
               for g in hand)  # every hand geom collides with the table top
    grip = d.geom_xpos[m.geom(C.PROP_HAND_GEOMS[1]).id]
    PR.set_table(m, grip + [0.0, 0.0, C.TABLE_HALF[2]], 0.0)  # the top's mid-plane through the gripper base
    assert PR.hand_gaps(m, d.qpos[None])[0] <= 0.0
    PR.set_table(m, [grip[0], grip[1] - 3.0, 0.5], 0.0)
    assert PR.hand_gaps(m, d.qpos[None], reach=0.5)[0] == pytest.approx(0.5)
    # a top under the hand: lowered by 3 cm, the gap grows by 3 cm (to 1 mm: the nearest points shift a little)
    PR.set_table(m, grip - [0.0, 0.0, 0.25], 0.0)
    first = PR.hand_gaps(m, d.qpos[None])[0]
    PR.set_table(m, grip - [0.0, 0.0, 0.28], 0.0)
    gaps = PR.hand_gaps(m, np.repeat(d.qpos[None], 2, axis=0))
    assert 0.0 < first < 0.25 and gaps.shape == (2,) and np.allclose(gaps - first, 0.03, atol=1e-3)


def test_place_high_is_place_contact_with_a_higher_hover(robot):
    """``place_high`` (TablePlan.hover = HOVER_HIGH) shares place's draws; its targets are place_contact's
    with the approach's height and the cone's cap at HOVER_HIGH (into the reach box as ever), and with
    hover = HOVER they are the same."""
    assert MA.task_rng(3, "place_high").uniform() == MA.task_rng(3, "place_contact").uniform()
    m, d = _standing(robot)
    torso = m.site("site_torso").id
    spot = d.site_xpos[torso] + [0.35, -0.45, -0.38]  # a table's height below the torso
    goals = {}
    for hover in (MA.HOVER, MA.HOVER_HIGH, None):
        plan = MA.TablePlan(m, False, spot, 0.3, 1.0, on_contact=True, **({} if hover is None else {"hover": hover}))
        plan.reset(d)
        mujoco.mj_forward(m, d)
        goal = plan._goal(d).pos
        goals[hover] = [plan.targets(t, d)[0].pos for t in (1.0 + MA.APPROACH[0] + 0.02, 1.0 + MA.APPROACH[1] + 0.02)]
    np.testing.assert_array_equal(goals[MA.HOVER], goals[None])  # the default is HOVER: place_contact unchanged
    box, _ = PR.box_pose(m, d)
    far = np.linalg.norm((box - spot)[:2]) - MA.GRASP_RADIUS  # the held box's sideways distance beyond the radius
    for hover in (MA.HOVER, MA.HOVER_HIGH):
        approach, cone = goals[hover]
        np.testing.assert_allclose(approach, MA.in_reach(d, goal + [0.0, 0.0, hover], "right", torso))
        np.testing.assert_allclose(cone, MA.in_reach(d, goal + [0.0, 0.0, min(far, hover)], "right", torso))
    assert far > MA.HOVER and goals[MA.HOVER_HIGH][0][2] > goals[MA.HOVER][0][2] + 0.05  # the change is seen


def test_levelled_lays_the_nearest_face_flat_by_the_least_turn():
    """levelled(R): tilt 0 afterwards, turned by exactly R's tilt (the least turn), its heading kept
    (the up axis's turn has no vertical component); an already-level box is unchanged."""
    rng = np.random.default_rng(0)
    for _ in range(20):
        R = _rot(rng)
        L = PR.levelled(R)
        turn = np.degrees(np.arccos(np.clip((np.trace(L @ R.T) - 1.0) / 2.0, -1.0, 1.0)))
        np.testing.assert_allclose(L @ L.T, np.eye(3), atol=1e-12)
        assert PR.tilt_deg(L) < 1e-4 and turn == pytest.approx(float(PR.tilt_deg(R)), abs=1e-4)  # arccos near 1: ~1e-6 deg
    flat = Q.rot_z(0.7) @ np.array([[1.0, 0, 0], [0, 0, -1.0], [0, 1.0, 0]])  # on its side, turned 0.7 rad
    np.testing.assert_allclose(PR.levelled(flat), flat, atol=1e-12)


def _rot(rng) -> np.ndarray:
    """A random rotation (3, 3) within ~0.5 rad of the identity (Rodrigues)."""
    v = rng.normal(size=3) * 0.5
    th = np.linalg.norm(v)
    K = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]]) / th
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * K @ K


def test_place_level_is_place_high_holding_the_box_level(robot):
    """``place_level`` shares place's draws; its plan's goal puts the box's centre on the spot as place_high's
    does, with an orientation that lays the held box flat by the least turn from its pose now (place_high's
    goal has none)."""
    assert MA.task_rng(3, "place_level").uniform() == MA.task_rng(3, "place_high").uniform()
    m, d = _standing(robot)
    spot = d.site_xpos[m.site("site_torso").id] + [0.35, -0.45, -0.38]
    for level in (False, True):
        plan = MA.TablePlan(m, False, spot, 0.3, 1.0, on_contact=True, hover=MA.HOVER_HIGH, level=level)
        plan.reset(d)
        d.qpos[robot.idx.qpos_arm[-2]] += 0.5  # a right wrist joint turned: the held box now tilts
        mujoco.mj_forward(m, d)
        rel_p, R_rel = PR.weld_pose(m)  # set by the plan's grasp
        goal, R_load = plan._goal(d), d.xmat[m.body(C.PROP_GRASP_BODY).id].reshape(3, 3)
        rot = plan.targets(1.0 + MA.APPROACH[1] + 0.02, d)[0].rot  # the plan's target carries the goal's orientation
        assert (goal.rot is None) != level and (rot is None if goal.rot is None else np.array_equal(rot, goal.rot))
        np.testing.assert_allclose(goal.pos + (R_load if goal.rot is None else goal.rot) @ rel_p, spot, atol=1e-9)
    R_now = R_load @ R_rel  # the held box's orientation now (the weld's)
    assert PR.tilt_deg(goal.rot @ R_rel) < 1e-4 and PR.tilt_deg(R_now) > 1.0  # the change is seen
    np.testing.assert_allclose(goal.rot @ R_rel, PR.levelled(R_now), atol=1e-6)


def test_a_deeper_table_holds_a_box_the_built_one_drops(robot):
    """set_table's half_depth widens the top across the path (its collision bounds with it): a box set down
    0.11 m across from the centre falls off the built top (0.08 m) and rests on a 0.15 m one; table_top
    reports the size and on_table judges by it; the next set_table without it restores the built top."""
    m, d = _standing(robot)
    PR.set_box_mass(m, 1.0)
    top, psi = np.array([0.6, -0.9, 0.7]), 0.4
    across = Q.rot_z(psi) @ [0.0, 0.11, 0.0]  # 0.11 m across the path from the top's centre
    rest = {}
    for half in (C.TABLE_HALF[1], MA.DEEP_HALF):
        PR.set_table(m, top, psi, half)
        assert PR.table_top(m)[2][1] == half and PR.table_top(m)[2][0] == C.TABLE_HALF[0]
        PR.set_box(m, d, top + across + [0.0, 0.0, C.BOX_SIZE / 2 + 0.02], Q.rot_z(psi))
        d.qvel[PR.box_adr(m)[1]:][:6] = 0.0
        for _ in range(250):
            mujoco.mj_step(m, d)
        pos, R = PR.box_pose(m, d)
        rest[half] = (PR.on_table(PR.table_top(m), pos, R), pos[2])
    assert not rest[C.TABLE_HALF[1]][0] and rest[C.TABLE_HALF[1]][1] < top[2] - C.BOX_SIZE  # off the built top
    assert rest[MA.DEEP_HALF][0] and abs(rest[MA.DEEP_HALF][1] - top[2] - C.BOX_SIZE / 2) < 0.01  # on the deep one
    PR.set_table(m, top, psi)
    assert PR.table_top(m)[2][1] == C.TABLE_HALF[1] and m.geom_rbound[m.geom(C.PROP_TABLE_GEOM).id] == pytest.approx(
        float(np.linalg.norm(C.TABLE_HALF)))


def test_place_deep_is_place_high_on_a_deeper_table(robot):
    """``place_deep`` shares place's draws; its plan sets the deeper top under the spot; a place_high plan's
    reset puts the built top back; table_metrics judges a box at rest 9 cm across from its spot by the recorded
    depth (placed on the deep top, over the edge of the built one)."""
    assert MA.task_rng(3, "place_deep").uniform() == MA.task_rng(3, "place_high").uniform()
    m, d = _standing(robot)
    spot = d.site_xpos[m.site("site_torso").id] + [0.35, -0.45, -0.38]
    deep = MA.TablePlan(m, False, spot, 0.3, 1.0, on_contact=True, hover=MA.HOVER_HIGH, half_depth=MA.DEEP_HALF)
    deep.reset(d)
    assert PR.table_top(m)[2][1] == MA.DEEP_HALF and np.allclose(PR.table_top(m)[0], spot - [0, 0, C.BOX_SIZE / 2])
    MA.TablePlan(m, False, spot, 0.3, 1.0, on_contact=True, hover=MA.HOVER_HIGH).reset(d)
    assert PR.table_top(m)[2][1] == C.TABLE_HALF[1]
    draw = MA.TASKS["place_deep"].plan.keywords
    assert draw["half_depth"] == MA.DEEP_HALF and {k: v for k, v in draw.items() if k != "half_depth"} == \
        MA.TASKS["place_high"].plan.keywords
    box = spot + Q.rot_z(0.3) @ [0.0, 0.09, 0.0]
    PR.set_box(m, d, box, Q.rot_z(0.3))
    mujoco.mj_kinematics(m, d)
    info = {"task": "place_deep", "point": spot.tolist(), "psi": 0.3, "time": 1.0, "release_s": 1.0, "late": False,
            "contact": True}
    judged = {half: MM.table_metrics({"task": {**info, **({} if half is None else {"table_half_depth": half})}},
                                     m, d.qpos[None].copy()) for half in (None, MA.DEEP_HALF)}
    assert judged[MA.DEEP_HALF]["placed"] == 1.0 and judged[None]["placed"] == 0.0  # None: a record from before
    assert judged[MA.DEEP_HALF]["place_err_cm"] == pytest.approx(9.0) == judged[None]["place_err_cm"]
