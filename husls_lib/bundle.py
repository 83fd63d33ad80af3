"""A trained policy as plain arrays, run with numpy alone (no jax, brax or flax).

``policy.npz`` holds the observation normaliser (``obs_mean``, ``obs_std``) and the policy MLP
(``W0, b0, W1, b1, ...``); ``policy.json`` the observation size and blocks, action size and
scale, variant, activation, provenance and the sha256 of ``policy.npz`` (checked at load). :func:`load` returns ``obs (..., n) -> action
(..., 11)``: ``x = (obs - mean) / std``, tanh hidden layers, and the deterministic action
``tanh(loc)`` of brax's tanh-squashed Gaussian (the first half of the last layer's output).
Written by ``python -m husls_lib.export`` (:func:`husls_lib.export.export`).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

NPZ, META = "policy.npz", "policy.json"


def expected_shapes(meta: dict) -> dict:
    """Array name -> shape a bundle with ``meta`` (observation/action size, hidden layers) holds."""
    n_obs, n_act = int(meta["observation_size"]), int(meta["action_size"])
    sizes = [n_obs, *(int(h) for h in meta["hidden_layers"]), 2 * n_act]
    shapes = {"obs_mean": (n_obs,), "obs_std": (n_obs,)}
    for i, (a, b) in enumerate(zip(sizes[:-1], sizes[1:])):
        shapes[f"W{i}"], shapes[f"b{i}"] = (a, b), (b,)
    return shapes


def file_digest(path) -> str:
    """sha256 (hex) of a file's bytes."""
    import hashlib

    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def _headers(path) -> dict:
    """Array name -> (shape, dtype) from the npz's headers, without reading any array data."""
    import zipfile

    out = {}
    with zipfile.ZipFile(path) as zf:
        for info in zf.infolist():
            if not info.filename.endswith(".npy"):
                raise ValueError(f"{path}: member {info.filename!r} is not an array")
            with zf.open(info) as fh:
                version = np.lib.format.read_magic(fh)
                read = {(1, 0): np.lib.format.read_array_header_1_0,
                        (2, 0): np.lib.format.read_array_header_2_0}.get(version)
                if read is None:
                    raise ValueError(f"member {info.filename!r}: npy format {version} is not supported")
                shape, _, dtype = read(fh)
            out[info.filename[:-4]] = (tuple(shape), dtype)
    return out


def read(folder) -> tuple[dict, dict]:
    """(``policy.json`` as a dict, name -> float64 array) of the bundle in ``folder``, validated as
    :func:`load` says."""
    policy = load(folder)
    return policy.meta, policy.arrays


def load(folder):
    """``obs -> action`` (numpy, float64) of the bundle in ``folder``. Validated at load, every
    error one line naming the file: ``FileNotFoundError`` if it is not a bundle; ``ValueError``
    if ``policy.json`` is unreadable or unsupported or records no ``npz_sha256``, ``policy.npz``
    is not the file it records (a changed weight, a flipped byte), an array's shape (read from
    the npz headers before any data) differs from what ``policy.json`` implies, a weight is not
    finite, or an ``obs_std`` is not > 0."""
    import zipfile
    import zlib

    folder = Path(folder)
    if not (folder / NPZ).is_file() or not (folder / META).is_file():
        raise FileNotFoundError(f"{folder} holds no policy bundle ({NPZ} + {META}); make one with "
                                "`python -m husls_lib.export --policy <folder> --out <dir>`")
    try:
        meta = json.loads((folder / META).read_text())
        if meta.get("activation") != "tanh":
            raise ValueError(f"unsupported activation {meta.get('activation')!r} (bundles use tanh)")
        shapes = expected_shapes(meta)
    except (json.JSONDecodeError, UnicodeDecodeError, KeyError, TypeError, ValueError) as err:
        raise ValueError(f"bundle {folder / META}: {type(err).__name__}: {err}") from None
    n_obs, n_act = shapes["obs_mean"][0], int(meta["action_size"])
    npz = folder / NPZ
    if not meta.get("npz_sha256"):
        raise ValueError(f"bundle {folder / META} records no npz_sha256: re-export it with "
                         "`python -m husls_lib.export`")
    if file_digest(npz) != meta["npz_sha256"]:
        raise ValueError(f"bundle {npz} is not the file {META} records (sha256 differs): it was changed "
                         "or corrupted; re-export it with `python -m husls_lib.export`")
    try:
        headers = _headers(npz)
    except (zipfile.BadZipFile, OSError, ValueError, EOFError) as err:
        raise ValueError(f"bundle {npz} is unreadable: {err}") from None
    if set(headers) != set(shapes):
        raise ValueError(f"bundle {npz} holds arrays {sorted(headers)}, {META} implies {sorted(shapes)}")
    for k, want in shapes.items():
        if headers[k][0] != want or headers[k][1].kind != "f":
            raise ValueError(f"bundle {npz}: {k} is {headers[k][1]} {headers[k][0]}, {META} implies float {want}")
    try:
        with np.load(npz, allow_pickle=False) as z:
            arrays = {k: z[k].astype(np.float64) for k in shapes}
    except (zipfile.BadZipFile, zlib.error, OSError, ValueError, EOFError) as err:
        raise ValueError(f"bundle {npz} is unreadable: {type(err).__name__}: {err}") from None
    bad = [k for k, v in arrays.items() if not np.isfinite(v).all()]
    if bad:
        raise ValueError(f"bundle {npz}: non-finite values in {bad}")
    if not (arrays["obs_std"] > 0).all():
        raise ValueError(f"bundle {npz}: obs_std has {int((arrays['obs_std'] <= 0).sum())} values <= 0")
    mean, std = arrays["obs_mean"], arrays["obs_std"]
    layers = [(arrays[f"W{i}"], arrays[f"b{i}"]) for i in range(len(shapes) // 2 - 1)]

    def policy(obs):
        x = np.asarray(obs, np.float64)
        if x.shape[-1] != n_obs:
            raise ValueError(f"observation has {x.shape[-1]} values, the policy takes {n_obs}")
        x = (x - mean) / std
        for W, b in layers[:-1]:
            x = np.tanh(x @ W + b)
        W, b = layers[-1]
        return np.tanh((x @ W + b)[..., :n_act])

    policy.meta, policy.arrays = meta, arrays
    return policy
