"""A trained policy as plain arrays, run with numpy alone (no jax, brax or flax).

``policy.npz`` holds the observation normaliser (``obs_mean``, ``obs_std``) and the policy MLP
(``W0, b0, W1, b1, ...``); ``policy.json`` the observation size and blocks, action size and
scale, variant, activation and provenance. :func:`load` returns ``obs (..., n) -> action
(..., 11)``: ``x = (obs - mean) / std``, tanh hidden layers, and the deterministic action
``tanh(loc)`` of brax's tanh-squashed Gaussian (the first half of the last layer's output).
Written by ``python -m husls_lib.export`` (:func:`husls_lib.export.export`).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

NPZ, META = "policy.npz", "policy.json"


def load(folder):
    """``obs -> action`` (numpy, float64) of the bundle in ``folder``; ``FileNotFoundError`` if
    it is not a bundle, ``ValueError`` if its arrays do not fit its metadata."""
    folder = Path(folder)
    if not (folder / NPZ).is_file() or not (folder / META).is_file():
        raise FileNotFoundError(f"{folder} holds no policy bundle ({NPZ} + {META}); make one with "
                                "`python -m husls_lib.export --policy <folder> --out <dir>`")
    meta = json.loads((folder / META).read_text())
    with np.load(folder / NPZ, allow_pickle=False) as z:
        mean, std = z["obs_mean"].astype(np.float64), z["obs_std"].astype(np.float64)
        n = sum(1 for k in z.files if k.startswith("W"))
        layers = [(z[f"W{i}"].astype(np.float64), z[f"b{i}"].astype(np.float64)) for i in range(n)]
    if meta.get("activation") != "tanh":
        raise ValueError(f"unsupported activation {meta.get('activation')!r} (bundles use tanh)")
    n_obs, n_act = int(meta["observation_size"]), int(meta["action_size"])
    if mean.shape != (n_obs,) or layers[0][0].shape[0] != n_obs or layers[-1][0].shape[1] != 2 * n_act:
        raise ValueError(f"bundle {folder}: arrays do not match observation_size {n_obs} / action_size {n_act}")

    def policy(obs):
        x = np.asarray(obs, np.float64)
        if x.shape[-1] != n_obs:
            raise ValueError(f"observation has {x.shape[-1]} values, the policy takes {n_obs}")
        x = (x - mean) / std
        for W, b in layers[:-1]:
            x = np.tanh(x @ W + b)
        W, b = layers[-1]
        return np.tanh((x @ W + b)[..., :n_act])

    policy.meta = meta
    return policy
