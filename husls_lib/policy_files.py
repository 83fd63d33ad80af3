"""Policy files: a training run's folder (``run.json``, ``log.csv``, ``checkpoints/<step>/``),
checkpoint digests, loading a policy and warm-starting from one.

What evaluate, scenarios, view, export, ship and the notebooks need from a trained policy,
without importing the trainer. Only checkpoints that the run's ``run.json`` lists with their
sha256 load (:func:`listed_checkpoint`); brax and orbax are imported inside the functions that
need them (import time of the modules that only read logs).
"""
from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np

import husls_lib
from husls_lib import bundle as BU
from husls_lib import paths as P
from husls_lib import reward as RW
from husls_lib import writes as W
from husls_lib.task import observation_size

LOG_NAME, META_NAME, CKPT_DIR = "log.csv", "run.json", "checkpoints"
PATCH_DIR = "provenance"  # <run>/provenance/segment_<k>_<step>.patch: a dirty tree's diff to its commit
NET_CONFIG = "ppo_network_config.json"  # written by brax next to each checkpoint
POLICIES_DIR = P.POLICIES_DIR  # shipped policies
LOG_COLUMNS_BASE = ("env_steps", "wall_time_s", "steps_per_s", "mean_episode_return",
                    "mean_episode_length", "curriculum_stage", "mean_sl_mass_kg")


def log_columns() -> tuple:
    """The CSV log's columns: the base ones, one per reward term, the non-finite fraction."""
    return (*LOG_COLUMNS_BASE, *(f"term_{t}" for t in RW.TERMS), "nonfinite_episodes")


def read_run(folder) -> dict:
    """``run.json`` of a policy folder; ``FileNotFoundError``/``ValueError`` naming the file."""
    path = Path(folder) / META_NAME
    if not path.is_file():
        raise FileNotFoundError(f"{str(folder)!r} is not a policy folder (no {META_NAME})")
    try:
        meta = json.loads(path.read_text())
    except (json.JSONDecodeError, UnicodeDecodeError) as err:
        raise ValueError(f"{path} is not valid JSON ({err}); the run's record is damaged") from None
    if not isinstance(meta, dict) or "variant" not in meta:
        raise ValueError(f"{path} names no variant: not a run record of husls_lib.train")
    return meta


def policy_variant(policy_dir) -> str:
    """The variant (``baseline``/``sl``) a policy folder was trained on (its ``run.json``)."""
    return read_run(policy_dir)["variant"]


def complete_checkpoints(run_dir) -> list[tuple[int, Path]]:
    """(env step, path) of every *complete* checkpoint in ``run_dir/checkpoints``, oldest first:
    a folder named by its step holding brax's network config and orbax's metadata. Leftovers of
    an interrupted save (``NNN.orbax-checkpoint-tmp``, an empty or half-written folder) are skipped."""
    ckpts = Path(run_dir) / CKPT_DIR
    out = []
    if ckpts.is_dir():
        for p in ckpts.iterdir():
            if p.is_dir() and p.name.isdigit() and (p / NET_CONFIG).is_file() and (p / "_METADATA").is_file():
                out.append((int(p.name), p))
    return sorted(out)


def latest_checkpoint(run_dir) -> tuple[Path, int]:
    """(path, env step) of the newest complete checkpoint in ``run_dir/checkpoints``
    (:func:`complete_checkpoints`)."""
    done = complete_checkpoints(run_dir)
    if not done:
        ckpts = Path(run_dir) / CKPT_DIR
        partial = sorted(p.name for p in ckpts.iterdir()) if ckpts.is_dir() else []
        raise FileNotFoundError(f"no complete checkpoint in {ckpts}"
                                + (f" (incomplete: {partial})" if partial else "")
                                + f"; train first with `python -m husls_lib.train --out {run_dir}`")
    step, path = done[-1]
    return path, step


