"""Quick look at place, trial by trial: how the box comes in over the table, and how far the arm's
servos lag the IK's command on the way (the numbers docs/results.md quotes for why place misses and why
one walker places better than another).

    python tools/place_quick_look.py --walker data/policies/envelope_s6 --seeds 0 1 2 3 [--task place_contact] [--box-weight] [--hover 0.16]

Runs the ``ik`` controller at the study's place settings (``--arm-accel 50 --lead 0.06 --inertia``) and
prints one line per trial: placed or not, the box's distance from its spot at the end (cm), how it was let
go (on the spot, on touching the table, at the deadline) and when (s from the pass time), the box centre's
offset from the spot then (heading frame: x forward, y left, z up; cm) and its speed (m/s), and, over the approach (from 1 s
before the pass time to the release), the servo lag: the load body's realised position ``lead`` s later
minus where the IK's solution puts it now (median x and z, and the lowest z; cm; the lead prediction is
thereby taken out), the IK's own error (median, cm), the share of arm-servo steps at a torque limit and the
pelvis's acceleration RMS (x, z; m/s^2; the world frame, from the recorded velocities).
Then the medians of placed and missed trials. ``--box-weight``: a what-if, the servos' gravity feedforward also
holds the welded box's weight (carry's object is in the arm's own body, so its weight is held already);
``--hover m``: the plan comes in m above the spot (the choice of ``place_high``'s HOVER_HIGH); ``--table-depth m``:
the table top is m deep across the path (as built 0.16 m, narrower than the 0.20 m target circle; ``place_deep``'s
is 0.30 m). Writes nothing.
"""
from __future__ import annotations

import argparse
import functools

import mujoco
import numpy as np

import husls_lib  # noqa: F401  (headless rendering set-up first)
from husls_lib import constants as C
from husls_lib import manipulation as MA
from husls_lib import manipulation_metrics as MM
from husls_lib import props as PR
from husls_lib import quat as Q
from husls_lib.policy_files import load_any


class Traced(MA.TaskController):
    """The study's controller, also logging each step of a place approach: (time s, the load body's
    position in the IK's solution (3,) m, its realised position (3,) m, share of arm servos at a torque limit)."""

    made: list = []  # every instance, newest last (run_task_trial builds the ik one after the locked one)
    box_weight = False  # what-if: the servos' feedforward also holds the welded box's weight (J^T m g at its centre)

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        Traced.made.append(self)

    def reset(self) -> None:
        super().reset()
        self.trace = []

    def targets(self, state):
        out = super().targets(state)
        m, d = self.robot.model, state.data
        if self.box_weight and self.ik and PR.held(m, d):
            b, jac = m.body(C.PROP_BOX_BODY).id, np.zeros((3, m.nv))
            mujoco.mj_jac(m, d, jac, None, d.xipos[b], m.body(C.PROP_GRASP_BODY).id)
            out = out + jac[:, self.robot.idx.qvel_arm].T @ [0.0, 0.0, -m.body_mass[b] * m.opt.gravity[2]] / self.kp
        if self.ik and self.frames and self.plan.done_at is None:
            act = self.robot.idx.ctrl_arm
            limit = np.abs(d.actuator_force[act]) >= 0.999 * np.abs(m.actuator_forcerange[act, 1])
            self.trace.append((state.time, self.config.get_transform_frame_to_world(C.PROP_GRASP_BODY, "body")
                               .translation().copy(), d.xpos[m.body(C.PROP_GRASP_BODY).id].copy(), float(limit.mean())))
        return out


AFTER_S = (0.1, 0.3)  # s after the release: where the box is then (the line's "then")


