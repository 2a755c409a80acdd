"""Rigid transforms as 4x4 matrices and (pos, wxyz quat) poses, named by frames: the one
place the package does pose maths (simulator, experts, MimicGen, locomotion).

``a_T_b`` maps points from frame b into frame a: ``p_a = a_T_b @ p_b``, so compositions read
``world_T_wrist = world_T_pelvis @ pelvis_T_wrist``. Quaternions are (w, x, y, z), canonical
with w >= 0 (``spec.canonical_quat``). Functions on poses take one or a batch (leading axes).
"""

from __future__ import annotations

import numpy as np

from equivdp3.spec import canonical_quat


def quat_to_mat(q: np.ndarray) -> np.ndarray:
    """(..., 4) wxyz quaternions (any norm) -> (..., 3, 3) rotation matrices."""
    q = np.asarray(q, dtype=np.float64)
    w, x, y, z = np.moveaxis(q / np.linalg.norm(q, axis=-1, keepdims=True), -1, 0)
    rows = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
        [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
        [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
    ]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def mat_to_quat(rot: np.ndarray) -> np.ndarray:
    """(..., 3, 3) rotation matrices -> (..., 4) canonical wxyz quaternions (Shepperd's
    method, robust near 180 deg)."""
    rot = np.asarray(rot, dtype=np.float64)
    flat = rot.reshape(-1, 3, 3)
    q = np.array([_quat_from_trace(r) for r in flat])
    return canonical_quat(q).reshape(*rot.shape[:-2], 4)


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


def pose_to_T(pose7: np.ndarray) -> np.ndarray:
    """(..., 7) (x, y, z, qw, qx, qy, qz) -> (..., 4, 4)."""
    pose7 = np.asarray(pose7, dtype=np.float64)
    out = np.zeros((*pose7.shape[:-1], 4, 4))
    out[..., :3, :3] = quat_to_mat(pose7[..., 3:7])
    out[..., :3, 3] = pose7[..., :3]
    out[..., 3, 3] = 1.0
    return out


def T_to_pose(a_T_b: np.ndarray) -> np.ndarray:
    """(..., 4, 4) -> (..., 7) with canonical quaternions."""
    a_T_b = np.asarray(a_T_b, dtype=np.float64)
    return np.concatenate([a_T_b[..., :3, 3], mat_to_quat(a_T_b[..., :3, :3])], axis=-1)


def inv_T(a_T_b: np.ndarray) -> np.ndarray:
    """``b_T_a`` from ``a_T_b`` (rigid inverse), one or a batch (..., 4, 4)."""
    a_T_b = np.asarray(a_T_b, dtype=np.float64)
    rot_t = np.swapaxes(a_T_b[..., :3, :3], -1, -2)
    out = np.zeros_like(a_T_b)
    out[..., :3, :3] = rot_t
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", rot_t, a_T_b[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


def rot_z(yaw: float) -> np.ndarray:
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def yaw_of(rot: np.ndarray) -> float:
    """Heading (rotation about world z) of a rotation matrix."""
    return float(np.arctan2(rot[1, 0], rot[0, 0]))


def planar(a_T_b: np.ndarray) -> np.ndarray:
    """(..., 3) planar pose (x, y, yaw) of (..., 4, 4) transforms: translation in the plane,
    heading about z."""
    a_T_b = np.asarray(a_T_b, dtype=np.float64)
    yaw = np.arctan2(a_T_b[..., 1, 0], a_T_b[..., 0, 0])
    return np.stack([a_T_b[..., 0, 3], a_T_b[..., 1, 3], yaw], axis=-1)


def planar_T(x: float, y: float, yaw: float) -> np.ndarray:
    """The 4x4 transform of a planar pose (x, y, yaw)."""
    return make_T([x, y, 0.0], rot_z(yaw))


def wrap_angle(angle):
    """``angle`` in [-pi, pi): a float for a scalar, an array for an array."""
    wrapped = (np.asarray(angle, dtype=np.float64) + np.pi) % (2 * np.pi) - np.pi
    return float(wrapped) if wrapped.ndim == 0 else wrapped


def planar_in_frame(pose: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """(..., 3) planar poses (x, y, yaw), seen from the planar frames ``frame`` (..., 3),
    both given in the same parent frame (broadcast): ``planar(inv(F) @ P)`` without matrices."""
    pose, frame = np.asarray(pose, dtype=np.float64), np.asarray(frame, dtype=np.float64)
    dx, dy = pose[..., 0] - frame[..., 0], pose[..., 1] - frame[..., 1]
    c, s = np.cos(frame[..., 2]), np.sin(frame[..., 2])
    yaw = wrap_angle(pose[..., 2] - frame[..., 2])
    return np.stack(np.broadcast_arrays(c * dx + s * dy, -s * dx + c * dy, yaw), axis=-1)


def planar_from_frame(local: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """The inverse of ``planar_in_frame``: poses given in ``frame`` back in its parent."""
    local, frame = np.asarray(local, dtype=np.float64), np.asarray(frame, dtype=np.float64)
    c, s = np.cos(frame[..., 2]), np.sin(frame[..., 2])
    x = frame[..., 0] + c * local[..., 0] - s * local[..., 1]
    y = frame[..., 1] + s * local[..., 0] + c * local[..., 1]
    return np.stack(np.broadcast_arrays(x, y, wrap_angle(local[..., 2] + frame[..., 2])), axis=-1)


def axis_angle_to_mat(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation by ``angle`` (rad) about ``axis`` (any non-zero length; Rodrigues)."""
    x, y, z = np.asarray(axis, dtype=np.float64) / np.linalg.norm(axis)
    k = np.array([[0, -z, y], [z, 0, -x], [-y, x, 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)
