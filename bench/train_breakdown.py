"""Bench 7: where a PPO update's time goes — acting (physics + policy) vs learning (SGD).

    python bench/train_breakdown.py [--steps 327680] [--variant baseline]

Runs our ``cpu`` preset four times in fresh processes, changing only what the learning
costs: 4 epochs per batch (the preset), 1 epoch, 1 epoch with small networks (64, 64), and the
preset with the networks it had before, (512, 256, 128). With ``T(update) = T_act + epochs *
T_epoch`` the first two give the acting time per update and the time of one SGD epoch; the
third shows how much of ``T_act`` is the policy network; the fourth, what the smaller preset
networks gained.
Prints each run's steady env steps/s, the split, and the throughput that would follow if
acting and learning overlapped perfectly on their own cores, and if learning cost nothing —
next to the native bound.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile

from common import StealMeter, bench_config, header, steady_log_sps

RUNS = {  # name -> TrainConfig overrides
    "preset (4 epochs)": {},
    "1 epoch": {"num_updates_per_batch": 1},
    "1 epoch, nets (64, 64)": {"num_updates_per_batch": 1, "policy_layers": (64, 64),
                               "value_layers": (64, 64)},
    "nets (512, 256, 128), the old preset": {"policy_layers": (512, 256, 128),
                                             "value_layers": (512, 256, 128)},
}

def one(name: str, variant: str, steps: int) -> dict:
    from husls_lib import train as T
    from husls_lib import policy_files as PF

    with tempfile.TemporaryDirectory() as out:
        meta = T.train(T.RunConfig(preset="cpu", train_config=bench_config(**RUNS[name]), variant=variant, out=str(out), steps=steps), progress=False)
        log = PF.read_log(out)
    return {"sps": steady_log_sps(log), "first_update_s": meta["time_to_first_update_s"]}

def main():
    p = argparse.ArgumentParser()
    p.add_argument("--steps", type=int, default=8 * 40960, help="env steps per run")
    p.add_argument("--variant", default="baseline", choices=["baseline", "sl"])
    p.add_argument("--one", choices=list(RUNS), help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.one:
        print(json.dumps(one(args.one, args.variant, args.steps)))
        return
    steal = StealMeter()
    print(header(f"PPO update breakdown: cpu preset, {args.variant}, {args.steps} env steps per run"),
          flush=True)
    from husls_lib import train as T

    cfg = T.PRESETS["cpu"]
    per_update = cfg.batch_size * cfg.unroll_length * cfg.num_minibatches  # env steps
    from native_bound import bound_around

    def runs() -> dict:
        res = {}
        for name in RUNS:
            cmd = [sys.executable, __file__, "--one", name, "--variant", args.variant, "--steps", str(args.steps)]
            out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
            res[name] = json.loads(out.strip().splitlines()[-1])
            print(f"{name:<24} {res[name]['sps']:>8.0f} env steps/s  first update "
                  f"{res[name]['first_update_s']:.1f} s", flush=True)
        return res

    res, per_call, before, after, _ = bound_around(runs, args.variant, cfg.num_envs)
    t4, t1, t1s = (per_update / res[n]["sps"] for n in list(RUNS)[:3])
    epochs = cfg.num_updates_per_batch
    t_epoch = (t4 - t1) / (epochs - 1)
    t_act = t1 - t_epoch
    t_phys = per_update / per_call
    print(f"\nper update of {per_update} env steps (preset: {epochs} epochs x {cfg.num_minibatches} minibatches):")
    print(f"  total            {t4:6.2f} s")
    print(f"  acting           {t_act:6.2f} s  (physics alone at the native bound: {t_phys:.2f} s; "
          f"the rest is policy inference, observation/reward/reset in JAX, host-call overhead)")
    print(f"  learning         {epochs * t_epoch:6.2f} s  ({t_epoch:.2f} s per epoch)")
    print(f"  1 epoch, (64, 64) nets: {t1s:.2f} s per update")
    print(f"\nnative bound {per_call:.0f} env steps/s ({os.cpu_count()} threads; mean of {before:.0f} before "
          f"and {after:.0f} after the runs)")
    print(f"preset                      {res['preset (4 epochs)']['sps']:>6.0f} env steps/s = "
          f"{res['preset (4 epochs)']['sps'] / per_call:.0%} of the bound")
    best = per_update / max(t_act, epochs * t_epoch)
    print(f"overlapped, each on its own cores {best:>6.0f} env steps/s = {best / per_call:.0%} of the bound "
          f"(acting and learning run side by side, each as fast as it runs alone on all cores:\n"
          f"  an upper limit that needs idle cores; here both already use all {os.cpu_count()})")
    old = res["nets (512, 256, 128), the old preset"]["sps"]
    print(f"preset / old preset nets (512, 256, 128): {res['preset (4 epochs)']['sps'] / old:.2f}x")
    print(f"learning cost nothing        {per_update / t_act:>6.0f} env steps/s = "
          f"{per_update / t_act / per_call:.0%} of the bound")
    print(steal.line())


if __name__ == "__main__":
    main()
