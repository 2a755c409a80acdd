"""Rigid transforms as 4x4 matrices and (pos, wxyz quat) poses, named by frames.

``a_T_b`` maps points from frame b into frame a: ``p_a = a_T_b @ p_b``, so compositions read
``world_T_wrist = world_T_pelvis @ pelvis_T_wrist``. Quaternions are (w, x, y, z).
"""

from __future__ import annotations

import numpy as np


def quat_to_mat(q: np.ndarray) -> np.ndarray:
    w, x, y, z = np.asarray(q, float) / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def mat_to_quat(r: np.ndarray) -> np.ndarray:
    """Rotation matrix -> canonical wxyz quaternion (Shepperd's method, robust near 180 deg)."""
    r = np.asarray(r, float)
    q = _quat_from_trace(r)
    if q[0] < 0:
        q = -q
    return q


def _quat_from_trace(r: np.ndarray) -> np.ndarray:
    t = np.trace(r)
    if t > 0:
        s = 2.0 * np.sqrt(t + 1.0)
        q = [0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s]
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * np.sqrt(max(1.0 + r[i, i] - r[j, j] - r[k, k], 1e-12))
        q = np.empty(4)
        q[0] = (r[k, j] - r[j, k]) / s
        q[1 + i] = 0.25 * s
        q[1 + j] = (r[j, i] + r[i, j]) / s
        q[1 + k] = (r[k, i] + r[i, k]) / s
    q = np.asarray(q)
    return q / np.sqrt(q @ q)


_EYE4 = np.eye(4)


def make_T(pos, rot) -> np.ndarray:
    out = _EYE4.copy()
    out[:3, :3] = rot
    out[:3, 3] = pos
    return out


def pose_to_T(pose7) -> np.ndarray:
    """(x, y, z, qw, qx, qy, qz) -> 4x4."""
    pose7 = np.asarray(pose7, float)
    return make_T(pose7[:3], quat_to_mat(pose7[3:7]))


def T_to_pose(a_T_b: np.ndarray) -> np.ndarray:
    """4x4 -> (x, y, z, qw, qx, qy, qz) with a canonical quaternion."""
    return np.concatenate([a_T_b[:3, 3], mat_to_quat(a_T_b[:3, :3])])


def inv_T(a_T_b: np.ndarray) -> np.ndarray:
    """b_T_a from a_T_b (rigid inverse)."""
    out = _EYE4.copy()
    rot = a_T_b[:3, :3]
    out[:3, :3] = rot.T
    out[:3, 3] = -rot.T @ a_T_b[:3, 3]
    return out


def rot_z(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def yaw_of(rot: np.ndarray) -> float:
    """Heading (rotation about world z) of a rotation matrix."""
    return float(np.arctan2(rot[1, 0], rot[0, 0]))


def axis_angle_to_mat(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation by ``angle`` (rad) about ``axis`` (any non-zero length; Rodrigues)."""
    x, y, z = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)
