"""The place/pick props of a ``build_robot(props=True)`` model: a table top set beside the path per
trial, a free box, and the weld that is the grasp.

This model's 2F-85 has no finger joints, so a contact grasp cannot be held: the grasp is the weld
fallback. ``grasp`` switches on the weld between the right gripper's load body and the box at the
box's pose of that instant (no jump); ``release`` switches it off and the box is left to the table's
(or the floor's) contacts. The box never collides with the robot (its contact bits, set by
``build_robot(props=True)``), so the arm cannot knock it over; only the table, the floor and
gravity act on a released box.
"""
from __future__ import annotations

import mujoco
import numpy as np

from husls_lib import constants as C


def box_adr(model) -> tuple[int, int]:
    """(qpos, qvel) addresses of the box's free joint (7 and 6 entries)."""
    b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, C.PROP_BOX_BODY)
    if b < 0:
        raise ValueError("the model has no props: build it with build_robot(..., props=True)")
    j = model.body_jntadr[b]
    return int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j])


def _quat(R: np.ndarray) -> np.ndarray:
    q = np.zeros(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, float).ravel())
    return q


def set_table(model, top: np.ndarray, psi: float, half_depth: float = C.TABLE_HALF[1]) -> None:
    """Put the table top's upper face centre at ``top`` (3,) m, turned ``psi`` rad about z, its half-depth
    across the path ``half_depth`` m (the model's geom, its bounding sphere and box with it; as built unless given)."""
    b, g = model.body(C.PROP_TABLE_BODY).id, model.geom(C.PROP_TABLE_GEOM).id
    model.body_pos[b] = np.asarray(top, float) - [0.0, 0.0, C.TABLE_HALF[2]]
    model.body_quat[b] = [np.cos(psi / 2), 0.0, 0.0, np.sin(psi / 2)]
    half = np.array([C.TABLE_HALF[0], half_depth, C.TABLE_HALF[2]])
    model.geom_size[g], model.geom_aabb[g] = half, np.r_[0.0, 0.0, 0.0, half]  # the broad phase's bounds too
    model.geom_rbound[g] = float(np.linalg.norm(half))


def set_table_under(model, point: np.ndarray, psi: float, half_depth: float = C.TABLE_HALF[1]) -> tuple:
    """Put the table top where a box resting on it has its centre at ``point`` (3,) m (the top half
    a box edge under it), turned ``psi`` rad, ``half_depth`` m deep each side of it across the path;
    returns :func:`table_top`'s (upper face centre, psi, half-extents) for :func:`on_table`."""
    set_table(model, np.asarray(point, float) - [0.0, 0.0, C.BOX_SIZE / 2], psi, half_depth)
    return table_top(model)


def table_top(model) -> tuple[np.ndarray, float, np.ndarray]:
    """(upper face centre (3,) m, heading rad, half-extents (3,) m: along the path, across, thickness) of the table top."""
    b = model.body(C.PROP_TABLE_BODY).id
    w, _, _, z = model.body_quat[b]
    half = model.geom_size[model.geom(C.PROP_TABLE_GEOM).id].copy()
    return model.body_pos[b] + [0.0, 0.0, half[2]], float(2 * np.arctan2(z, w)), half


def hand_gaps(model, qpos: np.ndarray, reach: float = 0.5) -> np.ndarray:
    """(T,) m: at each pose of ``qpos`` (T, nq) (kinematics only), the smallest distance from the holding
    hand's collision geoms (``C.PROP_HAND_GEOMS``) to the table top where ``model`` has it (<= 0:
    touching or inside it; at most ``reach``)."""
    data, frame = mujoco.MjData(model), np.zeros(6)
    hand, top = [model.geom(n).id for n in C.PROP_HAND_GEOMS], model.geom(C.PROP_TABLE_GEOM).id
    out = np.empty(len(qpos))
    for k, q in enumerate(np.asarray(qpos, float)):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        out[k] = min(mujoco.mj_geomDistance(model, data, g, top, reach, frame) for g in hand)
    return out


def set_box_mass(model, mass: float) -> None:
    """The box's mass (kg) and its solid-cube inertia m a^2 / 6 (a = ``C.BOX_SIZE``)."""
    if not 0 < mass <= C.GEN3_PAYLOAD:
        raise ValueError(f"box mass {mass!r} kg must be in (0, {C.GEN3_PAYLOAD:g}] (Gen3's rated payload)")
    b = model.body(C.PROP_BOX_BODY).id
    model.body_mass[b] = mass
    model.body_inertia[b] = mass * C.BOX_SIZE ** 2 / 6


def set_box(model, data, pos: np.ndarray, R: np.ndarray) -> None:
    """Put the box's centre at ``pos`` (3,) m with orientation ``R`` (3, 3), at rest; updates the
    kinematics of ``data``."""
    qa, va = box_adr(model)
    data.qpos[qa:qa + 3], data.qpos[qa + 3:qa + 7] = pos, _quat(R)
    data.qvel[va:va + 6] = 0.0
    mujoco.mj_kinematics(model, data)


