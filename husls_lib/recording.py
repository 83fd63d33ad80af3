"""A scenario result file: what it stores, how it is written and read back (checked), and which trials are copies of others.

Format 2 (since 2026-12-23): the per-step streams as float32 (read back as float64), LZMA-compressed
zip members (``np.load`` reads them as it reads any npz), and the fields that are views of others
left out and rebuilt on load (:data:`DERIVED`). :func:`as_stored` puts a fresh run through the same
rounding, so every number computed from a run equals the number recomputed from its file. Format 1
files (float64, every field, deflate) read as they always did.
"""
from __future__ import annotations

import hashlib
import json
import lzma
import zipfile
import zlib
from pathlib import Path

import numpy as np

from husls_lib import paths as P
from husls_lib import writes as W
from husls_lib.balance import DOUBLE, LEFT, RIGHT
from husls_lib.constants import SL_ARM_JOINTS
from husls_lib.policy_files import policy_digest

FORMAT = 2                      # meta["format"] of the files this module writes (absent: format 1)
STORED_FLOAT = np.float32       # per-step float streams on disk (a float32 carries 7 digits: 0.1 um of a 10 m path)
# per-step float streams, (trials, T, ...): rounded to STORED_FLOAT
STREAMS = ("time", "com", "cos", "d_xy", "grf_z", "tau", "qpos", "d_cmd", "sl_target")
SMALL_INTS = {"phase": np.int8}  # contact phase -1..3
NOT_STORED = ("qvel",)          # no reader in the package (a third of a file); a rerun of the trial has it
# fields that are columns of stored ones: name -> (source, columns: a slice, or the meta key of an index list)
DERIVED = {"base_pos": ("qpos", slice(0, 3)), "base_quat": ("qpos", slice(3, 7)),
           "sl_q": ("qpos", "qpos_arm"), "sl_tau": ("tau", "ctrl_arm")}
N_ARM_COLUMNS = len(SL_ARM_JOINTS)  # sl_q / sl_tau columns of a model without arms (NaN; the thesis backpack's)
# the arrays every result file holds, one row per trial
FIELDS = ("time", "com", "cos", "d_xy", "phase", "contact", "grf_z", "base_pos", "base_quat",
          "sl_q", "sl_tau", "tau", "qpos", "valid")
OPTIONAL_FIELDS = ("qvel", "d_cmd", "sl_target")  # recorded since 2026-12-15; older result files lack them


def to_stored(result: dict) -> dict:
    """The arrays a format-2 file holds for ``result`` (run_scenario's output; ``meta`` apart)."""
    meta, out = result.get("meta", {}), {}
    for k, v in result.items():
        if k == "meta" or k in NOT_STORED or (k in DERIVED and rebuildable(k, result, meta)):
            continue
        v = np.asarray(v)
        if k in STREAMS:
            v = v.astype(STORED_FLOAT)
        elif k in SMALL_INTS:
            v = v.astype(SMALL_INTS[k])
        out[k] = v
    return out


def rebuildable(name: str, arrays: dict, meta: dict) -> bool:
    """True if the :data:`DERIVED` field ``name`` can be rebuilt from ``arrays`` and ``meta``."""
    src, cols = DERIVED[name]
    return src in arrays and (isinstance(cols, slice) or cols in meta)


def _columns(src: np.ndarray, cols, meta: dict) -> np.ndarray:
    if isinstance(cols, slice):
        return src[..., cols]
    idx = meta[cols]
    if len(idx) == 0:  # no arms (baseline): NaN columns, as run_trial records them
        return np.full(src.shape[:-1] + (N_ARM_COLUMNS,), np.nan)
    return src[..., list(idx)]


def from_stored(arrays: dict, meta: dict) -> dict:
    """A result as run_scenario returns it from a file's ``arrays`` and ``meta``: streams as
    float64, phase as int64, the :data:`DERIVED` fields rebuilt (format 1: returned as read)."""
    out = dict(arrays)
    if meta.get("format", 1) < 2:
        return out
    for k in STREAMS:
        if k in out:
            out[k] = out[k].astype(np.float64)
    for k in SMALL_INTS:
        if k in out:
            out[k] = out[k].astype(np.int64)
    for k, (src, cols) in DERIVED.items():
        if k not in out and rebuildable(k, out, meta):
            out[k] = _columns(out[src], cols, meta)
    return out


