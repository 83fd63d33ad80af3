"""Per-trial numbers of a loco-manipulation trial (the issue's metrics): task error, success, the object's
steadiness, and (:func:`trial_row`) the study's row with the balance metrics and the hardware limits.

Everything here is computed from a trial's record (:func:`husls_lib.manipulation.run_task_trial`): the
recorded ``qpos`` replayed through the model's kinematics (:func:`frame_poses`), and what the plan logged.
"""
from __future__ import annotations

import mujoco
import numpy as np

from husls_lib import balance as B
from husls_lib import constants as C
from husls_lib import feasible as FE
from husls_lib import metrics as M
from husls_lib import props as PR
from husls_lib.manipulation import APPROACH, GRIP, LATEST, OBJECT_BODY, TASKS, TOUCH_WINDOW, ManipConfig


def frame_poses(model, qpos: np.ndarray, sites=(), body: str | None = None) -> dict:
    """World positions {site: (T, 3) m} over recorded ``qpos`` (T, nq), and for ``body`` its
    position (T, 3) m and orientation ``body + ":R"`` (T, 3, 3)."""
    data, b = mujoco.MjData(model), None if body is None else model.body(body).id
    out = {name: np.zeros((len(qpos), 3)) for name in sites}
    if body is not None:
        out[body], out[body + ":R"] = np.zeros((len(qpos), 3)), np.zeros((len(qpos), 3, 3))
    for i, q in enumerate(qpos):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        for name in sites:
            out[name][i] = data.site_xpos[model.site(name).id]
        if body is not None:
            out[body][i], out[body + ":R"][i] = data.xpos[b], data.xmat[b].reshape(3, 3)
    return out


def touch_distances(rec: dict, model) -> list[tuple[np.ndarray, np.ndarray]]:
    """Per touch target of a trial: (the times (k,) s of its window's recorded steps, its arm's grip
    distance (k,) m from it then)."""
    qpos, info = rec["qpos"][rec["valid"]], rec["task"]
    pos, t = frame_poses(model, qpos, sites=tuple(GRIP.values())), np.arange(len(qpos)) * C.CONTROL_DT + C.CONTROL_DT
    sel = [(t >= tk + TOUCH_WINDOW[0]) & (t <= tk + TOUCH_WINDOW[1]) for tk in info["times"]]
    return [(t[s], np.linalg.norm(pos[GRIP[arm]][s] - p, axis=1)) for s, p, arm in zip(sel, info["points"], info["arms"])]


def task_metrics(rec: dict, model, cfg: ManipConfig) -> dict:
    """Per-trial task numbers: touch (``touched`` share of targets within ``touch_radius``,
    ``touch_cm`` median closest approach, ``time_to_touch_s`` mean from window start); carry
    (``object_err_cm`` median / ``object_err_p95_cm`` from the smooth path, ``tilt_p95_deg`` of
    the object's grasp-time up axis from vertical, ``object_acc_rms`` m/s^2); place and pick:
    :func:`table_metrics`."""
    qpos = rec["qpos"][rec["valid"]]
    if (TASKS[cfg.task].draws_of or cfg.task) == "touch":
        closest, first = [], []
        for _, dist in touch_distances(rec, model):
            closest.append(float(dist.min()) if len(dist) else np.inf)
            hit = np.flatnonzero(dist <= cfg.touch_radius)
            first.append(hit[0] * C.CONTROL_DT if len(hit) else np.nan)
        closest = np.array(closest)
        return {"touched": float(np.mean(closest <= cfg.touch_radius)), "touch_cm": 100 * float(np.median(closest)),
                "time_to_touch_s": float(np.nanmean(first)) if np.isfinite(first).any() else np.nan}
    if TASKS[cfg.task].props:
        return table_metrics(rec, model, qpos)
    pos = frame_poses(model, qpos, body=OBJECT_BODY)
    p, R = pos[OBJECT_BODY], pos[OBJECT_BODY + ":R"]
    err = np.linalg.norm(p - rec["carry_target"][:len(p)], axis=1)
    up = rec["carry_rot0"].T @ np.array([0.0, 0.0, 1.0])  # the object's axis that was vertical at the grasp
    tilt = np.degrees(np.arccos(np.clip((R @ up)[:, 2], -1, 1)))
    acc = M.acceleration(p, C.CONTROL_DT)
    return {"object_err_cm": 100 * float(np.median(err)), "object_err_p95_cm": 100 * float(np.percentile(err, 95)),
            "tilt_p95_deg": float(np.percentile(tilt, 95)),
            "object_acc_rms": float(np.sqrt(np.mean(np.sum(acc ** 2, axis=1)))) if len(acc) else np.nan}


