"""Bench 1: physics throughput of the training env (env steps/s, physics steps/s).

    python bench/physics_throughput.py [--batches 16 64 256 1024] [--backends native mjx]

Steps the batched env (TrainingWrapper, auto-reset, random actions) after JIT; one env
step = 5 physics steps of 4 ms.
"""
import argparse
import time

import jax
import jax.numpy as jnp

from common import StealMeter, header

from husls_lib.env import EnvConfig, WalkEnv, wrap_for_training


def measure(variant, backend, n, steps):
    env = WalkEnv(EnvConfig(variant=variant, sl_mass=25.0 if variant == "sl" else 19.17, backend=backend))
    w = wrap_for_training(env, 500)
    reset, step = jax.jit(w.reset), jax.jit(w.step)
    s = reset(jax.random.split(jax.random.PRNGKey(0), n))
    t = time.time()
    s = step(s, jnp.zeros((n, 11)))
    s.obs.block_until_ready()
    jit = time.time() - t
    key = jax.random.PRNGKey(1)
    acts = 0.3 * jax.random.uniform(key, (steps, n, 11), minval=-1, maxval=1)
    t = time.time()
    for a in acts:
        s = step(s, a)
    s.obs.block_until_ready()
    sps = n * steps / (time.time() - t)
    return jit, sps, sps * env._substeps


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--batches", type=int, nargs="+", default=[16, 64, 256, 1024])
    p.add_argument("--backends", nargs="+", default=["native", "mjx"])
    p.add_argument("--variants", nargs="+", default=["baseline", "sl"])
    p.add_argument("--steps", type=int, default=40, help="timed env steps per batch")
    args = p.parse_args()
    steal = StealMeter()
    print(header("physics throughput of the training env"))
    print(f"{'variant':<9} {'backend':<7} {'batch':>6} {'JIT s':>6} {'env steps/s':>12} {'physics steps/s':>16}")
    for variant in args.variants:
        for backend in args.backends:
            for n in args.batches:
                jit, sps, phys = measure(variant, backend, n, args.steps)
                print(f"{variant:<9} {backend:<7} {n:>6} {jit:>6.1f} {sps:>12.0f} {phys:>16.0f}", flush=True)
    print(steal.line())


if __name__ == "__main__":
    main()