def as_stored(result: dict) -> dict:
    """``result`` exactly as its format-2 file reads back (rounded streams, rebuilt views, no
    :data:`NOT_STORED`); ``meta`` gains ``format``."""
    meta = dict(result["meta"], format=FORMAT)
    return dict(from_stored(to_stored(result), meta), meta=meta)


def trial_digest(res: dict, i: int) -> str:
    """sha256 of trial ``i``'s recorded per-step streams (bit for bit) and start frame."""
    h = hashlib.sha256()
    for k in (*STREAMS, "phase", "contact", "valid", "start_frame"):
        if k in res:
            h.update(np.ascontiguousarray(res[k][i]).tobytes())
    return h.hexdigest()


def identical_trials(res: dict) -> list[tuple[int, ...]]:
    """Groups (trial indices, ascending) of trials of ``res`` that are bit-identical copies of
    each other; [] when every trial differs."""
    groups: dict[str, list[int]] = {}
    for i in range(len(res["valid"])):
        groups.setdefault(trial_digest(res, i), []).append(i)
    return [tuple(g) for g in groups.values() if len(g) > 1]


def save_results(result: dict, path, **meta) -> Path:
    """Write a scenario result as ``.npz`` atomically: its :func:`to_stored` arrays as ``.npy``
    members, LZMA-compressed, and the metadata (``result["meta"]`` updated by ``meta``, naming its
    cell and settings) as a JSON string."""
    path = Path(path)
    if path.suffix != ".npz":
        raise ValueError(f"{path}: a results file must end in .npz")
    arrays = dict(to_stored(result), meta=np.asarray(json.dumps(dict(result["meta"], **meta, format=FORMAT))))
    with W.atomic_path(path) as tmp, zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_LZMA) as zf:
        for k, v in arrays.items():
            with zf.open(f"{k}.npy", "w", force_zip64=True) as fh:
                np.lib.format.write_array(fh, v, allow_pickle=False)
    return path


def load_results(path, cell: str | None = None) -> dict:
    """Read a file from :func:`save_results` (``allow_pickle=False``); meta as a dict. The file
    must agree with itself (:func:`check_results`) and, given ``cell``, be that cell's."""
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"results file {str(path)!r} does not exist; run "
                                "`python -m husls_lib.scenarios`")
    try:
        with np.load(path, allow_pickle=False) as z:
            out = {k: z[k] for k in z.files}
    except (OSError, EOFError, zipfile.BadZipFile, zlib.error, lzma.LZMAError, ValueError) as err:  # corrupt
        raise ValueError(f"results file {path} is unreadable ({type(err).__name__}: {err})") from None
    if "meta" not in out:
        raise ValueError(f"{path} lacks fields ['meta']")
    try:
        meta = json.loads(str(out.pop("meta")))
    except json.JSONDecodeError as err:
        raise ValueError(f"results file {path}: meta is not JSON ({err})") from None
    out = dict(from_stored(out, meta), meta=meta)
    missing = set(FIELDS) - set(out)
    if missing:
        raise ValueError(f"{path} lacks fields {sorted(missing)}")
    check_results(out, path, cell)
    return out


def check_results(res: dict, path, cell: str | None = None) -> None:
    """``ValueError`` naming ``path`` and the field unless the result identifies itself: its
    metadata names ``cell`` (when given) and its arrays hold one row per listed seed, the same
    number of steps each."""
    meta = res["meta"]
    if cell is not None and meta.get("scenario") != cell:
        raise ValueError(f"{path}: meta.scenario is {meta.get('scenario')!r}, the file should hold cell {cell!r}")
    seeds = meta.get("seeds")
    if not isinstance(seeds, list):
        raise ValueError(f"{path}: meta.seeds is missing")
    n = len(seeds)
    for k in ("fell", "seeds", *FIELDS):
        if k in res and (res[k].ndim == 0 or res[k].shape[0] != n):
            raise ValueError(f"{path}: {k} has {res[k].shape[0] if res[k].ndim else 0} trials, "
                             f"meta.seeds lists {n}")
    if "seeds" in res and list(res["seeds"]) != list(seeds):
        raise ValueError(f"{path}: the seeds array {list(res['seeds'])} differs from meta.seeds {seeds}")
    steps = {res[k].shape[1] for k in FIELDS if res[k].ndim >= 2}
    if len(steps) > 1:
        raise ValueError(f"{path}: the recorded arrays have different numbers of steps {sorted(steps)}")