def listed_checkpoint(path, allow_unlisted: bool = False) -> tuple[Path, int]:
    """(checkpoint folder, env step) to load from ``path`` (a run folder: its newest complete
    checkpoint; or one checkpoint folder), verified: its run's ``run.json`` must list it in
    ``checkpoint_sha256`` and the files must match that digest. ``ValueError`` for an unlisted
    checkpoint (e.g. another run's folder planted there; ``allow_unlisted`` loads it anyway,
    unverified) or a changed one."""
    path = Path(path).resolve()
    if not path.exists():
        raise FileNotFoundError(f"policy path {str(path)!r} does not exist")
    if (path / NET_CONFIG).is_file():
        ckpt, run_dir = path, path.parent.parent  # run folder / checkpoints / <step>
        if not ckpt.name.isdigit():
            raise ValueError(f"checkpoint folder {ckpt} is not named by its step")
        step = int(ckpt.name)
    else:
        (ckpt, step), run_dir = latest_checkpoint(path), path
    meta_file = run_dir / META_NAME
    listed = {}
    if meta_file.is_file():
        try:
            listed = json.loads(meta_file.read_text()).get("checkpoint_sha256", {}) or {}
        except (json.JSONDecodeError, UnicodeDecodeError) as err:
            raise ValueError(f"{meta_file} is not valid JSON ({err})") from None
    want = listed.get(str(step))
    if want is None:
        if allow_unlisted:
            return ckpt, step
        raise ValueError(f"checkpoint {ckpt} is not listed with a sha256 in {meta_file}: it was not "
                         "recorded by this run (pass allow_unlisted=True to load it unverified)")
    if checkpoint_digest(ckpt) != want:
        raise ValueError(f"checkpoint {ckpt} does not match the sha256 recorded in {meta_file}: "
                         "it was changed or corrupted after training")
    return ckpt, step



def check_variant(ckpt) -> None:
    """``ValueError`` if checkpoint ``ckpt`` takes another observation size than the variant its
    run's ``run.json`` names (a folder that contradicts itself)."""
    ckpt = Path(ckpt)
    meta_file = ckpt.parent.parent / META_NAME
    if not meta_file.is_file():
        return
    variant = read_run(ckpt.parent.parent)["variant"]
    try:
        n = json.loads((ckpt / NET_CONFIG).read_text())["observation_size"]
    except (OSError, json.JSONDecodeError, KeyError) as err:
        raise ValueError(f"checkpoint {ckpt}: {NET_CONFIG} is unreadable ({err!r})") from None
    if n != observation_size(variant):
        raise ValueError(f"{meta_file} names variant {variant!r} ({observation_size(variant)} observations), "
                         f"its checkpoint {ckpt.name} takes {n}: the folder contradicts itself")


