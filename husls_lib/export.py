"""Export a trained policy folder as a numpy-only bundle (:mod:`husls_lib.bundle`).

    python -m husls_lib.export --policy data/policies/<name> [--out DIR]

Default ``--out``: ``runs/bundles/<name>``; the shipped bundle of a policy lives in its
folder's ``bundle/`` (published with ``python -m husls_lib.ship bundle runs/bundles/<name>
data/policies/<name>``).
"""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np

from husls_lib import bundle as BU
from husls_lib import commands as CM
from husls_lib import paths as P
from husls_lib import policy_files as PF
from husls_lib.policy_files import read_run
from husls_lib.task import observation_blocks as blocks
from husls_lib.task import observation_size
from husls_lib.writes import folder_lock


def export(policy_dir, out) -> Path:
    """Write ``policy.npz`` + ``policy.json`` for the newest listed checkpoint of ``policy_dir``
    (both replaced together); ``ValueError`` if its run.json and checkpoint disagree."""
    from husls_lib.env import EnvConfig  # first: imports MJX quietly, before brax does

    from brax.training.agents.ppo import checkpoint as ppo_checkpoint  # noqa: I001

    policy_dir = Path(policy_dir)
    run = PF.read_run(policy_dir)
    ckpt, step = PF.listed_checkpoint(policy_dir)
    PF.load_policy(policy_dir)  # verifies the checkpoint's digest and runs a test call
    cfg = json.loads((ckpt / PF.NET_CONFIG).read_text())
    if cfg["observation_size"] != observation_size(run["variant"]):
        raise ValueError(f"{policy_dir}: run.json says variant {run['variant']!r} "
                         f"({observation_size(run['variant'])} observations), its checkpoint takes "
                         f"{cfg['observation_size']}: the folder contradicts itself")
    norm, pol, _ = ppo_checkpoint.load(ckpt.resolve())
    params = pol["params"]
    hidden = sorted(params, key=lambda k: int(k.split("_")[1]))
    arrays = {"obs_mean": np.asarray(norm.mean), "obs_std": np.asarray(norm.std)}
    if not cfg["normalize_observations"]:
        arrays = {"obs_mean": np.zeros_like(arrays["obs_mean"]), "obs_std": np.ones_like(arrays["obs_std"])}
    for i, name in enumerate(hidden):
        arrays[f"W{i}"], arrays[f"b{i}"] = np.asarray(params[name]["kernel"]), np.asarray(params[name]["bias"])
    meta = {"observation_size": cfg["observation_size"], "action_size": cfg["action_size"],
            "observation_blocks": observation_blocks(run["variant"]),
            "action_scale": EnvConfig().action_scale, "action": "ctrl = q_ref(t+1) + action_scale * action",
            "variant": run["variant"], "activation": "tanh", "hidden_layers": [int(arrays[f"b{i}"].shape[0])
                                                                               for i in range(len(hidden) - 1)],
            "source": P.repo_relative(policy_dir), "checkpoint_step": step,
            "checkpoint_sha256": PF.checkpoint_digest(ckpt),
            "command": f"python -m husls_lib.export --policy {P.repo_relative(policy_dir)} --out {P.repo_relative(out)}"}
    out = Path(out)
    with P.staged_writes(out) as stage:
        np.savez(stage / BU.NPZ, **arrays)
        meta["npz_sha256"] = BU.file_digest(stage / BU.NPZ)  # load checks it: a changed weight is refused
        (stage / BU.META).write_text(json.dumps(meta, indent=1))
    BU.load(out)  # what was written loads and validates
    return out


def observation_blocks(variant: str) -> list:
    """[name, size] of the observation's blocks, in order (:data:`husls_lib.task.OBSERVATION_BLOCKS`)."""
    return [[b.name, b.size] for b in blocks(variant)]


@dataclasses.dataclass(frozen=True)
class ExportCommand:
    """Everything ``python -m husls_lib.export`` takes (the CLI and the repeat line derive from it)."""
    policy: str = CM.option(None, "policy folder (data/policies/<name>)", path=True, always=True, required=True)
    out: str | None = CM.option(None, "bundle folder (default runs/bundles/<name>)", path=True)

    def out_dir(self) -> Path:
        return Path(self.out) if self.out else P.RUNS_DIR / "bundles" / Path(self.policy).name

    def validated(self) -> "ExportCommand":

        read_run(self.policy)
        P.check_output(self.out_dir())
        return self

    def command(self) -> str:
        return CM.command("python -m husls_lib.export", self)


def main() -> None:
    """The command line: ``python -m husls_lib.export --help``."""
    CM.run_cli("python -m husls_lib.export", ExportCommand, run_command, CM.summary(__doc__))


def run_command(cmd: ExportCommand) -> Path:
    """Run an :class:`ExportCommand`: write the numpy bundle; returns its folder."""
    cmd = cmd.validated()
    out = P.check_output(cmd.out_dir())
    with folder_lock(out):
        path = export(cmd.policy, out)
    print("bundle ->", path)
    return path


if __name__ == "__main__":
    main()
