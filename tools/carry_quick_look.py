"""Quick looks at the carry task on tuning seeds (not the study's): the numbers docs/results.md quotes
for choosing ``--lead`` / ``--inertia`` and for the arm servos' stiffness.

    python tools/carry_quick_look.py --walker data/experiments/envelope_seed0 --seeds 100 101 102 \\
        --lead 0.06 --inertia [--servo-scale 4] [--task carry_repeat] [--controller locked]

Prints one line per seed (the study's row metrics: object acceleration RMS, error, tilt, the share of
steps an arm joint is over its torque limit, falls; the object acceleration's power by band) and the
means, and how much of the acceleration repeats with the gait cycle (from 1 s to 9 s: the share of its power
at the cycle's harmonics, the RMS at the first four, m/s^2, and the RMS of the part that does not repeat).
``--servo-scale s`` multiplies the arm servos' K_p by s and K_d by sqrt(s) (the same damping
ratio): a what-if on the model, not a Gen3 setting. Writes nothing.
"""
from __future__ import annotations

import argparse

import numpy as np

import husls_lib  # noqa: F401  (headless rendering set-up first)
from husls_lib import constants as C
from husls_lib import manipulation as MA
from husls_lib import manipulation_metrics as MM
from husls_lib import metrics as M
from husls_lib.policy_files import load_any

BANDS = (0.0, 1.0, 4.0, 8.0, 25.1)  # Hz, as notebook 07
KEYS = ("object_acc_rms", "object_err_cm", "tilt_p95_deg", "arm_saturated_share", "fell")


def repeating(acc: np.ndarray, n: int) -> tuple[float, list, float]:
    """The object's acceleration (T, 3) m/s^2 from 1 s to 9 s (whole gait cycles of ``n`` steps): the share of
    its power at the cycle's harmonics, the RMS at harmonics 1-4 and the RMS of the rest (the part that does not repeat)."""
    a = acc[50:50 + (400 // n) * n]
    a = a - a.mean(axis=0)
    P = 2 * np.sum(np.abs(np.fft.rfft(a, axis=0) / len(a)) ** 2, axis=1)  # power per frequency bin (m/s^2)^2
    cycles = len(a) // n
    harm = P[cycles::cycles]
    return float(harm.sum() / P.sum()), np.sqrt(harm[:4]).round(2).tolist(), float(np.sqrt(max(P.sum() - harm.sum(), 0.0)))


def stiffen(cell, scale: float):
    """The cell with its arm servos' K_p x scale and K_d x sqrt(scale)."""
    m, act = cell.robot.model, cell.robot.idx.ctrl_arm
    m.actuator_gainprm[act, 0] *= scale
    m.actuator_biasprm[act, 1] *= scale
    m.actuator_biasprm[act, 2] *= np.sqrt(scale)
    return cell


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--walker", required=True, help="laden policy folder")
    ap.add_argument("--seeds", type=int, nargs="+", default=[100, 101, 102])
    ap.add_argument("--lead", type=float, default=0.0, help="s (ManipConfig.lead)")
    ap.add_argument("--inertia", action="store_true", help="ManipConfig.inertia")
    ap.add_argument("--arm-accel", type=float, default=50.0, help="rad/s^2 (ManipConfig.arm_accel)")
    ap.add_argument("--servo-scale", type=float, default=1.0, help="K_p x s, K_d x sqrt(s)")
    ap.add_argument("--task", default="carry", choices=["carry", "carry_repeat"])
    ap.add_argument("--controller", default="ik", choices=["ik", "locked"])
    args = ap.parse_args()
    if not (np.isfinite(args.servo_scale) and 0.1 <= args.servo_scale <= 100):
        raise SystemExit(f"--servo-scale {args.servo_scale!r} must be in 0.1..100")
    policy = load_any(args.walker)
    cfg = MA.ManipConfig(task=args.task, controller=args.controller, arm_accel=args.arm_accel, lead=args.lead,
                         inertia=args.inertia).validated()
    if args.servo_scale != 1.0:
        plain = MA.task_cell
        MA.task_cell = lambda seed, c, mass: stiffen(plain(seed, c, mass), args.servo_scale)
    rows = []
    for seed in args.seeds:
        rec = MA.run_task_trial(policy, seed, cfg)
        robot = MA.task_cell(seed, cfg, rec["task"]["object_mass_kg"]).robot
        row = MM.trial_row(rec, robot, cfg, args.walker, seed)
        pos = MM.frame_poses(robot.model, rec["qpos"][rec["valid"]], body=MA.OBJECT_BODY)[MA.OBJECT_BODY]
        acc = M.acceleration(pos, C.CONTROL_DT)
        share = M.band_power(acc[25:], C.CONTROL_DT, BANDS)  # from 0.5 s on
        rep, harm, rest = repeating(acc, MA.load_default().n_frames)
        rows.append([row[k] for k in KEYS])
        print(f"seed {seed}: " + ", ".join(f"{k} {row[k]:.3g}" for k in KEYS)
              + f"; power by band {np.round(share, 3).tolist()} ({BANDS} Hz); repeating {rep:.2f}, RMS at the cycle's "
              f"harmonics 1-4 {harm}, the rest {rest:.2f}", flush=True)
    print("mean: " + ", ".join(f"{k} {v:.3g}" for k, v in zip(KEYS, np.mean(rows, axis=0))))


if __name__ == "__main__":
    main()
