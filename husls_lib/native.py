"""Readings of a native ``mujoco.MjData`` (numpy + MuJoCo only, no jax).

What the scenario trials, the viewer and the training backends read from a native simulation:
the imitation sites, the state copies the walking task observes, and MuJoCo's divergence
warnings. :mod:`husls_lib.physics` (the jax backends) and :mod:`husls_lib.env` re-export them.
"""
from __future__ import annotations

import mujoco
import numpy as np

from husls_lib import constants as C
from husls_lib.reference import SITE_KEYS

DIVERGENCE_WARNINGS = (mujoco.mjtWarning.mjWARN_BADQPOS, mujoco.mjtWarning.mjWARN_BADQVEL,
                       mujoco.mjtWarning.mjWARN_BADQACC)


def diverged(data: mujoco.MjData) -> bool:
    """True once MuJoCo has met a NaN/huge qpos, qvel or qacc in ``data`` (it then resets the
    state to the model's defaults and goes on, so the state alone does not show it)."""
    return any(data.warning[int(w)].number > 0 for w in DIVERGENCE_WARNINGS)


def imitation_site_ids(model) -> np.ndarray:
    """(n,) int: ids of the imitation sites in ``SITE_KEYS`` order (looked up by name once)."""
    return np.asarray([model.site(C.SITE_PREFIX + k).id for k in SITE_KEYS])


def readings(model, data, site_ids=None) -> dict:
    """Readings of a native ``mujoco.MjData`` after ``mj_forward``/``mj_step`` (copies):
    qpos (nq,), qvel (nv,), imitation-site world positions (n, 3) and orientations (n, 4),
    sites in ``SITE_KEYS`` order — what both training backends return.

    ``site_ids``: from :func:`imitation_site_ids` (pass it in loops; looked up if None).
    Our imitation sites have no rotation of their own, so a site's orientation is its body's.
    """
    ids = imitation_site_ids(model) if site_ids is None else site_ids
    return {"qpos": data.qpos.copy(), "qvel": data.qvel.copy(), "site_xpos": data.site_xpos[ids].copy(),
            "site_xquat": data.xquat[model.site_bodyid[ids]].copy()}
