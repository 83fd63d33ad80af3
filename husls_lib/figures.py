"""Thesis figures, one function per figure, drawn from recorded arrays / shipped files only.

So far: the training-curves figure (thesis Fig. training_curves). The results figures
(CoM trajectories, CoM-CoS distance, GCSM, GRF phase plane) come with the metrics work.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

FIGURES_DIR = Path(__file__).resolve().parent.parent / "figures"


def training_curves(logs: dict, boundaries=(), title: str = "", path=None):
    """Mean episode return (a) and mean episode length (b) against env steps.

    ``logs`` maps a label to a training log (``husls_lib.train.read_log`` dict); curriculum
    stage boundaries (env steps) are drawn as dashed lines. Returns the matplotlib figure;
    with ``path`` also saves it (PNG and PDF next to each other).
    """
    import matplotlib.pyplot as plt

    if not logs:
        raise ValueError("training_curves needs at least one log")
    fig, axes = plt.subplots(1, 2, figsize=(11, 3.6))
    for label, log in logs.items():
        steps = np.asarray(log["env_steps"])
        axes[0].plot(steps, log["mean_episode_return"], label=label)
        axes[1].plot(steps, log["mean_episode_length"], label=label)
    for ax, name in zip(axes, ("(a) mean episode return", "(b) mean episode length (steps)")):
        for i, b in enumerate(boundaries):
            ax.axvline(b, color="0.5", ls="--", lw=0.8, label="curriculum stage change" if i == 0 else None)
        ax.set(xlabel="environment steps", title=name)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    if title:
        fig.suptitle(title)
    fig.tight_layout()
    if path is not None:
        save(fig, path)
    return fig


def save(fig, path) -> list[Path]:
    """Save ``fig`` as PNG and PDF (``path`` without or with either suffix)."""
    path = Path(path).with_suffix("")
    path.parent.mkdir(parents=True, exist_ok=True)
    out = [path.with_suffix(".png"), path.with_suffix(".pdf")]
    for p in out:
        fig.savefig(p, dpi=150, bbox_inches="tight")
    return out
