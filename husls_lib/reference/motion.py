"""Resampling, velocities and forward-kinematics features of a reference motion.

:class:`Reference` is what the environment and reward read: plain arrays at the control
rate, a phase lookup, and (for a periodic gait cycle) looping without a jump at the seam.
"""
from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import mujoco
import numpy as np

from husls_lib import constants as C
from husls_lib import quat as Q
from husls_lib.reference.lafan import LAFAN_H1_JOINTS, Clip
from husls_lib.robot import build_robot
from husls_lib.writes import savez

SITE_KEYS: tuple[str, ...] = tuple(C.IMITATION_SITES)  # order of the site axis
REF_SITE = "torso"  # features are relative to this site


def resample(clip: Clip, fps: float) -> Clip:
    """Resample a clip to ``fps`` (linear for positions and joints, slerp for the root
    orientation). The new clip starts at the first frame and ends at or before the last."""
    if not fps > 0:
        raise ValueError(f"fps {fps!r} must be > 0")
    n_new = int(np.floor(clip.duration * fps + 1e-9)) + 1
    t = np.arange(n_new) / fps * clip.fps  # fractional source frame
    i0 = np.minimum(np.floor(t).astype(int), clip.n_frames - 2)
    a = t - i0
    lerp = lambda x: x[i0] * (1 - a)[:, None] + x[i0 + 1] * a[:, None]  # noqa: E731
    quat = Q.slerp(clip.root_quat[i0], clip.root_quat[i0 + 1], a)
    return Clip(float(fps), lerp(clip.root_pos), quat, lerp(clip.joint_pos))


def _diff(x: np.ndarray, dt: float, period_shift: np.ndarray | None) -> np.ndarray:
    """Central differences along axis 0; periodic (frame T == frame 0 + shift) if given."""
    if period_shift is None:
        return np.gradient(x, dt, axis=0)
    nxt = np.concatenate([x[1:], x[:1] + period_shift], axis=0)
    prv = np.concatenate([x[-1:] - period_shift, x[:-1]], axis=0)
    return (nxt - prv) / (2 * dt)


def root_angular_velocity(quat: np.ndarray, dt: float, periodic: bool = False) -> np.ndarray:
    """Body-frame angular velocity (T, 3) rad/s of a quaternion track (T, 4)."""
    if periodic:
        prv, nxt = np.roll(quat, 1, axis=0), np.roll(quat, -1, axis=0)
        return Q.angular_velocity(prv, nxt, 2 * dt)
    w = np.empty((len(quat), 3))
    w[1:-1] = Q.angular_velocity(quat[:-2], quat[2:], 2 * dt)
    w[0] = Q.angular_velocity(quat[0], quat[1], dt)
    w[-1] = Q.angular_velocity(quat[-2], quat[-1], dt)
    return w


def h1_qpos(clip: Clip) -> np.ndarray:
    """(T, 18) qpos of the H1 part of our models: root (7) + legs and torso (11).

    H1's arm joints in the clip are dropped: our models weld them (see constants)."""
    cols = [LAFAN_H1_JOINTS.index(n) for n in C.H1_POLICY_JOINTS]
    return np.concatenate([clip.root_pos, clip.root_quat, clip.joint_pos[:, cols]], axis=1)


