"""Unitree LAFAN1 retargeting CSV layout for H1: read, check, write.

One frame per row, no header, 30 fps, 26 columns:
root x y z (m), root quaternion **x y z w**, then 19 joint angles (rad) in
:data:`LAFAN_H1_JOINTS` order. In memory we use MuJoCo's quaternion order (w x y z).
"""
from __future__ import annotations

import dataclasses
import functools
from pathlib import Path

import numpy as np
from husls_lib.robot import build_robot
from husls_lib.writes import atomic_path

LAFAN_FPS = 30.0
LAFAN_H1_JOINTS: tuple[str, ...] = (
    "left_hip_yaw", "left_hip_roll", "left_hip_pitch", "left_knee", "left_ankle",
    "right_hip_yaw", "right_hip_roll", "right_hip_pitch", "right_knee", "right_ankle",
    "torso",
    "left_shoulder_pitch", "left_shoulder_roll", "left_shoulder_yaw", "left_elbow",
    "right_shoulder_pitch", "right_shoulder_roll", "right_shoulder_yaw", "right_elbow",
)
N_COLUMNS = 3 + 4 + len(LAFAN_H1_JOINTS)  # 26
# plausibility of a loaded clip (load_csv)
QUAT_NORM_TOL = 0.01              # |‖q‖ - 1| allowed for the root quaternion (rounded files)
ROOT_HEIGHT_RANGE = (0.2, 2.0)    # m, root z of a standing/walking H1 (pelvis ~1 m)
JOINT_MARGIN = 0.1                # rad beyond the model's joint range (retargeting overshoot)
UNMODELLED_JOINT_LIMIT = np.pi    # rad, |q| of the H1 arm joints (not in our model: SLs instead)


def joint_limits() -> np.ndarray:
    """(19, 2) rad accepted range per :data:`LAFAN_H1_JOINTS`: the H1 model's joint range
    widened by :data:`JOINT_MARGIN`, or ±:data:`UNMODELLED_JOINT_LIMIT` for joints it lacks."""
    return _joint_limits().copy()


@functools.lru_cache(maxsize=1)
def _joint_limits() -> np.ndarray:

    m = build_robot("baseline").model
    names = {m.joint(i).name: i for i in range(m.njnt)}
    out = np.tile([-UNMODELLED_JOINT_LIMIT, UNMODELLED_JOINT_LIMIT], (len(LAFAN_H1_JOINTS), 1))
    for k, n in enumerate(LAFAN_H1_JOINTS):
        if n in names and m.jnt_limited[names[n]]:
            out[k] = m.jnt_range[names[n]] + np.array([-JOINT_MARGIN, JOINT_MARGIN])
    return out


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
    for: not UTF-8 text, wrong column count, non-numeric text, NaN/inf, fewer than two frames, a
    zero or non-unit quaternion, a root height outside :data:`ROOT_HEIGHT_RANGE`, a joint outside
    :func:`joint_limits`; and for an ``fps`` that is not finite and > 0.
    """
    path = Path(path)
    if not path.is_file():
        raise FileNotFoundError(f"reference CSV {str(path)!r} does not exist")
    if not (isinstance(fps, (int, float)) and np.isfinite(fps) and fps > 0):
        raise ValueError(f"fps {fps!r} must be a finite number > 0")
    try:
        rows, linenos = _read_rows(path)
    except UnicodeDecodeError as err:
        raise ValueError(f"{path} is not a UTF-8 text CSV ({err.reason} at byte {err.start})") from None
    if len(rows) < 2:
        raise ValueError(f"{path}: {len(rows)} frame(s); a clip needs at least 2")
    data = np.asarray(rows)
    quat_xyzw = data[:, 3:7]
    norms = np.linalg.norm(quat_xyzw, axis=1)
    if np.any(norms < 1e-6):
        raise ValueError(f"{path}: row {linenos[int(np.argmin(norms))]} has a zero root quaternion")
    bad = np.flatnonzero(np.abs(norms - 1) > QUAT_NORM_TOL)
    if len(bad):
        raise ValueError(f"{path}: row {linenos[bad[0]]} has a root quaternion of norm {norms[bad[0]]:.4g}, "
                         f"not a unit one (tolerance {QUAT_NORM_TOL:g})")
    lo, hi = ROOT_HEIGHT_RANGE
    bad = np.flatnonzero((data[:, 2] < lo) | (data[:, 2] > hi))
    if len(bad):
        raise ValueError(f"{path}: row {linenos[bad[0]]} has root height {data[bad[0], 2]:g} m, outside "
                         f"{lo:g}..{hi:g} m")
    lim = joint_limits()
    out = (data[:, 7:] < lim[:, 0]) | (data[:, 7:] > lim[:, 1])
    if out.any():
        r, j = map(int, np.argwhere(out)[0])
        raise ValueError(f"{path}: row {linenos[r]}, joint {LAFAN_H1_JOINTS[j]} = {data[r, 7 + j]:g} rad is "
                         f"outside {lim[j, 0]:.3g}..{lim[j, 1]:.3g} rad (the model's range + {JOINT_MARGIN:g})")
    quat = quat_xyzw[:, [3, 0, 1, 2]] / norms[:, None]
    return Clip(float(fps), data[:, :3].copy(), quat, data[:, 7:].copy())


def _read_rows(path: Path) -> tuple[list, list]:
    """(rows of floats, their 1-based line numbers); ``ValueError`` naming file and row."""
    rows, linenos = [], []
    with path.open(encoding="utf-8") as fh:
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
            linenos.append(lineno)
    return rows, linenos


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
    with atomic_path(path) as tmp:
        np.savetxt(tmp, clip_rows(clip), delimiter=",", fmt="%.8f")
    return path
