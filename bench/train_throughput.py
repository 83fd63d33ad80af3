"""Benches 2-4: PPO training throughput of our ``cpu`` preset, side by side with MuJoCo
Playground's ``H1JoystickGaitTracking`` (brax PPO, MJX) in the same run, and as a fraction
of the native-MuJoCo bound.

    pip install -r bench/requirements.txt        # adds the `playground` package
    python bench/train_throughput.py [--steps 1228800] [--variant baseline] [--skip-playground]

Figures: time from ``train()`` start to the first update, steady env steps/s (after JIT and
brax's re-compile at its second epoch), peak RSS. A third run, ``floor``, is brax PPO with our
preset's settings on a trivial env of our observation/action sizes (no physics): brax's own
time to the first update on this machine, and its learning-only throughput. Playground runs with its own tuned PPO
config, scaled to our batch (512 envs, same unroll/minibatch sizes) and a bounded step
budget; its menagerie path points at the installed ``unitree_h1`` asset package (no network).
"""
import argparse
import json
import os
import tempfile
import time
from pathlib import Path


from common import PPOTimer, StealMeter, bench_config, header, peak_rss_gib, steady_log_sps


def ours(variant: str, steps: int, backend: str) -> dict:
    from husls_lib import train as T
    from husls_lib import policy_files as PF

    with tempfile.TemporaryDirectory() as out:
        t = time.time()
        meta = T.train(T.RunConfig(preset="cpu", train_config=bench_config(), variant=variant, out=str(out), steps=steps, backend=backend), progress=False)
        wall = time.time() - t
        log = PF.read_log(out)
    return {"first_update_s": meta["time_to_first_update_s"], "sps": steady_log_sps(log),
            "wall_s": wall, "rss_gib": peak_rss_gib()}


def playground(steps: int, num_envs: int = 512) -> dict:
    import functools

    from brax.training.agents.ppo import networks as ppo_networks
    from brax.training.agents.ppo import train as ppo
    from mujoco_playground import locomotion, wrapper
    from mujoco_playground._src import mjx_env
    from mujoco_playground.config import locomotion_params

    from husls_lib.robot import h1_asset_dir

    menagerie = Path(tempfile.mkdtemp()) / "mujoco_menagerie"
    menagerie.mkdir()
    (menagerie / "unitree_h1").symlink_to(h1_asset_dir())
    mjx_env.MENAGERIE_PATH = menagerie  # no download: the installed asset package
    name = "H1JoystickGaitTracking"
    env = locomotion.load(name)
    kw = locomotion_params.brax_ppo_config(name).to_dict()
    kw.update(num_envs=num_envs, num_timesteps=steps, num_evals=1, batch_size=256, num_minibatches=8,
              unroll_length=20)
    factory = functools.partial(ppo_networks.make_ppo_networks, **kw.pop("network_factory", {}))
    kw.pop("num_resets_per_eval", None)
    timer = PPOTimer()
    ppo.train(environment=env, wrap_env_fn=wrapper.wrap_for_brax_training, network_factory=factory,
              progress_fn=timer, run_evals=False, log_training_metrics=True,
              training_metrics_steps=256 * 20 * 8, seed=0, **kw)
    return {"first_update_s": timer.first_update_s(), "sps": timer.steady_sps(),
            "wall_s": time.time() - timer.t0, "rss_gib": peak_rss_gib(),
            "substeps": int(round(env.dt / env.sim_dt))}


def floor(variant: str, steps: int) -> dict:
    """brax PPO, our preset, on a trivial env (a few operations per step; episodes of 20 steps,
    so that brax logs episode metrics after every update as it does for ours)."""
    import jax
    import jax.numpy as jnp
    from brax.training.agents.ppo import train as ppo

    from husls_lib import train as T

    class Trivial(T.NoEvalEnv):  # its reset, plus a step
        def step(self, state, action):
            obs = state.obs.at[:11].add(action) * 0.9
            t = state.pipeline_state + 1.0
            return state.replace(pipeline_state=t, obs=obs, reward=-jnp.sum(action ** 2),
                                 done=(t % 20 == 0).astype(jnp.float32))

    cfg = bench_config(num_timesteps=steps)
    timer = PPOTimer()
    ppo.train(environment=Trivial(59 if variant == "baseline" else 88, 11), num_timesteps=steps,
              **T.ppo_settings(cfg), num_evals=2, run_evals=False, log_training_metrics=True,
              progress_fn=timer,
              training_metrics_steps=cfg.batch_size * cfg.unroll_length * cfg.num_minibatches)
    return {"first_update_s": timer.first_update_s(), "sps": timer.steady_sps(),
            "wall_s": time.time() - timer.t0, "rss_gib": peak_rss_gib(), "jax": jax.__version__}