def table_metrics(rec: dict, model, qpos: np.ndarray) -> dict:
    """Place: ``placed`` (let go before LATEST, within GRASP_RADIUS of the spot or on contact, and at the
    end the box's centre within 10 cm of it, flat and at rest on the table), ``place_err_cm`` (the box
    centre's horizontal distance from its spot at the end), ``tilt_end_deg``, ``late`` (let go at LATEST),
    ``on_table``, ``contact`` (``place_contact``: let go on touching the table).
    Pick: ``picked`` (grasped, and at the end the box is off the table and 10 cm or more from where
    it lay), ``pick_cm`` (the load body's closest approach to the box centre from APPROACH[1] to
    LATEST; NaN if the trial ended before). Both: ``time_s`` (s from the pass time to letting go / grasping),
    ``hand_table_s`` (s the holding hand spent touching the table top, :func:`husls_lib.props.hand_gaps`)."""
    info = rec["task"]
    point, tp = np.array(info["point"]), info["time"]
    table = PR.set_table_under(model, point, info["psi"], info.get("table_half_depth", C.TABLE_HALF[1]))  # this trial's
    touching = C.CONTROL_DT * float(np.sum(PR.hand_gaps(model, qpos) <= 1e-3))
    box = frame_poses(model, qpos, body=C.PROP_BOX_BODY)
    p_end, R_end = box[C.PROP_BOX_BODY][-1], box[C.PROP_BOX_BODY + ":R"][-1]
    on = PR.on_table(table, p_end, R_end)
    moved = float(np.linalg.norm(p_end - point))
    if info["task"] == "pick":
        t = np.arange(len(qpos)) * C.CONTROL_DT + C.CONTROL_DT
        sel = (t >= tp + APPROACH[1]) & (t <= tp + LATEST)
        load = frame_poses(model, qpos[sel], body=C.PROP_GRASP_BODY)[C.PROP_GRASP_BODY]
        grasped = info["grasp_s"] is not None
        return {"picked": float(grasped and not on and moved >= 0.10),
                "pick_cm": 100 * float(np.min(np.linalg.norm(load - point, axis=1))) if len(load) else np.nan,
                "time_s": info["grasp_s"] - tp if grasped else np.nan, "on_table": float(on), "hand_table_s": touching}
    err, let_go = float(np.linalg.norm((p_end - point)[:2])), info["release_s"]
    return {"placed": float(let_go is not None and not info["late"] and on and err <= 0.10), "place_err_cm": 100 * err,
            "tilt_end_deg": float(PR.tilt_deg(R_end)), "late": float(info["late"]), "on_table": float(on),
            **({"contact": float(info["contact"])} if "contact" in info else {}),
            "time_s": let_go - tp if let_go is not None else np.nan, "hand_table_s": touching}


def trial_row(rec: dict, robot, cfg: ManipConfig, policy: str, seed: int) -> dict:
    """One row of the study: the trial's settings, task metrics, balance metrics and limits."""
    model = robot.model
    return {"policy": policy, "seed": seed, "task": cfg.task, "controller": cfg.controller,
            "com_weight": cfg.com_weight, "sl_mass_kg": cfg.sl_mass, "held_load": cfg.held_load,
            **({"arm_accel": cfg.arm_accel} if cfg.arm_accel != FE.ACCEL else {}), **({"lead": cfg.lead} if cfg.lead else {}),
            **({"inertia": True} if cfg.inertia else {}),
            "object_mass_kg": rec["task"]["object_mass_kg"], **task_metrics(rec, model, cfg),
            **M.trial_balance(rec, B.body_weight(model), C.CONTROL_DT), "speed_ratio_peak": float(np.max(rec["speed_ratio_peak"])),
            "speed_violation_steps": int(np.sum(rec["speed_violation_steps"])),
            "arm_torque_ratio_peak": float(np.max(rec["torque_ratio_peak"][robot.idx.ctrl_arm])),
            "arm_saturated_share": float(np.max(rec["torque_violation_steps"][robot.idx.ctrl_arm])
                                         / max(int(np.sum(rec["valid"])), 1)),
            "arm_acc_p95": FE.acceleration_p95(rec["qvel"][rec["valid"]][:, robot.idx.qvel_arm]),
            "commanded_cm": 100 * float(np.nanmedian(rec["commanded_err"])) if np.isfinite(
                rec["commanded_err"]).any() else np.nan,
            "ik_failures": int(rec["ik_failures"])}
