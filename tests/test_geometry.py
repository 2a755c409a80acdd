"""Pose maths: inverses, round trips, one and batched alike, canonical quaternions."""

from __future__ import annotations

import numpy as np
from scipy.spatial.transform import Rotation

from equivdp3 import geometry as geo


def _random_T(rng, n):
    out = np.zeros((n, 4, 4))
    out[:, :3, :3] = Rotation.random(n, random_state=rng).as_matrix()
    out[:, :3, 3] = rng.uniform(-1, 1, size=(n, 3))
    out[:, 3, 3] = 1.0
    return out


def test_inverse_and_pose_round_trip_batched_and_single():
    a_T_b = _random_T(np.random.default_rng(0), 6)
    eye = np.broadcast_to(np.eye(4), (6, 4, 4))
    np.testing.assert_allclose(a_T_b @ geo.inv_T(a_T_b), eye, atol=1e-12)
    poses = geo.T_to_pose(a_T_b)
    np.testing.assert_allclose(geo.pose_to_T(poses), a_T_b, atol=1e-12)
    assert (poses[:, 3] >= 0).all()  # canonical: w >= 0
    for i in range(6):  # a single pose gives what its row of the batch gives
        np.testing.assert_array_equal(geo.T_to_pose(a_T_b[i]), poses[i])
        np.testing.assert_array_equal(geo.inv_T(a_T_b[i]), geo.inv_T(a_T_b)[i])


def test_quaternions_agree_with_scipy_near_half_turns_too():
    rng = np.random.default_rng(1)
    rots = Rotation.random(50, random_state=rng)
    half = Rotation.from_rotvec(np.pi * np.eye(3) * (1 - 1e-9))  # traces near -1
    for r in (rots, half):
        q = geo.mat_to_quat(r.as_matrix())
        want = r.as_quat(scalar_first=True)
        want = np.where(want[:, :1] < 0, -want, want)
        np.testing.assert_allclose(q, want, atol=1e-9)
        np.testing.assert_allclose(geo.quat_to_mat(q), r.as_matrix(), atol=1e-9)


def test_planar_poses_and_angles():
    t = geo.planar_T(0.3, -0.2, 2.5)
    np.testing.assert_allclose(geo.planar(t), [0.3, -0.2, 2.5], atol=1e-12)
    assert geo.yaw_of(t[:3, :3]) == np.float64(geo.planar(t)[2])
    assert geo.wrap_angle(3 * np.pi) == -np.pi and abs(geo.wrap_angle(-0.1) + 0.1) < 1e-15
    r = geo.axis_angle_to_mat([0, 0, 2.0], 0.7)
    np.testing.assert_allclose(r, geo.rot_z(0.7), atol=1e-12)


def test_planar_frames_match_the_matrix_maths_and_invert():
    rng = np.random.default_rng(3)
    poses = rng.uniform([-2, -2, -np.pi], [2, 2, np.pi], size=(20, 3))
    frames = rng.uniform([-2, -2, -np.pi], [2, 2, np.pi], size=(20, 3))
    local = geo.planar_in_frame(poses, frames)
    for p, f, got in zip(poses, frames, local, strict=True):
        want = geo.planar(geo.inv_T(geo.planar_T(*f)) @ geo.planar_T(*p))
        np.testing.assert_allclose(got, want, atol=1e-12)
    np.testing.assert_allclose(geo.planar_from_frame(local, frames), poses, atol=1e-12)
    one_frame = geo.planar_in_frame(poses[:, None], frames[0])  # broadcast (20, 1, 3) x (3,)
    np.testing.assert_allclose(one_frame[:, 0], geo.planar_in_frame(poses, frames[:1]), atol=0)