def checkpoint_digest(path) -> str:
    """sha256 over a checkpoint folder's files (relative names and contents; orbax's
    ``commit_success.txt`` marker excluded): stored in ``run.json``, checked by :func:`load_policy`."""
    import hashlib

    path = Path(path)
    h = hashlib.sha256()
    for f in sorted(p for p in path.rglob("*") if p.is_file() and p.name != "commit_success.txt"):
        h.update(f.relative_to(path).as_posix().encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def policy_digest(folder) -> str:
    """The sha256 that identifies a policy folder's trained policy: its listed checkpoint's
    :func:`checkpoint_digest`, or (a folder with a numpy bundle alone, as in a wheel) the digest the
    bundle records of the checkpoint it was exported from. Recorded in every result file."""
    folder = Path(folder)
    if complete_checkpoints(folder):
        return checkpoint_digest(listed_checkpoint(folder)[0])
    meta = folder / BUNDLE_DIR / BU.META
    if meta.is_file():
        return str(json.loads(meta.read_text()).get("checkpoint_sha256"))
    raise FileNotFoundError(f"{folder} holds no policy (no checkpoint, no {BUNDLE_DIR}/)")


def relative_commit_marker(ckpt: Path) -> None:
    """orbax writes this machine's absolute path into ``commit_success.txt``: keep it relative."""
    marker = ckpt / "commit_success.txt"
    if marker.is_file():
        W.write_text(marker, f"Checkpoint commit was successful to {P.repo_relative(ckpt)}")


def checkpoint_layers(policy_dir) -> tuple[tuple, tuple]:
    """(policy, value) hidden-layer sizes of the newest listed checkpoint in ``policy_dir`` (or of
    the checkpoint folder itself), from brax's network config next to it."""
    path = Path(policy_dir).resolve()
    if not (path / NET_CONFIG).is_file():
        path, _ = listed_checkpoint(path)
    try:
        kw = json.loads((path / NET_CONFIG).read_text())["network_factory_kwargs"]
        return tuple(kw["policy_hidden_layer_sizes"]), tuple(kw["value_hidden_layer_sizes"])
    except (OSError, json.JSONDecodeError, KeyError) as err:
        raise ValueError(f"checkpoint {path}: {NET_CONFIG} is unreadable ({err!r})") from None


def warm_start_params(policy_dir, observation_size: int):
    """(normaliser, policy, value) params of the policy in ``policy_dir`` for a network with
    ``observation_size`` inputs: a baseline policy (59 inputs) warm-starts an ``sl`` one
    (88: the same 59 first, then the SL block) with zero first-layer weights and a unit
    normaliser (mean 0, std 1) for the new inputs, so the warm-started ``sl`` policy acts
    exactly like the baseline one at the start. ``ValueError`` if sizes cannot be matched."""
    import jax

    husls_lib.quiet_mjx_import()  # before brax, which imports MJX
    from brax.training.agents.ppo import checkpoint as ppo_checkpoint

    path = Path(policy_dir).resolve()
    if not path.exists():
        raise FileNotFoundError(f"init_from policy {str(path)!r} does not exist")
    if not (path / NET_CONFIG).is_file():
        path, _ = listed_checkpoint(path)
    norm, policy, value = ppo_checkpoint.load(path)
    n_old = int(norm.mean.shape[-1])
    if n_old > observation_size:
        raise ValueError(f"init_from policy has {n_old} inputs, more than the env's {observation_size}")
    pad = observation_size - n_old
    if pad == 0:
        return norm, policy, value
    count = float(norm.count.hi) * 2.0 ** 32 + float(norm.count.lo)
    norm = norm.replace(mean=jax.numpy.concatenate([norm.mean, jax.numpy.zeros(pad)]),
                        std=jax.numpy.concatenate([norm.std, jax.numpy.ones(pad)]),
                        summed_variance=jax.numpy.concatenate(
                            [norm.summed_variance, jax.numpy.full(pad, count)]))

    def widen(net):
        k = net["params"]["hidden_0"]["kernel"]
        wide = jax.numpy.concatenate([k, jax.numpy.zeros((pad, k.shape[1]), k.dtype)])
        return {"params": {**net["params"], "hidden_0": {**net["params"]["hidden_0"], "kernel": wide}}}

    return norm, widen(policy), widen(value)


def load_policy(path, allow_unlisted: bool = False):
    """A jit-able ``obs (..., obs_size) -> action (..., 11)`` function (deterministic).

    ``path`` is a run folder (its newest checkpoint is used) or one checkpoint folder
    (orbax params + ``ppo_network_config.json``, as brax writes them).
    Only a checkpoint its ``run.json`` lists, with a matching sha256, loads
    (:func:`listed_checkpoint`; ``allow_unlisted`` skips that check).
    Raises ``FileNotFoundError`` if nothing is there, ``ValueError`` if it is unreadable.
    """
    import jax

    husls_lib.quiet_mjx_import()  # before brax, which imports MJX
    from brax.training.acme import running_statistics
    from brax.training.agents.ppo import checkpoint as ppo_checkpoint
    from brax.training.agents.ppo import networks as ppo_networks

    path, _ = listed_checkpoint(path, allow_unlisted)  # orbax needs absolute paths
    check_variant(path)
    try:
        cfg = json.loads((path / NET_CONFIG).read_text())
        kw = cfg["network_factory_kwargs"]
        network = ppo_networks.make_ppo_networks(
            cfg["observation_size"], cfg["action_size"],
            preprocess_observations_fn=(running_statistics.normalize if cfg["normalize_observations"]
                                        else lambda x, _: x),
            policy_hidden_layer_sizes=tuple(kw["policy_hidden_layer_sizes"]),
            value_hidden_layer_sizes=tuple(kw["value_hidden_layer_sizes"]),
            activation=jax.nn.tanh)
        params = ppo_checkpoint.load(path)
        inference = ppo_networks.make_inference_fn(network)(tuple(params), deterministic=True)
    except Exception as err:  # orbax/json errors -> one clear message
        raise ValueError(f"checkpoint {path} is unreadable or corrupt: {err!r}") from err
    key = jax.random.PRNGKey(0)
    probe = inference(jax.numpy.zeros(cfg["observation_size"]), key)[0]  # one test call
    if probe.shape != (cfg["action_size"],) or not bool(jax.numpy.isfinite(probe).all()):
        raise ValueError(f"checkpoint {path} gives a non-finite or misshaped action {probe}")
    return jax.jit(lambda obs: inference(obs, key)[0])  # jitted: fast in eager loops too (scenarios)


BUNDLE_DIR = "bundle"  # a policy folder's numpy bundle (husls_lib.bundle)


def has_policy(folder) -> bool:
    """True if ``folder`` holds a loadable policy: a checkpoint or a numpy bundle."""
    folder = Path(folder)
    return bool(complete_checkpoints(folder)) or (folder / BUNDLE_DIR / "policy.npz").is_file()


def load_any(folder):
    """``obs (..., n) -> action (..., 11)`` of a policy folder: its listed checkpoint
    (:func:`load_policy`, jax) where it has one, else its numpy bundle (``<folder>/bundle``,
    :func:`husls_lib.bundle.load`: numpy alone, as in an installed wheel). The bundle's actions
    equal the checkpoint's to ~1e-6 (tests/test_bundle.py), so trajectories agree closely, not
    bit for bit. ``FileNotFoundError`` if the folder holds neither."""
    folder = Path(folder)
    if complete_checkpoints(folder):
        return load_policy(folder)
    if (folder / BUNDLE_DIR / BU.NPZ).is_file():
        policy = BU.load(folder / BUNDLE_DIR)
        if (folder / META_NAME).is_file() and policy.meta.get("variant") != read_run(folder)["variant"]:
            raise ValueError(f"{folder}: the bundle is of variant {policy.meta.get('variant')!r}, run.json "
                             f"names {read_run(folder)['variant']!r}")
        return policy
    raise FileNotFoundError(f"{folder} holds no policy (no checkpoint, no {BUNDLE_DIR}/); train one with "
                            "`python -m husls_lib.train`")


def log_upto(path, step: int) -> tuple[str, int]:
    """(the CSV log ``path`` without its rows after env step ``step``, rows dropped)."""
    import io

    with Path(path).open() as fh:
        rows = list(csv.DictReader(fh))
        fields = list(rows[0]) if rows else list(log_columns())
    keep = [r for r in rows if float(r["env_steps"]) <= step]
    out = io.StringIO()
    w = csv.DictWriter(out, fieldnames=fields, lineterminator="\r\n")
    w.writeheader()
    w.writerows(keep)
    return out.getvalue(), len(rows) - len(keep)


def truncate_log(path, step: int) -> int:
    """Drop the rows of a CSV log after env step ``step`` (in place); returns rows dropped."""
    text, dropped = log_upto(path, step)
    with W.atomic_path(path) as tmp:
        tmp.write_bytes(text.encode())
    return dropped


def read_log(path) -> dict:
    """A run's CSV log as arrays (column -> (N,) array); columns an older log lacks
    (e.g. ``term_root``) are NaN."""
    path = Path(path)
    path = path / LOG_NAME if path.is_dir() else path
    if not path.is_file():
        raise FileNotFoundError(f"training log {str(path)!r} does not exist")
    with path.open() as fh:
        rows = list(csv.DictReader(fh))
    return {k: np.array([float(r.get(k) or "nan") for r in rows]) for k in log_columns()}


def check_policy(policy, task):
    """``policy`` if it maps ``task``'s observation (obs_size,) to an action (11,); else a
    ``ValueError`` naming the mismatch (e.g. a baseline policy in an sl scenario)."""
    n = task.observation_size
    try:
        action = np.asarray(policy(np.zeros(n, np.float32)))
    except (TypeError, ValueError) as err:
        raise ValueError(f"the policy does not take the {task.variant!r} observation ({n} values; was it "
                         f"trained on the other variant?): {str(err).splitlines()[0]}") from None
    if action.shape != (task.action_size,):
        raise ValueError(f"the policy gives actions of shape {action.shape}, the task needs ({task.action_size},)")
    return policy


# ----------------------------------------------------------------------- shipping a run --
def relativize(x, roots=None):
    """Strings with an absolute path under the repository (``roots``: default the checkout's root)
    made relative, recursively."""
    roots = (str(P.ROOT) + "/",) if roots is None else roots
    if isinstance(x, dict):
        return {k: relativize(v, roots) for k, v in x.items()}
    if isinstance(x, list):
        return [relativize(v, roots) for v in x]
    if isinstance(x, str):
        for r in roots:
            x = x.replace(r, "")
    return x


def policy_publication(run, name: str, experiment: bool = False, stopped: bool = False) -> W.Publication:
    """``ship policy``: a training run -> ``data/policies/<name>`` (or ``data/experiments/<name>``)
    with its newest listed checkpoint (digest checked), its log up to that step, its run.json and
    its provenance patches. The run must have finished (``stopped``: or been stopped / interrupted)."""
    run = W.finished_source(run, "training run").resolve()
    if P.is_shipped(run):
        raise ValueError(f"{run} is already shipped; ship a run from runs/")
    meta = W.read_json(run / META_NAME)
    allowed = ("finished", "stopped", "interrupted", "running") if stopped else ("finished",)
    if meta.get("status") not in allowed:
        raise ValueError(f"{run}: status {meta.get('status')!r}; only a finished run is shipped "
                         "(--stopped also takes one that was stopped or interrupted)")
    dest = (P.DATA_DIR / "experiments" if experiment else P.POLICIES_DIR) / W.plain_name(name)
    ckpt, step = listed_checkpoint(run)
    log, dropped = log_upto(run / LOG_NAME, step)
    meta.update(status="finished" if meta["status"] == "finished" else "stopped", checkpoints=[step],
                shipped_from=P.repo_relative(run), shipped_step=step, log_rows_dropped_past_checkpoint=dropped,
                checkpoint_sha256={str(step): meta["checkpoint_sha256"][str(step)]})
    files = {LOG_NAME: log.encode(), META_NAME: json.dumps(relativize(meta), indent=1, allow_nan=False).encode()}
    rel = f"{CKPT_DIR}/{ckpt.name}"
    for f in sorted(p for p in ckpt.rglob("*") if p.is_file()):
        files[f"{rel}/{f.relative_to(ckpt).as_posix()}"] = f
    if f"{rel}/commit_success.txt" in files:  # orbax's marker names a path: the shipped one, relative
        files[f"{rel}/commit_success.txt"] = f"Checkpoint commit was successful to {P.repo_relative(dest / rel)}".encode()
    for f in sorted((run / PATCH_DIR).glob("*.patch")):  # a dirty tree's code, per segment
        files[f"{PATCH_DIR}/{f.name}"] = f
    return W.Publication(dest, files, whole=True, verify=listed_checkpoint)  # the shipped copy verifies


def refresh(folder) -> W.Publication:
    """``ship refresh``: a shipped run folder's metadata made relative (paths, orbax markers) with its
    checkpoint digests recomputed, as files that replace their namesakes in ``folder``."""
    folder = Path(folder)
    meta, files = relativize(W.read_json(folder / META_NAME)), {}
    digests = {}
    for step, ckpt in complete_checkpoints(folder):
        if (ckpt / "commit_success.txt").is_file():
            files[f"{CKPT_DIR}/{ckpt.name}/commit_success.txt"] = \
                f"Checkpoint commit was successful to {P.repo_relative(ckpt)}".encode()
        digests[str(step)] = checkpoint_digest(ckpt)  # the marker is not part of the digest
    meta.update(checkpoint_sha256=digests, checkpoints=sorted(int(s) for s in digests))
    files[META_NAME] = json.dumps(meta, indent=1, allow_nan=False).encode()
    if (folder / "evaluation.json").is_file():
        files["evaluation.json"] = json.dumps(relativize(W.read_json(folder / "evaluation.json")), indent=1,
                                              allow_nan=False).encode()
    return W.Publication(folder, files)