def trial_numbers(rec: dict, trace: list, lead: float, model) -> dict:
    """The line's numbers of one place trial (cm, s) from its record and :class:`Traced`'s log."""
    info, R = rec["task"], Q.rot_z(rec["task"]["psi"])
    tp, shift = info["time"], int(round(lead / C.CONTROL_DT))
    steps = [k for k, x in enumerate(trace) if x[0] >= tp - 1.0]
    lag = np.array([R.T @ (trace[k + shift][2] - trace[k][1]) for k in steps if k + shift < len(trace)]).reshape(-1, 3)
    qpos, qvel = rec["qpos"][rec["valid"]], rec["qvel"][rec["valid"]]
    i = len(qpos) - 1 if info["release_s"] is None else min(int(round(info["release_s"] / C.CONTROL_DT)) - 1, len(qpos) - 1)
    after = MM.frame_poses(model, qpos[i:], body=C.PROP_BOX_BODY)  # the box from the release on
    box = after[C.PROP_BOX_BODY][0]
    k = [min(int(round(s / C.CONTROL_DT)), len(qpos) - 1 - i) for s in AFTER_S]
    off_at = 100 * (after[C.PROP_BOX_BODY][k] - np.array(info["point"])) @ R  # (len(AFTER_S), 3) cm, heading frame
    below = np.flatnonzero(after[C.PROP_BOX_BODY][:, 2] < info["point"][2] - C.BOX_SIZE)  # its centre under the table top
    t = np.arange(1, len(qpos)) * C.CONTROL_DT + C.CONTROL_DT  # the pelvis's acceleration between records
    acc = np.diff(qvel[:, :3], axis=0) / C.CONTROL_DT
    acc = acc[(t >= tp - 1.0) & (t <= (info["release_s"] or tp + MA.LATEST))]
    return {"how": "contact" if info.get("contact") else "deadline" if info["late"] else "spot",
            "release": (info["release_s"] or np.nan) - tp, "box": 100 * R.T @ (box - np.array(info["point"])),
            "speed": float(np.linalg.norm(qvel[i, PR.box_adr(model)[1]:][:3])),
            "vel": R.T @ qvel[i, PR.box_adr(model)[1]:][:3], "after": off_at,
            "off_table_s": float(below[0] * C.CONTROL_DT) if len(below) else np.nan,
            "tilt_release": float(PR.tilt_deg(after[C.PROP_BOX_BODY + ":R"][0])),
            "tilt_after": float(PR.tilt_deg(after[C.PROP_BOX_BODY + ":R"][:k[-1] + 1]).max()),
            "lag_x": 100 * np.median(lag[:, 0]), "lag_z": 100 * np.median(lag[:, 2]), "lag_zmin": 100 * lag[:, 2].min(),
            "at_limit": float(np.mean([trace[k][3] for k in steps])),
            "acc_x": float(np.sqrt(np.mean(acc[:, 0] ** 2))), "acc_z": float(np.sqrt(np.mean(acc[:, 2] ** 2)))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--walker", required=True, help="laden policy folder")
    ap.add_argument("--seeds", type=int, nargs="+", default=[100, 101, 102, 103])
    ap.add_argument("--task", default="place_contact", choices=[t for t in MA.TASKS if t.startswith("place")])
    ap.add_argument("--lead", type=float, default=0.06, help="s (ManipConfig.lead)")
    ap.add_argument("--box-weight", action="store_true", help="what-if: the servos' feedforward also holds the box's weight")
    ap.add_argument("--hover", type=float, help="m, what-if: the task's plan comes in this high above the spot "
                    f"(TablePlan.hover; place_high's is {MA.HOVER_HIGH:g}, the others' {MA.HOVER:g})")
    ap.add_argument("--table-depth", type=float, help="m, what-if: the table top's depth across the path, centred on "
                    f"the spot as ever (as built {2 * C.TABLE_HALF[1]:g})")
    args = ap.parse_args()
    Traced.box_weight = args.box_weight
    if args.table_depth is not None and not 0.1 <= args.table_depth <= 0.6:
        raise SystemExit(f"--table-depth {args.table_depth!r} m must be in 0.1..0.6")
    tasks = MA.TASKS
    if args.hover is not None and not 0.0 <= args.hover <= 0.3:
        raise SystemExit(f"--hover {args.hover!r} m must be in 0..0.3")
    what_if = {k: v for k, v in (("hover", args.hover), ("half_depth", args.table_depth and args.table_depth / 2))
               if v is not None}
    if what_if:
        task = tasks[args.task]
        MA.TASKS = {**tasks, args.task: task._replace(plan=functools.partial(task.plan, **what_if))}
    cfg = MA.ManipConfig(task=args.task, controller="ik", arm_accel=50.0, lead=args.lead, inertia=True).validated()
    policy, lines = load_any(args.walker), {True: [], False: []}
    MA.TaskController = Traced  # run_task_trial builds the controller it finds here
    try:
        for seed in args.seeds:
            rec = MA.run_task_trial(policy, seed, cfg)
            robot = MA.task_cell(seed, cfg, rec["task"]["object_mass_kg"]).robot
            row = MM.trial_row(rec, robot, cfg, args.walker, seed)
            n = trial_numbers(rec, Traced.made[-1].trace, args.lead, robot.model)
            ok = bool(row["placed"])
            lines[ok].append(n)
            print(f"seed {seed}: {'placed' if ok else 'missed':6s} {row['place_err_cm']:5.1f} cm from the spot, let go "
                  f"({n['how']}) at {n['release']:+.2f} s {np.round(n['box'], 1).tolist()} cm moving {n['speed']:.2f} m/s "
                  f"{np.round(n['vel'], 2).tolist()}, then {np.round(n['after'][:, :2], 1).tolist()} cm, tilting from "
                  f"{n['tilt_release']:.0f} up to {n['tilt_after']:.0f} deg, off the table at {n['off_table_s']:+.2f} s; servo lag x "
                  f"{n['lag_x']:+.1f} z {n['lag_z']:+.1f} (lowest {n['lag_zmin']:+.1f}) cm, IK's own "
                  f"{row['commanded_cm']:.1f} cm, at a torque limit {n['at_limit']:.2f} of the time, pelvis acceleration "
                  f"RMS x {n['acc_x']:.2f} z {n['acc_z']:.2f} m/s^2, object "
                  f"{rec['task']['object_mass_kg']:.2f} kg{'  (fell)' if rec['fell'] else ''}", flush=True)
    finally:
        MA.TaskController, MA.TASKS = Traced.__mro__[1], tasks
        Traced.made.clear()
    for ok, rows in lines.items():
        if rows:
            print(f"{'placed' if ok else 'missed'} {len(rows)}: servo lag x {np.median([r['lag_x'] for r in rows]):+.1f} "
                  f"z {np.median([r['lag_z'] for r in rows]):+.1f} cm, at a torque limit "
                  f"{np.median([r['at_limit'] for r in rows]):.2f}, pelvis acceleration RMS z "
                  f"{np.median([r['acc_z'] for r in rows]):.2f} m/s^2, let go on touching the table in "
                  f"{sum(r['how'] == 'contact' for r in rows)}")


if __name__ == "__main__":
    main()
