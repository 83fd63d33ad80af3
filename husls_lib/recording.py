"""What a scenario result file stores, how it reads back, and which trials are copies of others.

Format 2 (since 2026-12-23): the per-step streams as float32 (read back as float64), LZMA-compressed
zip members (``np.load`` reads them as it reads any npz), and the fields that are views of others
left out and rebuilt on load (:data:`DERIVED`). :func:`as_stored` puts a fresh run through the same
rounding, so every number computed from a run equals the number recomputed from its file. Format 1
files (float64, every field, deflate) read as they always did.
"""
from __future__ import annotations

import hashlib
import zipfile

import numpy as np

from husls_lib.constants import SL_ARM_JOINTS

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


def write(path, result: dict, meta_json: str, atomic_path) -> None:
    """``result``'s :func:`to_stored` arrays and ``meta_json`` (a JSON string) into the zip
    ``path`` as ``.npy`` members, LZMA-compressed; ``atomic_path``: writes.atomic_path."""
    arrays = dict(to_stored(result), meta=np.asarray(meta_json))
    with atomic_path(path) as tmp, zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_LZMA) as zf:
        for k, v in arrays.items():
            with zf.open(f"{k}.npy", "w", force_zip64=True) as fh:
                np.lib.format.write_array(fh, v, allow_pickle=False)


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