@dataclasses.dataclass(frozen=True)
class Reference:
    """A reference motion at the control rate. Shapes: T frames, S = len(SITE_KEYS) sites.

    Joint order = ``constants.H1_POLICY_JOINTS``; site features are expressed in the frame of
    the ``torso`` site. With ``loop=True`` the arrays hold one gait cycle and frame T equals
    frame 0 shifted by ``cycle_shift`` (root and CoM translate, everything else repeats).
    """
    dt: float                 # s between frames
    qpos: np.ndarray          # (T, 18) root xyz (m), root quat wxyz, 11 joint angles (rad)
    qvel: np.ndarray          # (T, 17) root lin. vel. (world, m/s), ang. vel. (body, rad/s), joints
    site_pos: np.ndarray      # (T, S, 3) m, site position relative to the torso site
    site_quat: np.ndarray     # (T, S, 4) site orientation relative to the torso site
    site_vel: np.ndarray      # (T, S, 3) m/s, time derivative of site_pos
    com: np.ndarray           # (T, 3) m, whole-body CoM (baseline H1), world
    contact: np.ndarray       # (T, 2) bool, foot in stance (left, right)
    loop: bool = False        # True: one periodic cycle, loops without a seam jump
    cycle_shift: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(3))  # m
    source: str = ""          # where it came from (file, or the command that generated it)

    @property
    def n_frames(self) -> int:
        return int(self.qpos.shape[0])

    @property
    def duration(self) -> float:
        """s covered by the frames (a loop: one cycle period)."""
        return self.n_frames * self.dt if self.loop else (self.n_frames - 1) * self.dt

    @property
    def joint_pos(self) -> np.ndarray:
        """(T, 11) rad, legs + torso."""
        return self.qpos[:, 7:]

    @property
    def joint_vel(self) -> np.ndarray:
        """(T, 11) rad/s."""
        return self.qvel[:, 6:]

    def frame_index(self, phase, xp=np):
        """Frame index for a phase in [0, 1) of the clip/cycle (wraps when looping)."""
        i = xp.floor(xp.asarray(phase) * self.n_frames).astype(int)
        return i % self.n_frames if self.loop else xp.clip(i, 0, self.n_frames - 1)

    def frame(self, i, xp=np) -> dict:
        """Features of frame ``i`` (int, may exceed T when looping); jit-able with ``xp=jnp``.

        Looping adds ``k * cycle_shift`` to root position and CoM for the k-th repetition.
        """
        n = self.n_frames
        if self.loop:
            k = xp.floor_divide(i, n)
            j = i - k * n
            shift = k * xp.asarray(self.cycle_shift)
        else:
            j = xp.clip(i, 0, n - 1)
            shift = xp.zeros(3)
        qpos = xp.asarray(self.qpos)[j]
        qpos = xp.concatenate([qpos[:3] + shift, qpos[3:]])
        return {"qpos": qpos, "qvel": xp.asarray(self.qvel)[j],
                "site_pos": xp.asarray(self.site_pos)[j], "site_quat": xp.asarray(self.site_quat)[j],
                "site_vel": xp.asarray(self.site_vel)[j], "com": xp.asarray(self.com)[j] + shift,
                "contact": xp.asarray(self.contact)[j]}

    def qpos_at(self, frames) -> np.ndarray:
        """(..., 18) reference qpos at integer frame indices ``frames`` (any shape, numpy);
        the same values as ``frame(i)["qpos"]`` for each entry, without a Python loop."""
        frames = np.asarray(frames)
        if not np.issubdtype(frames.dtype, np.integer):
            raise ValueError(f"frames must be integers, got dtype {frames.dtype}")
        n = self.n_frames
        if self.loop:
            k = np.floor_divide(frames, n)
            qpos = self.qpos[frames - k * n].copy()
            qpos[..., :3] += k[..., None] * self.cycle_shift
        else:
            qpos = self.qpos[np.clip(frames, 0, n - 1)].copy()
        return qpos

    # ------------------------------------------------------------------- files --
    def save(self, path) -> Path:
        """Write ``.npz`` (arrays, readable with ``allow_pickle=False``) with JSON metadata."""
        path = Path(path)
        meta = {"dt": self.dt, "loop": self.loop, "source": self.source,
                "joints": list(C.H1_POLICY_JOINTS), "sites": list(SITE_KEYS),
                "ref_site": REF_SITE}
        savez(path, qpos=self.qpos, qvel=self.qvel, site_pos=self.site_pos,
                            site_quat=self.site_quat, site_vel=self.site_vel, com=self.com,
                            contact=self.contact, cycle_shift=self.cycle_shift,
                            meta=np.asarray(json.dumps(meta)))
        return path

    @staticmethod
    def load(path) -> "Reference":
        """Read a file written by :meth:`save`; clear errors for missing or foreign files."""
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"reference file {str(path)!r} does not exist")
        with np.load(path, allow_pickle=False) as z:
            missing = {"qpos", "qvel", "site_pos", "site_quat", "site_vel", "com", "contact",
                       "cycle_shift", "meta"} - set(z.files)
            if missing:
                raise ValueError(f"{path} is not a husls reference file (missing {sorted(missing)})")
            meta = json.loads(str(z["meta"]))
            if meta["sites"] != list(SITE_KEYS) or meta["joints"] != list(C.H1_POLICY_JOINTS):
                raise ValueError(f"{path} was written for other joints/sites: {meta['sites']}")
            return Reference(float(meta["dt"]), z["qpos"], z["qvel"], z["site_pos"],
                             z["site_quat"], z["site_vel"], z["com"], z["contact"].astype(bool),
                             bool(meta["loop"]), z["cycle_shift"], meta["source"])


