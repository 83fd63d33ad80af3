"""Quaternion helpers, MuJoCo convention (w, x, y, z), vectorised over leading axes.

Every function takes ``xp`` (``numpy`` by default, or ``jax.numpy``) so the reference
pipeline (numpy) and the environment/reward (JAX) share one implementation.
"""
from __future__ import annotations

import numpy as np


def normalize(q, xp=np):
    """Unit quaternions (..., 4)."""
    return q / xp.linalg.norm(q, axis=-1, keepdims=True)


def conj(q, xp=np):
    """Conjugate (..., 4) = inverse of a unit quaternion."""
    return q * xp.asarray([1.0, -1.0, -1.0, -1.0])


def mul(a, b, xp=np):
    """Hamilton product a * b (..., 4): rotation b first, then a."""
    aw, ax, ay, az = (a[..., i] for i in range(4))
    bw, bx, by, bz = (b[..., i] for i in range(4))
    return xp.stack([aw * bw - ax * bx - ay * by - az * bz,
                     aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def rotate(q, v, xp=np):
    """Rotate vectors v (..., 3) by unit quaternions q (..., 4)."""
    w = q[..., :1]
    u = q[..., 1:]
    t = 2.0 * xp.cross(u, v)
    return v + w * t + xp.cross(u, t)


def to_axis_angle(q, xp=np):
    """Rotation vector (..., 3) = axis * angle (rad, in [0, pi]) of unit quaternions."""
    q = xp.where(q[..., :1] < 0, -q, q)  # shortest rotation
    s = xp.linalg.norm(q[..., 1:], axis=-1, keepdims=True)
    angle = 2.0 * xp.arctan2(s, q[..., :1])
    scale = xp.where(s > 1e-12, angle / xp.maximum(s, 1e-12), 2.0)  # small-angle limit
    return q[..., 1:] * scale


def from_axis_angle(v, xp=np):
    """Unit quaternion (..., 4) of rotation vectors v (..., 3) = axis * angle (rad)."""
    angle = xp.linalg.norm(v, axis=-1, keepdims=True)
    half = 0.5 * angle
    scale = xp.where(angle > 1e-12, xp.sin(half) / xp.maximum(angle, 1e-12), 0.5)
    return xp.concatenate([xp.cos(half), v * scale], axis=-1)


def angle_between(a, b, xp=np):
    """Rotation angle (...,) in rad between unit quaternions a and b."""
    d = xp.abs(xp.sum(a * b, axis=-1))
    return 2.0 * xp.arccos(xp.clip(d, 0.0, 1.0))


def slerp(a, b, t, xp=np):
    """Spherical interpolation between unit quaternions a, b (..., 4) at t (...,) in [0, 1]."""
    d = xp.sum(a * b, axis=-1, keepdims=True)
    b = xp.where(d < 0, -b, b)
    d = xp.abs(d)
    t = xp.asarray(t)[..., None]
    theta = xp.arccos(xp.clip(d, -1.0, 1.0))
    sin = xp.sin(theta)
    small = sin < 1e-8
    wa = xp.where(small, 1.0 - t, xp.sin((1.0 - t) * theta) / xp.where(small, 1.0, sin))
    wb = xp.where(small, t, xp.sin(t * theta) / xp.where(small, 1.0, sin))
    return normalize(wa * a + wb * b, xp)


def from_euler_xyz(roll, pitch, yaw, xp=np):
    """Unit quaternion (..., 4) of extrinsic x-y-z (roll, then pitch, then yaw) angles, rad."""
    cr, sr = xp.cos(roll / 2), xp.sin(roll / 2)
    cp, sp = xp.cos(pitch / 2), xp.sin(pitch / 2)
    cy, sy = xp.cos(yaw / 2), xp.sin(yaw / 2)
    return xp.stack([cr * cp * cy + sr * sp * sy, sr * cp * cy - cr * sp * sy,
                     cr * sp * cy + sr * cp * sy, cr * cp * sy - sr * sp * cy], axis=-1)


def to_euler_xyz(q, xp=np):
    """(roll, pitch, yaw) in rad, each (...,), inverse of :func:`from_euler_xyz`."""
    w, x, y, z = (q[..., i] for i in range(4))
    roll = xp.arctan2(2 * (w * x + y * z), 1 - 2 * (x * x + y * y))
    pitch = xp.arcsin(xp.clip(2 * (w * y - z * x), -1.0, 1.0))
    yaw = xp.arctan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return roll, pitch, yaw


def angular_velocity(q0, q1, dt, local=True, xp=np):
    """Angular velocity (..., 3) in rad/s taking q0 to q1 in ``dt`` s.

    ``local=True`` gives it in the body frame (MuJoCo's free-joint qvel convention),
    otherwise in the world frame.
    """
    rel = mul(conj(q0, xp), q1, xp) if local else mul(q1, conj(q0, xp), xp)
    return to_axis_angle(rel, xp) / dt


def heading(qpos) -> float:
    """rad: the floating base's heading (yaw) in a state ``qpos`` (nq,) (its quaternion at 3:7)."""
    return float(to_euler_xyz(np.asarray(qpos[3:7]))[2])


def rot_z(psi: float) -> np.ndarray:
    """(3, 3): the rotation by ``psi`` rad about world z."""
    c, s = np.cos(psi), np.sin(psi)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
