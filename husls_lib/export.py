"""Export a trained policy folder as a numpy-only bundle (:mod:`husls_lib.bundle`), and as ONNX.

    python -m husls_lib.export --policy data/policies/<name> [--out DIR] [--onnx]

Default ``--out``: ``runs/bundles/<name>``; the shipped bundle of a policy lives in its
folder's ``bundle/`` (published with ``python -m husls_lib.ship bundle runs/bundles/<name>
data/policies/<name>``). ``--onnx`` also writes ``policy.onnx`` beside it (:func:`to_onnx`), built
from the bundle's arrays alone (numpy + onnx; no JAX): input ``obs`` (float32, [batch, n_obs]),
output ``action`` (float32, [batch, 11]), the same maths as :func:`husls_lib.bundle.load`:
``x = (obs - obs_mean) / obs_std``, tanh hidden layers, ``action = tanh(first 11 outputs of the
last layer)``; the control is ``ctrl = q_ref(t+1) + action_scale * action`` (``policy.json``). The
model's metadata records the ``npz_sha256`` of the bundle it was built from.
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
from husls_lib import writes as W
from husls_lib.policy_files import read_run
from husls_lib.task import observation_blocks as blocks
from husls_lib.task import observation_size
from husls_lib.writes import atomic_path, folder_lock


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


ONNX = "policy.onnx"  # beside policy.npz / policy.json
ONNX_OPSET = 17


def to_onnx(bundle_dir, path=None) -> Path:
    """``policy.onnx`` (``path``; default beside the bundle) from the bundle in ``bundle_dir``:
    input ``obs`` [batch, n_obs], output ``action`` [batch, n_act], float32; checked with
    ``onnx.checker``. Numpy and onnx alone."""
    import onnx
    from onnx import TensorProto, helper, numpy_helper

    meta, arrays = BU.read(bundle_dir)
    n_obs, n_act = int(meta["observation_size"]), int(meta["action_size"])
    layers = len(meta["hidden_layers"]) + 1
    init = [numpy_helper.from_array(arrays[k].astype(np.float32), k) for k in ("obs_mean", "obs_std")]
    init += [numpy_helper.from_array(arrays[f"{w}{i}"].astype(np.float32), f"{w}{i}") for i in range(layers) for w in "Wb"]
    init += [numpy_helper.from_array(np.array([0], np.int64), "head_start"),
             numpy_helper.from_array(np.array([n_act], np.int64), "head_end"),
             numpy_helper.from_array(np.array([1], np.int64), "head_axis")]
    nodes = [helper.make_node("Sub", ["obs", "obs_mean"], ["centred"]),
             helper.make_node("Div", ["centred", "obs_std"], ["x0"])]
    for i in range(layers):
        nodes += [helper.make_node("MatMul", [f"x{i}", f"W{i}"], [f"z{i}"]),
                  helper.make_node("Add", [f"z{i}", f"b{i}"], [f"a{i}" if i < layers - 1 else "out"])]
        if i < layers - 1:
            nodes.append(helper.make_node("Tanh", [f"a{i}"], [f"x{i + 1}"]))
    nodes += [helper.make_node("Slice", ["out", "head_start", "head_end", "head_axis"], ["loc"]),
              helper.make_node("Tanh", ["loc"], ["action"])]
    graph = helper.make_graph(nodes, "husls_policy", [helper.make_tensor_value_info("obs", TensorProto.FLOAT, ["batch", n_obs])],
                              [helper.make_tensor_value_info("action", TensorProto.FLOAT, ["batch", n_act])], init)
    model = helper.make_model(graph, opset_imports=[helper.make_opsetid("", ONNX_OPSET)], producer_name="husls_lib")
    model.ir_version = 8  # readable by onnxruntime releases of the last years
    helper.set_model_props(model, {"npz_sha256": meta["npz_sha256"], "variant": meta["variant"],
                                   "action": meta["action"], "action_scale": json.dumps(meta["action_scale"])})
    onnx.checker.check_model(model, full_check=True)
    path = Path(path) if path is not None else Path(bundle_dir) / ONNX
    with atomic_path(path) as tmp:
        tmp.write_bytes(model.SerializeToString())
    return path


def onnx_source_digest(path) -> str:
    """The ``npz_sha256`` a ``policy.onnx`` records (of the bundle it was built from)."""
    import onnx

    try:
        props = {p.key: p.value for p in onnx.load(str(path)).metadata_props}
    except Exception as err:  # onnx raises its own DecodeError types for a corrupt file
        raise ValueError(f"{path} is not a readable ONNX model ({type(err).__name__})") from None
    return props.get("npz_sha256", "")


def onnx_policy(path):
    """``obs -> action`` (numpy float64 in and out) run by onnxruntime from a ``policy.onnx``."""
    import onnxruntime as ort

    session = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])

    def policy(obs):
        x = np.asarray(obs, np.float32)
        a = session.run(["action"], {"obs": x.reshape(-1, x.shape[-1])})[0]
        return a.reshape(*x.shape[:-1], a.shape[-1]).astype(np.float64)
    return policy


def bundle_publication(bundle_dir, policy_dir) -> W.Publication:
    """``ship bundle``: a numpy bundle (validated by :func:`husls_lib.bundle.load`) of the shipped
    policy's own checkpoint, with its ``policy.onnx`` where ``export --onnx`` made one from that
    bundle -> ``<policy_dir>/bundle``."""
    bundle_dir = W.finished_source(bundle_dir, "bundle folder")
    BU.load(bundle_dir)
    meta = W.read_json(bundle_dir / BU.META)
    _, step = PF.listed_checkpoint(policy_dir)
    want = W.read_json(Path(policy_dir) / PF.META_NAME)["checkpoint_sha256"][str(step)]
    if meta.get("checkpoint_sha256") != want:
        raise ValueError(f"{bundle_dir / BU.META} was exported from checkpoint {meta.get('checkpoint_sha256')!r}, "
                         f"{policy_dir} ships {want!r}")
    files = {BU.NPZ: bundle_dir / BU.NPZ, BU.META: bundle_dir / BU.META}
    if (bundle_dir / ONNX).is_file():
        if onnx_source_digest(bundle_dir / ONNX) != meta["npz_sha256"]:
            raise ValueError(f"{bundle_dir / ONNX} was built from another bundle than {bundle_dir / BU.NPZ}")
        files[ONNX] = bundle_dir / ONNX
    return W.Publication(Path(policy_dir) / PF.BUNDLE_DIR, files, whole=True)


def observation_blocks(variant: str) -> list:
    """[name, size] of the observation's blocks, in order (:data:`husls_lib.task.OBSERVATION_BLOCKS`)."""
    return [[b.name, b.size] for b in blocks(variant)]


@dataclasses.dataclass(frozen=True)
class ExportCommand:
    """Everything ``python -m husls_lib.export`` takes (the CLI and the repeat line derive from it)."""
    policy: str = CM.option(None, "policy folder (data/policies/<name>)", path=True, always=True, required=True)
    out: str | None = CM.option(None, "bundle folder (default runs/bundles/<name>)", path=True)
    onnx: bool = CM.option(False, "also write policy.onnx beside the bundle (obs -> action; onnxruntime runs it)")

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
        if cmd.onnx:
            print("onnx ->", to_onnx(path))
    print("bundle ->", path)
    return path


if __name__ == "__main__":
    main()