def _one(which: str, args) -> dict:
    """Run one side in a fresh process (so peak RSS and JIT caches are its own)."""
    import subprocess
    import sys

    cmd = [sys.executable, __file__, "--one", which, "--steps", str(args.steps), "--variant", args.variant,
           "--backend", args.backend]
    out = subprocess.run(cmd, capture_output=True, text=True, check=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main():
    p = argparse.ArgumentParser()
    p.add_argument("--steps", type=int, default=10 * 40960, help="env steps per run")
    p.add_argument("--variant", default="baseline", choices=["baseline", "sl"])
    p.add_argument("--backend", default="native", choices=["native", "mjx"])
    p.add_argument("--skip-playground", action="store_true")
    p.add_argument("--skip-floor", action="store_true")
    p.add_argument("--one", choices=["ours", "playground", "floor"], help=argparse.SUPPRESS)
    args = p.parse_args()
    if args.one:
        r = {"ours": lambda: ours(args.variant, args.steps, args.backend),
             "playground": lambda: playground(args.steps),
             "floor": lambda: floor(args.variant, args.steps)}[args.one]()
        print(json.dumps(r))
        return
    steal = StealMeter()
    print(header(f"PPO training throughput: ours (cpu preset, {args.variant}, {args.backend}) "
                 f"vs Playground H1JoystickGaitTracking; {args.steps} env steps each"), flush=True)
    from native_bound import bound_around

    mine, per_call, before, after, long = bound_around(lambda: _one("ours", args), args.variant, 512)
    rows = {"ours": mine}
    print("ours", json.dumps(rows["ours"]), flush=True)
    if not args.skip_playground:
        rows["playground"] = _one("playground", args)
        print("playground", json.dumps(rows["playground"]), flush=True)
    if not args.skip_floor:
        rows["floor"] = _one("floor", args)
        print("floor", json.dumps(rows["floor"]), flush=True)
    print(f"\n{'run':<11} {'first update s':>14} {'env steps/s':>12} {'peak RSS GiB':>13}")
    for k, r in rows.items():
        print(f"{k:<11} {r['first_update_s']:>14.1f} {r['sps']:>12.0f} {r['rss_gib']:>13.2f}")
    print(f"native bound (rollout alone, {args.variant}, 512 envs, {os.cpu_count()} threads): {per_call:.0f} "
          f"env steps/s per control-step call "
          f"(mean of {before:.0f} before and {after:.0f} after ours), {long:.0f} in one long rollout")
    o = rows["ours"]["sps"]
    if "playground" in rows:
        print(f"ours / Playground = {o / rows['playground']['sps']:.2f}x   (goal >= 6x)")
    print(f"ours / native bound = {o / per_call:.0%}   (goal >= 75%)")
    print(f"first update after {rows['ours']['first_update_s']:.1f} s   (goal <= 10 s)")
    if "floor" in rows:
        f = rows["floor"]
        print(f"brax PPO floor (same preset, trivial env): first update after {f['first_update_s']:.1f} s, "
              f"{f['sps']:.0f} env steps/s with learning alone; ours - floor = "
              f"{rows['ours']['first_update_s'] - f['first_update_s']:.1f} s")
        # acting (at best the bound) and learning (at best the floor) take turns on the cores
        serial = 1.0 / (1.0 / per_call + 1.0 / f["sps"])
        print(f"serial ceiling 1/(1/bound + 1/floor) = {serial:.0f} env steps/s = {serial / per_call:.0%} "
              f"of the bound; ours = {o / serial:.0%} of it")
    print(steal.line())


if __name__ == "__main__":
    main()
