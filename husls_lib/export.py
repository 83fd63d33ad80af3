"""Export a trained policy folder as a numpy-only bundle (:mod:`husls_lib.bundle`).

    python -m husls_lib.export --policy data/policies/<name> [--out DIR]

Default ``--out``: ``runs/bundles/<name>``; the shipped bundle of a policy lives in its
folder's ``bundle/`` (``--out data/policies/<name>/bundle``).
"""
from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from husls_lib import bundle as BU
from husls_lib import paths as P


def export(policy_dir, out) -> Path:
    """Write ``policy.npz`` + ``policy.json`` for the newest checkpoint of ``policy_dir``."""
    from husls_lib import train as T  # first: imports MJX quietly, before brax does
    from husls_lib.env import EnvConfig

    from brax.training.agents.ppo import checkpoint as ppo_checkpoint  # noqa: I001

    policy_dir = Path(policy_dir)
    ckpt, step = T.latest_checkpoint(policy_dir)
    T.load_policy(policy_dir)  # verifies the checkpoint's digest and runs a test call
    cfg = json.loads((ckpt / T.NET_CONFIG).read_text())
    norm, pol, _ = ppo_checkpoint.load(ckpt.resolve())
    params = pol["params"]
    hidden = sorted(params, key=lambda k: int(k.split("_")[1]))
    arrays = {"obs_mean": np.asarray(norm.mean), "obs_std": np.asarray(norm.std)}
    if not cfg["normalize_observations"]:
        arrays = {"obs_mean": np.zeros_like(arrays["obs_mean"]), "obs_std": np.ones_like(arrays["obs_std"])}
    for i, name in enumerate(hidden):
        arrays[f"W{i}"], arrays[f"b{i}"] = np.asarray(params[name]["kernel"]), np.asarray(params[name]["bias"])
    run = json.loads((policy_dir / T.META_NAME).read_text())
    meta = {"observation_size": cfg["observation_size"], "action_size": cfg["action_size"],
            "observation_blocks": observation_blocks(run["variant"]),
            "action_scale": EnvConfig().action_scale, "action": "ctrl = q_ref(t+1) + action_scale * action",
            "variant": run["variant"], "activation": "tanh", "hidden_layers": [int(arrays[f"b{i}"].shape[0])
                                                                               for i in range(len(hidden) - 1)],
            "source": P.repo_relative(policy_dir), "checkpoint_step": step,
            "checkpoint_sha256": T.checkpoint_digest(ckpt),
            "command": f"python -m husls_lib.export --policy {P.repo_relative(policy_dir)} --out {P.repo_relative(out)}"}
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    np.savez(out / BU.NPZ, **arrays)
    (out / BU.META).write_text(json.dumps(meta, indent=1))
    return out


def observation_blocks(variant: str) -> list:
    """[name, size] of the observation's blocks, in order (:data:`husls_lib.task.OBSERVATION_BLOCKS`)."""
    from husls_lib.task import observation_blocks as blocks

    return [[b.name, b.size] for b in blocks(variant)]


def main() -> None:
    """The command line: ``python -m husls_lib.export --help``."""
    parser = argparse.ArgumentParser(prog="python -m husls_lib.export", description=__doc__.split("\n")[0],
                                     formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    parser.add_argument("--policy", required=True, type=Path, help="policy folder (data/policies/<name>)")
    parser.add_argument("--out", type=Path, default=None, help="bundle folder (default runs/bundles/<name>)")
    args = parser.parse_args()
    if not (args.policy / "run.json").is_file():
        parser.error(f"--policy {str(args.policy)!r} is not a policy folder (no run.json)")
    out = args.out or P.RUNS_DIR / "bundles" / args.policy.name
    try:
        P.check_output(out, quick=False)
        print("bundle ->", export(args.policy, out))
    except (ValueError, FileNotFoundError) as err:
        parser.error(str(err))


if __name__ == "__main__":
    main()
