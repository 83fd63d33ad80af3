"""Bench 6: the native backend learns what MJX learns — the same short PPO run on each.

    python bench/learning_equivalence.py [--steps 1228800] [--variant baseline] [--seeds 0 1]

Prints mean episode return and length at matching env steps for both backends and seeds;
the backends should differ by no more than the seeds do.
"""
import argparse
import tempfile

import numpy as np

from common import StealMeter, bench_config, header

from husls_lib import train as T

from husls_lib import policy_files as PF


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--steps", type=int, default=30 * 40960)
    p.add_argument("--variant", default="baseline", choices=["baseline", "sl"])
    p.add_argument("--seeds", type=int, nargs="+", default=[0, 1])
    args = p.parse_args()
    steal = StealMeter()
    print(header(f"learning equivalence: native vs MJX, cpu preset, {args.variant}, {args.steps} steps"))
    logs = {}
    for backend in ("native", "mjx"):
        for seed in args.seeds:
            with tempfile.TemporaryDirectory() as out:
                T.train(T.RunConfig(preset="cpu", train_config=bench_config(), variant=args.variant, out=str(out), seed=seed, steps=args.steps, backend=backend), progress=False)
                logs[backend, seed] = PF.read_log(out)
            print(f"{backend} seed {seed}: final return {logs[backend, seed]['mean_episode_return'][-1]:.1f}",
                  flush=True)
    steps = min(len(v["env_steps"]) for v in logs.values())
    marks = np.unique(np.linspace(0, steps - 1, 6).astype(int))
    print(f"\n{'env steps':>10} " + " ".join(f"{b[:3]}{s}:ret/len".rjust(16) for b, s in logs))
    for i in marks:
        vals = " ".join(f"{v['mean_episode_return'][i]:>9.1f}/{v['mean_episode_length'][i]:<6.1f}" for v in logs.values())
        print(f"{int(next(iter(logs.values()))['env_steps'][i]):>10} {vals}")
    last = {k: v["mean_episode_return"][steps - 1] for k, v in logs.items()}
    seed_spread = max(abs(last["native", a] - last["native", b]) for a in args.seeds for b in args.seeds)
    backend_gap = np.mean([abs(last["native", s] - last["mjx", s]) for s in args.seeds])
    print(f"\nfinal return: mean |native - mjx| per seed {backend_gap:.1f}; native seed spread {seed_spread:.1f}")
    print(steal.line())


if __name__ == "__main__":
    main()
