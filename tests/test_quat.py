"""husls_lib.quat against MuJoCo's own quaternion routines."""
import mujoco
import numpy as np
import pytest

from husls_lib import quat as Q


@pytest.fixture
def quats():
    return Q.normalize(np.random.default_rng(1).normal(size=(6, 4)))


def test_mul_and_rotate_match_mujoco(quats):
    v = np.array([0.3, -1.0, 2.0])
    for a, b in zip(quats[:3], quats[3:]):
        ref = np.empty(4)
        mujoco.mju_mulQuat(ref, a, b)
        np.testing.assert_allclose(Q.mul(a, b), ref, atol=1e-12)
        rv = np.empty(3)
        mujoco.mju_rotVecQuat(rv, v, a)
        np.testing.assert_allclose(Q.rotate(a, v), rv, atol=1e-12)


def test_axis_angle_round_trip_and_angular_velocity(quats):
    v = Q.to_axis_angle(quats)
    assert np.all(np.linalg.norm(v, axis=1) <= np.pi + 1e-12)
    np.testing.assert_allclose(Q.angle_between(Q.from_axis_angle(v), quats), 0, atol=1e-7)
    w = np.array([0.2, -0.5, 1.0])
    q1 = Q.mul(quats[0], Q.from_axis_angle(w * 0.01))  # body-frame rotation for 0.01 s
    np.testing.assert_allclose(Q.angular_velocity(quats[0], q1, 0.01), w, atol=1e-9)
    ref = np.empty(3)
    mujoco.mju_subQuat(ref, q1, quats[0])
    np.testing.assert_allclose(Q.angular_velocity(quats[0], q1, 1.0), ref, atol=1e-9)


def test_euler_and_slerp():
    q = Q.from_euler_xyz(0.1, -0.2, 0.3)
    np.testing.assert_allclose(Q.to_euler_xyz(q), (0.1, -0.2, 0.3), atol=1e-12)
    a, b = Q.from_euler_xyz(0, 0, 0.0), Q.from_euler_xyz(0, 0, 1.0)
    np.testing.assert_allclose(Q.to_euler_xyz(Q.slerp(a, b, 0.25))[2], 0.25, atol=1e-12)
    np.testing.assert_allclose(Q.slerp(a, -b, 1.0) * np.sign(Q.slerp(a, -b, 1.0)[0]), b, atol=1e-12)