# ------------------------------------------------------------------------ features --
def relative_site_features(site_xpos, site_xquat, ref: int, xp=np):
    """Site positions (..., S, 3) and orientations (..., S, 4) in the frame of site ``ref``.

    Inputs are world-frame site positions (..., S, 3) and quaternions (..., S, 4). Shared by
    the reference (numpy) and the environment (``xp=jax.numpy``).
    """
    p0 = site_xpos[..., ref:ref + 1, :]
    q0 = site_xquat[..., ref:ref + 1, :]
    inv = Q.conj(q0, xp)
    rel_pos = Q.rotate(xp.broadcast_to(inv, site_xquat.shape), site_xpos - p0, xp)
    rel_quat = Q.mul(xp.broadcast_to(inv, site_xquat.shape), site_xquat, xp)
    return rel_pos, rel_quat


def site_world_poses(model: mujoco.MjModel, data: mujoco.MjData, site_ids) -> tuple:
    """World positions (S, 3) and quaternions (S, 4) of sites (kinematics must be current)."""
    pos = data.site_xpos[site_ids].copy()
    quat = np.empty((len(site_ids), 4))
    for k, sid in enumerate(site_ids):
        mujoco.mju_mat2Quat(quat[k], data.site_xmat[sid])
    return pos, quat


def kinematic_features(model: mujoco.MjModel, site_ids, qpos_h1: np.ndarray, qpos_adr) -> dict:
    """Forward kinematics of every frame: world site poses and whole-body CoM.

    ``qpos_h1`` is (T, 18); ``qpos_adr`` maps its columns into the model's qpos.
    """
    data = mujoco.MjData(model)
    n = len(qpos_h1)
    out = {"site_xpos": np.empty((n, len(site_ids), 3)), "site_xquat": np.empty((n, len(site_ids), 4)),
           "com": np.empty((n, 3))}
    for t in range(n):
        data.qpos[:] = model.qpos0
        data.qpos[qpos_adr] = qpos_h1[t]
        mujoco.mj_kinematics(model, data)
        mujoco.mj_comPos(model, data)
        out["site_xpos"][t], out["site_xquat"][t] = site_world_poses(model, data, site_ids)
        out["com"][t] = data.subtree_com[0]
    return out


def estimate_contact(foot_z: np.ndarray, foot_speed: np.ndarray, height: float = 0.02,
                     speed: float = 0.2) -> np.ndarray:
    """Stance flags (T, 2): foot site below ``height`` m and slower than ``speed`` m/s."""
    return (foot_z < height) & (foot_speed < speed)


def build_reference(clip: Clip, dt: float = C.CONTROL_DT, loop: bool = False,
                    cycle_shift=None, contact: np.ndarray | None = None,
                    source: str = "", robot=None) -> Reference:
    """Turn a raw clip into a :class:`Reference` at ``1/dt`` Hz.

    Resamples (unless the clip is already at that rate), differentiates (periodically when
    ``loop``; ``cycle_shift`` (3,) m is the root translation over one cycle) and computes the
    site features by forward kinematics of the baseline H1 (``robot``, built if not given).
    ``contact`` (T, 2) overrides the stance estimate from foot height and speed.
    """
    if not dt > 0:
        raise ValueError(f"dt {dt!r} must be > 0")
    if abs(clip.fps * dt - 1.0) > 1e-9:
        clip = resample(clip, 1.0 / dt)
    robot = robot or build_robot("baseline")
    shift = np.zeros(3) if cycle_shift is None else np.asarray(cycle_shift, float)
    qpos = h1_qpos(clip)
    qpos_adr = np.r_[0:7, robot.idx.qpos_policy]
    site_ids = [robot.idx.sites[k] for k in SITE_KEYS]
    fk = kinematic_features(robot.model, site_ids, qpos, qpos_adr)
    per = shift if loop else None
    lin = _diff(qpos[:, :3], dt, per)
    ang = root_angular_velocity(clip.root_quat, dt, periodic=loop)
    jnt = _diff(qpos[:, 7:], dt, np.zeros(qpos.shape[1] - 7) if loop else None)
    ref_i = SITE_KEYS.index(REF_SITE)
    rel_pos, rel_quat = relative_site_features(fk["site_xpos"], fk["site_xquat"], ref_i)
    site_vel = _diff(rel_pos, dt, np.zeros_like(rel_pos[0]) if loop else None)
    if contact is None:
        feet = [SITE_KEYS.index("left_foot"), SITE_KEYS.index("right_foot")]
        foot = fk["site_xpos"][:, feet]
        speed = np.linalg.norm(_diff(foot, dt, shift if loop else None), axis=-1)
        contact = estimate_contact(foot[..., 2], speed)
    return Reference(float(dt), qpos, np.concatenate([lin, ang, jnt], axis=1), rel_pos, rel_quat,
                     site_vel, fk["com"], np.asarray(contact, bool), loop, shift, source)
