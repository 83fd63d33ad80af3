"""Unitree LAFAN1 retargeting CSV layout for H1: read, check, write.

One frame per row, no header, 30 fps, 26 columns:
root x y z (m), root quaternion **x y z w**, then 19 joint angles (rad) in
:data:`LAFAN_H1_JOINTS` order. In memory we use MuJoCo's quaternion order (w x y z).
"""
from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

LAFAN_FPS = 30.0
LAFAN_H1_JOINTS: tuple[str, ...] = (
    "left_hip_yaw", "left_hip_roll", "left_hip_pitch", "left_knee", "left_ankle",
    "right_hip_yaw", "right_hip_roll", "right_hip_pitch", "right_knee", "right_ankle",
    "torso",
    "left_shoulder_pitch", "left_shoulder_roll", "left_shoulder_yaw", "left_elbow",
    "right_shoulder_pitch", "right_shoulder_roll", "right_shoulder_yaw", "right_elbow",
)
N_COLUMNS = 3 + 4 + len(LAFAN_H1_JOINTS)  # 26


@dataclasses.dataclass(frozen=True)
class Clip:
    """A raw motion clip at a fixed rate (what the CSV holds)."""

    fps: float               # frames per second
    root_pos: np.ndarray     # (T, 3) m, world
    root_quat: np.ndarray    # (T, 4) unit quaternion, w x y z (MuJoCo order)
    joint_pos: np.ndarray    # (T, 19) rad, LAFAN_H1_JOINTS order

    @property
    def n_frames(self) -> int:
        return int(self.root_pos.shape[0])

    @property
    def duration(self) -> float:
        """s, from the first to the last frame."""
        return (self.n_frames - 1) / self.fps

    def joint(self, name: str) -> np.ndarray:
        """(T,) rad trajectory of one joint; ``ValueError`` for an unknown name."""
        if name not in LAFAN_H1_JOINTS:
            raise ValueError(f"unknown joint {name!r}; allowed: {list(LAFAN_H1_JOINTS)}")
        return self.joint_pos[:, LAFAN_H1_JOINTS.index(name)]


def load_csv(path, fps: float = LAFAN_FPS) -> Clip:
    """Read a LAFAN1-H1 CSV. Raises ``FileNotFoundError`` or ``ValueError`` naming file and row
    for: wrong column count, non-numeric text, NaN/inf, fewer than two frames, a zero quaternion.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"reference CSV {str(path)!r} does not exist")
    if not fps > 0:
        raise ValueError(f"fps {fps!r} must be > 0")
    rows = []
    with path.open() as fh:
        for lineno, line in enumerate(fh, start=1):
            text = line.strip()
            if not text:
                continue
            cells = text.split(",")
            if len(cells) != N_COLUMNS:
                raise ValueError(f"{path}: row {lineno} has {len(cells)} columns, expected "
                                 f"{N_COLUMNS} (root xyz, quat xyzw, {len(LAFAN_H1_JOINTS)} joints)")
            try:
                values = [float(c) for c in cells]
            except ValueError:
                bad = next(c for c in cells if not _is_float(c))
                raise ValueError(f"{path}: row {lineno} has non-numeric value {bad.strip()!r}") from None
            if not np.all(np.isfinite(values)):
                col = int(np.flatnonzero(~np.isfinite(values))[0]) + 1
                raise ValueError(f"{path}: row {lineno}, column {col} is not finite ({cells[col - 1].strip()})")
            rows.append(values)
    if len(rows) < 2:
        raise ValueError(f"{path}: {len(rows)} frame(s); a clip needs at least 2")
    data = np.asarray(rows)
    quat_xyzw = data[:, 3:7]
    norms = np.linalg.norm(quat_xyzw, axis=1)
    if np.any(norms < 1e-6):
        raise ValueError(f"{path}: row {int(np.argmin(norms)) + 1} has a zero root quaternion")
    quat = quat_xyzw[:, [3, 0, 1, 2]] / norms[:, None]
    return Clip(float(fps), data[:, :3].copy(), quat, data[:, 7:].copy())


def _is_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def clip_rows(clip: Clip) -> np.ndarray:
    """(T, 7 + joints) rows of ``clip`` in the LAFAN1-H1 layout (root xyz, quaternion x y z w, joints)."""
    return np.concatenate([clip.root_pos, clip.root_quat[:, [1, 2, 3, 0]], clip.joint_pos], axis=1)


def write_csv(path, clip: Clip) -> Path:
    """Write ``clip`` in the LAFAN1-H1 layout (quaternion back to x y z w). Returns the path."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    np.savetxt(path, clip_rows(clip), delimiter=",", fmt="%.8f")
    return path
