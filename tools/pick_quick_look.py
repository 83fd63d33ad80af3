"""Quick look at pick, trial by trial: where the hand is when it comes closest to the box (the numbers
docs/results.md quotes for why picks miss).

    python tools/pick_quick_look.py --walker data/policies/envelope --seeds 100 101 102 103 [--lead 0.06]

Runs the ``ik`` controller at the best pick settings of the studies (``--arm-accel 50``, no lead unless
given) and prints one line per trial: picked or not, the load body's closest approach to the box (cm) and
when (s from the pass time), the hand's heading-frame error then (x forward, y left, z up; cm), the box's
heading-frame offset from the torso then (cm), and when the box came inside the reach box's front edge
(the hand's goal is clamped to it before). Writes nothing.
"""
from __future__ import annotations

import argparse

import mujoco
import numpy as np

import husls_lib  # noqa: F401  (headless rendering set-up first)
from husls_lib import constants as C
from husls_lib import feasible as FE
from husls_lib import manipulation as MA
from husls_lib import manipulation_metrics as MM
from husls_lib import quat as Q
from husls_lib.policy_files import load_any


def hold_still(model, qpos: np.ndarray, qvel: np.ndarray, arm_dofs: np.ndarray) -> tuple[float, float]:
    """(m/s the load body moves with the arms frozen, the fastest the right arm can move it the opposite
    way within Gen3's joint speeds): holding the hand still in the world takes the first of the second."""
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    jac = np.zeros((3, model.nv))
    mujoco.mj_jacBody(model, data, jac, None, model.body(C.PROP_GRASP_BODY).id)
    rest = np.setdiff1d(np.arange(model.nv), arm_dofs)
    carried = jac[:, rest] @ qvel[rest]  # what the walking body does to the hand
    if not np.linalg.norm(carried) > 0:
        return 0.0, np.inf
    return float(np.linalg.norm(carried)), FE.speed_along(jac[:, arm_dofs], -carried, C.GEN3_SPEED_LIMITS)


def trial_line(rec: dict, model) -> tuple[bool, float, np.ndarray, float, str]:
    """(picked, closest approach in m, the hand's heading-frame error (3,) m then, the share of the arm's
    speed that way that holding the hand still there takes (:func:`hold_still`), the printed line) of one
    pick trial."""
    qpos, info = rec["qpos"][rec["valid"]], rec["task"]
    point, tp = np.array(info["point"]), info["time"]
    t = np.arange(len(qpos)) * C.CONTROL_DT + C.CONTROL_DT
    sel = np.flatnonzero((t >= tp + MA.APPROACH[1]) & (t <= tp + MA.LATEST))
    pos = MM.frame_poses(model, qpos[sel], sites=("site_torso",), body=C.PROP_GRASP_BODY)
    gap = pos[C.PROP_GRASP_BODY] - point
    j = int(np.argmin(np.linalg.norm(gap, axis=1)))
    R = Q.rot_z(Q.heading(qpos[sel[j]]))
    off = np.array([Q.rot_z(Q.heading(qpos[i])).T @ (point - s) for i, s in zip(sel, pos["site_torso"])])
    inside = np.flatnonzero(off[:, 0] <= MA.REACH_BOX["x"][1])
    enters = f"{t[sel[inside[0]]] - tp:+.2f} s" if len(inside) else "never"
    picked = info["grasp_s"] is not None
    d, err = float(np.linalg.norm(gap[j])), R.T @ gap[j]
    right = np.array([model.jnt_dofadr[model.joint(f"sl_right_joint_{k}").id] for k in range(1, 8)])
    need, can = hold_still(model, qpos[sel[j]], rec["qvel"][rec["valid"]][sel[j]], right)
    return picked, d, err, need / can, (f"{'picked' if picked else 'missed':6s} closest {100 * d:5.1f} cm at {t[sel[j]] - tp:+.2f} s, "
                       f"hand error {np.round(100 * R.T @ gap[j], 1).tolist()} cm, box at "
                       f"{np.round(100 * off[j]).tolist()} cm from the torso, inside the front edge from {enters}; "
                       f"holding the hand still there takes {need:.2f} of the arm's {can:.2f} m/s that way")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--walker", required=True, help="laden policy folder")
    ap.add_argument("--seeds", type=int, nargs="+", default=[100, 101, 102, 103])
    ap.add_argument("--lead", type=float, default=0.0, help="s (ManipConfig.lead)")
    args = ap.parse_args()
    cfg = MA.ManipConfig(task="pick", controller="ik", arm_accel=50.0, lead=args.lead).validated()
    policy, picked, closest, errs, shares = load_any(args.walker), [], [], [], []
    for seed in args.seeds:
        rec = MA.run_task_trial(policy, seed, cfg)
        ok, d, err, share, line = trial_line(rec, MA.task_cell(seed, cfg, rec["task"]["object_mass_kg"]).robot.model)
        picked.append(ok)
        closest.append(d)
        errs.append(err)
        shares.append(share)
        print(f"seed {seed}: {line}{'  (fell)' if rec['fell'] else ''}", flush=True)
    print(f"picked {sum(picked)} of {len(picked)}; closest approach median {100 * np.median(closest):.1f} cm; "
          f"holding the hand still there takes more than the arm's speed in {int(np.sum(np.array(shares) > 1))} "
          f"(median {np.median(shares):.2f} of it)")
    miss = np.array([e for e, ok in zip(errs, picked) if not ok]).reshape(-1, 3)
    if len(miss):
        largest = np.bincount(np.argmax(np.abs(miss), axis=1), minlength=3)
        print(f"misses: the hand above the box in {int(np.sum(miss[:, 2] > 0))} of {len(miss)} (median "
              f"{100 * np.median(miss[:, 2]):.1f} cm); the largest error along x / y / z in "
              f"{' / '.join(map(str, largest))}")


if __name__ == "__main__":
    main()
