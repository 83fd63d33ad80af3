"""Bench 4: the native bound — ``mujoco.rollout`` alone on all cores, our training model.

    python bench/native_bound.py [--batch 512] [--variant sl]

Two figures: (a) one call per control step (5 physics steps, states re-issued each call,
as training does), (b) one long call of 100 control steps (pure physics). Env steps/s =
physics steps/s / 5.
"""
import argparse
import os
import time

import mujoco
import mujoco.rollout as mj_rollout
import numpy as np

from common import StealMeter, header

from husls_lib.robot import build_robot


def bound(variant: str = "sl", batch: int = 512, calls: int = 40) -> tuple[float, float]:
    """(env steps/s per control-step call, env steps/s of one long rollout), all cores."""
    robot = build_robot(variant, training=True, site_sensors=True,
                        sl_mass=25.0 if variant == "sl" else None)
    m = robot.model
    nthread = os.cpu_count()
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    d = mujoco.MjData(m)
    d.qpos[:] = robot.stand_qpos()
    s0 = np.empty(mujoco.mj_stateSize(m, spec))
    mujoco.mj_getState(m, d, s0, spec)
    state = np.tile(s0, (batch, 1))
    ctrl = np.tile(robot.stand_ctrl(), (batch, 1, 1))
    datas = [mujoco.MjData(m) for _ in range(nthread)]
    with mj_rollout.Rollout(nthread=nthread) as r:
        r.rollout(m, datas, state, ctrl, nstep=5)
        t = time.time()
        for _ in range(calls):
            out, _ = r.rollout(m, datas, state, ctrl, nstep=5)
            state = out[:, -1].copy()
        per_call = batch * calls / (time.time() - t)
        state = np.tile(s0, (batch, 1))
        t = time.time()
        r.rollout(m, datas, state, ctrl, nstep=500)
        long = batch * 100 / (time.time() - t)
    return per_call, long


def bound_around(run, variant: str = "sl", batch: int = 512):
    """``run()`` between two measurements of the bound (the host's speed drifts by up to ~20 %
    within minutes). Returns (run's result, mean per-call bound, before, after, long rollout)."""
    before, _ = bound(variant, batch)
    result = run()
    after, long = bound(variant, batch)
    return result, (before + after) / 2, before, after, long


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--batch", type=int, default=512)
    p.add_argument("--variant", default="sl", choices=["baseline", "sl"])
    p.add_argument("--calls", type=int, default=40)
    args = p.parse_args()
    steal = StealMeter()
    print(header(f"native bound: mujoco.rollout, {args.variant} training model, batch {args.batch}"))
    per_call, long = bound(args.variant, args.batch, args.calls)
    print(f"threads {os.cpu_count()}")
    print(f"(a) per control step : {per_call:>9.0f} env steps/s  ({5 * per_call:.0f} physics steps/s)")
    print(f"(b) one long rollout : {long:>9.0f} env steps/s  ({5 * long:.0f} physics steps/s)")
    print(steal.line())


if __name__ == "__main__":
    main()