def empty_record(n: int, model, n_arm: int = len(SL_ARM_JOINTS)) -> dict:
    """The per-step arrays of :func:`run_trial` for ``n`` control steps, all NaN / unset;
    ``n_arm`` SL joint columns (the thesis backpack's 14 also for the baseline, NaN there)."""
    nan = np.nan
    return {"time": np.full(n, nan), "com": np.full((n, 3), nan), "cos": np.full((n, 3), nan),
            "d_xy": np.full((n, 2), nan), "phase": np.full(n, -1), "contact": np.zeros((n, 2), bool),
            "grf_z": np.full((n, 2), nan), "base_pos": np.full((n, 3), nan),
            "base_quat": np.full((n, 4), nan), "sl_q": np.full((n, n_arm), nan),
            "sl_tau": np.full((n, n_arm), nan), "tau": np.full((n, model.nu), nan),
            "qpos": np.full((n, model.nq), nan), "qvel": np.full((n, model.nv), nan),
            "d_cmd": np.full((n, 2), nan), "sl_target": np.full((n, n_arm), nan),
            "valid": np.zeros(n, bool)}


def record_step(rec: dict, i: int, robot, data, est, d_cmd) -> None:
    """Store control step ``i`` (state ``data``, :class:`husls_lib.balance.Estimate` ``est``, the
    balancer's next error ``d_cmd``) into ``rec`` (:func:`empty_record`)."""
    idx = robot.idx
    rec["time"][i] = data.time
    rec["com"][i], rec["cos"][i], rec["d_xy"][i] = est.com, est.cos, est.d_xy
    rec["phase"][i] = est.phase
    rec["contact"][i] = [est.phase in (LEFT, DOUBLE), est.phase in (RIGHT, DOUBLE)]
    rec["grf_z"][i] = est.fz
    rec["base_pos"][i], rec["base_quat"][i] = data.qpos[:3], data.qpos[3:7]
    rec["tau"][i] = data.actuator_force
    rec["qpos"][i], rec["qvel"][i] = data.qpos, data.qvel
    rec["d_cmd"][i] = d_cmd
    if robot.has_sl:
        rec["sl_q"][i] = data.qpos[idx.qpos_arm]
        rec["sl_tau"][i] = data.actuator_force[idx.ctrl_arm]
        rec["sl_target"][i] = data.ctrl[idx.ctrl_arm]
    rec["valid"][i] = True


def trial_settings(result_meta: dict) -> dict:
    """The settings that must agree for results to be combined (from a file's metadata)."""
    out = {k: result_meta.get(k) for k in ("duration_s", "seeds", "sl_mass_kg", "accurate_contacts", "balancer",
                                           "servo_gains")}
    out["feasible_arms"] = bool(result_meta.get("feasible_arms", False))  # older files: off
    out["trial_scheme"] = result_meta.get("trial_scheme", "draw")  # files before 2026-12-23: draw
    return dict(out, controller=(result_meta.get("controller") or {}).get("name", "thesis") if out["balancer"] else None)


def settings_difference(want: dict, have: dict) -> list[str]:
    """The settings fields that differ (the balancer's saved kp/kd are extra, not compared)."""
    def strip(x):
        x = dict(x)
        if isinstance(x.get("balancer"), dict):
            x["balancer"] = {k: v for k, v in x["balancer"].items() if k not in ("kp", "kd")}
        return json.loads(json.dumps(x))
    a, b = strip(want), strip(have)
    return [k for k in a if a[k] != b.get(k)]


def policy_difference(meta: dict, policy_dir) -> str | None:
    """Why a result file (its ``meta``) was not made by the policy in ``policy_dir`` (the recorded
    path, or the recorded checkpoint sha256 where the file has one), else None."""
    want = P.repo_relative(Path(policy_dir).resolve())
    if meta.get("policy") != want:
        return f"policy {meta.get('policy')!r}, this run's is {want!r}"
    have = meta.get("policy_sha256")
    if have is not None and have != policy_digest(policy_dir):
        return f"policy_sha256 {have[:12]}..., {want}'s is {policy_digest(policy_dir)[:12]}..."
    return None
