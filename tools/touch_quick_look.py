"""Quick looks at the touch tasks, target by target: the numbers docs/results.md quotes for choosing
``touch_intercept`` (tuning seeds 100-111) and for why its misses miss (the study's seeds 0-4).

    python tools/touch_quick_look.py --walker data/policies/envelope --seeds 100 101 102 103 \\
        --task touch_intercept [--lead 0.06] [--reach-margin 0.1]

Runs the ``ik`` controller at the study's settings (``--arm-accel 50 --lead 0.06 --inertia``) and prints
one line per target: its closest approach (cm), when (s from its pass time), the hand's heading-frame
error then (x forward, y left, z up; cm), the target's heading-frame offset from the torso then (cm) and
the share of its window it was inside the reach box; then the share touched. ``--reach-margin m`` widens
the box the hand's goal is clamped into by m on every side (a what-if: the targets are drawn as before).
Writes nothing.
"""
from __future__ import annotations

import argparse

import numpy as np

import husls_lib  # noqa: F401  (headless rendering set-up first)
from husls_lib import constants as C
from husls_lib import manipulation as MA
from husls_lib import manipulation_metrics as MM
from husls_lib import quat as Q
from husls_lib.policy_files import load_any


def widened(margin: float) -> dict:
    """:data:`husls_lib.manipulation.REACH_BOX` with every side moved out by ``margin`` m."""
    return {k: (lo - margin, hi + margin) for k, (lo, hi) in MA.REACH_BOX.items()}


def in_box(off: np.ndarray, side: int) -> bool:
    """Whether a heading-frame offset (3,) m lies in the reach box on the arm's side (``side`` +1 left)."""
    return all(lo <= v <= hi for v, (lo, hi) in zip((off[0], side * off[1], off[2]), MA.REACH_BOX.values()))


def target_lines(rec: dict, model) -> list[tuple[float, str]]:
    """Per target of a touch trial: (closest approach in m, the printed line)."""
    qpos, info = rec["qpos"][rec["valid"]], rec["task"]
    pos = MM.frame_poses(model, qpos, sites=tuple(MA.GRIP.values()) + ("site_torso",))
    out = []
    for (tw, dist), p, tk, arm in zip(MM.touch_distances(rec, model), np.array(info["points"]), info["times"], info["arms"]):
        idx = np.round(tw / C.CONTROL_DT).astype(int) - 1  # the window's recorded steps
        j = idx[np.argmin(dist)]
        R = Q.rot_z(Q.heading(qpos[j]))
        side = 1 if arm == "left" else -1
        share = np.mean([in_box(R.T @ (p - pos["site_torso"][i]), side) for i in idx])
        out.append((float(dist.min()), f"{arm:5s} closest {100 * dist.min():5.1f} cm at {tw[np.argmin(dist)] - tk:+.2f} s, error "
                    f"{np.round(100 * R.T @ (pos[MA.GRIP[arm]][j] - p), 1).tolist()} cm, target at "
                    f"{np.round(100 * R.T @ (p - pos['site_torso'][j])).tolist()} cm, in the box {share:.2f} of its window"))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--walker", required=True, help="laden policy folder")
    ap.add_argument("--seeds", type=int, nargs="+", default=[100, 101, 102, 103])
    ap.add_argument("--task", default="touch_intercept", choices=["touch", "touch_intercept"])
    ap.add_argument("--lead", type=float, default=0.06, help="s (ManipConfig.lead)")
    ap.add_argument("--reach-margin", type=float, default=0.0, help="m added to every side of the goal's clamp box")
    args = ap.parse_args()
    if not (np.isfinite(args.reach_margin) and 0 <= args.reach_margin <= 0.2):
        raise SystemExit(f"--reach-margin {args.reach_margin!r} must be in 0..0.2 m")
    cfg = MA.ManipConfig(task=args.task, controller="ik", arm_accel=50.0, lead=args.lead, inertia=True).validated()
    if args.reach_margin:
        box, plain = widened(args.reach_margin), MA.in_reach

        def clamp(data, point, arm, torso):
            saved = dict(MA.REACH_BOX)
            MA.REACH_BOX.update(box)
            try:
                return plain(data, point, arm, torso)
            finally:
                MA.REACH_BOX.update(saved)
        MA.in_reach = clamp  # the goal's clamp only: draw_touch_plan reads REACH_BOX outside it
    policy, closest = load_any(args.walker), []
    for seed in args.seeds:
        rec = MA.run_task_trial(policy, seed, cfg)
        for d, line in target_lines(rec, MA.task_cell(seed, cfg, 0.0).robot.model):
            closest.append(d)
            print(f"seed {seed} {line}", flush=True)
    closest = np.array(closest)
    print(f"touched {np.sum(closest <= cfg.touch_radius)} of {len(closest)}; median closest approach "
          f"{100 * np.median(closest):.2f} cm")


if __name__ == "__main__":
    main()