def grasp(model, data) -> None:
    """Weld the box to the load body at their relative pose now (relpose: the box in the load frame)."""
    e, b1, b2 = model.eq(C.PROP_GRASP).id, model.body(C.PROP_GRASP_BODY).id, model.body(C.PROP_BOX_BODY).id
    R1 = data.xmat[b1].reshape(3, 3)
    model.eq_data[e, :3] = 0.0
    model.eq_data[e, 3:6] = R1.T @ (data.xpos[b2] - data.xpos[b1])
    model.eq_data[e, 6:10] = _quat(R1.T @ data.xmat[b2].reshape(3, 3))
    data.eq_active[e] = 1


def weld_pose(model) -> tuple[np.ndarray, np.ndarray]:
    """(position (3,) m, orientation (3, 3)) of the box in the load body's frame while held."""
    e, R = model.eq(C.PROP_GRASP).id, np.zeros(9)
    mujoco.mju_quat2Mat(R, model.eq_data[e, 6:10])
    return model.eq_data[e, 3:6].copy(), R.reshape(3, 3)


def table_contact(model, data) -> bool:
    """Whether the box or the holding hand (``C.PROP_HAND_GEOMS``) touches the table top now: a contact
    of ``data`` within 1 mm (what a wrist force sensor would feel)."""
    top, b = model.geom(C.PROP_TABLE_GEOM).id, model.body(C.PROP_BOX_BODY).id
    mine = set(range(model.body_geomadr[b], model.body_geomadr[b] + model.body_geomnum[b]))
    mine |= {model.geom(n).id for n in C.PROP_HAND_GEOMS}
    return any(c.dist <= 1e-3 and top in (c.geom1, c.geom2) and (c.geom2 if c.geom1 == top else c.geom1) in mine
               for c in data.contact[:data.ncon])


def release(model, data) -> None:
    """Switch the grasp weld off."""
    data.eq_active[model.eq(C.PROP_GRASP).id] = 0


def held(model, data) -> bool:
    """Whether the grasp weld holds the box now."""
    return bool(data.eq_active[model.eq(C.PROP_GRASP).id])


def box_pose(model, data) -> tuple[np.ndarray, np.ndarray]:
    """(centre (3,) m, orientation (3, 3)) of the box."""
    b = model.body(C.PROP_BOX_BODY).id
    return data.xpos[b].copy(), data.xmat[b].reshape(3, 3).copy()


def tilt_deg(R: np.ndarray) -> np.ndarray:
    """deg, the angle of a box's nearest face normal from vertical (0: a face is flat on the table),
    for ``R`` (..., 3, 3)."""
    up = np.abs(np.asarray(R)[..., 2, :]).max(axis=-1)  # the largest |z| of the box's three axes
    return np.degrees(np.arccos(np.clip(up, -1.0, 1.0)))


def levelled(R: np.ndarray) -> np.ndarray:
    """(3, 3): the box orientation ``R`` (3, 3) turned by the least angle (its :func:`tilt_deg`) that
    lays its face nearest to horizontal flat; its heading about vertical is kept."""
    R = np.asarray(R, float)
    k = int(np.argmax(np.abs(R[2])))
    up = R[:, k] * np.sign(R[2, k])  # the box axis nearest to vertical, pointing up
    axis, c = np.cross(up, [0.0, 0.0, 1.0]), float(up[2])
    s = float(np.linalg.norm(axis))
    if s < 1e-12:
        return R.copy()
    K = np.array([[0.0, -axis[2], axis[1]], [axis[2], 0.0, -axis[0]], [-axis[1], axis[0], 0.0]]) / s
    return (np.eye(3) + s * K + (1.0 - c) * K @ K) @ R  # Rodrigues: about up x z by arccos(up_z)


def on_table(table: tuple, pos: np.ndarray, R: np.ndarray, tol: float = 0.01) -> bool:
    """The box (centre ``pos``, orientation ``R``) rests flat on the table top ``table`` (upper face
    centre (3,) m, heading rad, half-extents (3,) m; :func:`table_top`): its centre over the top, half an edge above it
    (within ``tol`` m) and a face within 10 deg of flat."""
    top, psi = np.asarray(table[0]), table[1]
    c, s = np.cos(psi), np.sin(psi)
    dx, dy = np.array([[c, s], [-s, c]]) @ (np.asarray(pos)[:2] - top[:2])
    over = abs(dx) <= table[2][0] and abs(dy) <= table[2][1]
    return bool(over and abs(pos[2] - top[2] - C.BOX_SIZE / 2) <= tol and tilt_deg(R) <= 10.0)
