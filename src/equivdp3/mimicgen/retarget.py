"""Object-centric re-targeting of wrist targets and stances (MimicGen's core transform).

A source segment's wrist targets are world poses ``world_T_wrist_src[t]`` (the command is in
the pelvis frame, so ``world_T_wrist_src[t] = world_T_pelvis_src[t] @ pelvis_T_wrist_cmd[t]``).
For a new scene whose reference object sits at ``world_T_obj_new`` instead of
``world_T_obj_src`` (both read when the subtask starts), the targets keep their pose relative
to the object:

    world_T_wrist_new[t] = world_T_obj_new @ inv(world_T_obj_src) @ world_T_wrist_src[t]

and are commanded in the pelvis frame at execution time,
``pelvis_T_wrist_cmd_new[t] = inv(world_T_pelvis_now) @ world_T_wrist_new[t]``, so a base that
moved (Task 1) or swayed is accounted for at every step. With the object where it was and the
pelvis where it was, the source command comes back unchanged; a rigid motion ``g`` of the
object moves every world target by the same ``g``.

All transforms are 4x4 (``a_T_b`` maps points from b to a, ``equivdp3.geometry``), batched
over leading axes.
"""

from __future__ import annotations

import numpy as np

from equivdp3.geometry import T_to_pose, inv_T, planar, pose_to_T
from equivdp3.spec import Command, State

C = Command


def world_T_pelvis_from_state(states: np.ndarray) -> np.ndarray:
    """The pelvis world pose of each 28-d state (``State.BASE_POS`` / ``BASE_QUAT``)."""
    states = np.asarray(states, dtype=np.float64)
    pose = np.concatenate([states[..., State.BASE_POS], states[..., State.BASE_QUAT]], axis=-1)
    return pose_to_T(pose)


def command_wrists_world(
    commands: np.ndarray, world_T_pelvis: np.ndarray
) -> tuple[np.ndarray, np.ndarray]:
    """Commanded wrist targets in the world: ``world_T_pelvis[t] @ pelvis_T_wrist_cmd[t]``."""
    commands = np.asarray(commands, dtype=np.float64)
    left = world_T_pelvis @ pose_to_T(commands[..., C.LEFT_WRIST])
    right = world_T_pelvis @ pose_to_T(commands[..., C.RIGHT_WRIST])
    return left, right


def retarget(
    world_T_obj_new: np.ndarray, world_T_obj_src: np.ndarray, world_T_eef_src: np.ndarray
) -> np.ndarray:
    """``world_T_obj_new @ inv(world_T_obj_src) @ world_T_eef_src`` (eef poses batched)."""
    new_T_src = np.asarray(world_T_obj_new, float) @ inv_T(world_T_obj_src)
    return new_T_src @ np.asarray(world_T_eef_src, dtype=np.float64)


def wrists_in_pelvis(
    command: np.ndarray,
    world_T_left: np.ndarray,
    world_T_right: np.ndarray,
    world_T_pelvis_now: np.ndarray,
) -> np.ndarray:
    """A copy of ``command`` whose wrist entries are the given world targets expressed in the
    current pelvis frame: ``inv(world_T_pelvis_now) @ world_T_wrist``."""
    out = np.array(command, dtype=np.float64)
    pelvis_T_world = inv_T(world_T_pelvis_now)
    out[..., C.LEFT_WRIST] = T_to_pose(pelvis_T_world @ world_T_left)
    out[..., C.RIGHT_WRIST] = T_to_pose(pelvis_T_world @ world_T_right)
    return out


def retarget_stance(
    world_T_obj_new: np.ndarray, world_T_obj_src: np.ndarray, world_T_pelvis_src: np.ndarray
) -> np.ndarray:
    """A source stance (pelvis pose) moved with its reference object, as planar (x, y, yaw).

    The walking robot controls only its planar pose, so the re-targeted stance is projected:
    for gravity-aligned object frames (``box_upright``, ``bin``) the projection is exact.
    """
    return planar(retarget(world_T_obj_new, world_T_obj_src, world_T_pelvis_src))


def pose_distance(a_T_obj: np.ndarray, b_T_obj: np.ndarray, rot_weight: float = 1.0) -> float:
    """``||p_a - p_b|| + rot_weight * angle(R_a^T R_b)`` (metres + radians), the nearest-source
    metric of MimicGen's object-based selection."""
    a_T_obj, b_T_obj = np.asarray(a_T_obj, float), np.asarray(b_T_obj, float)
    dp = float(np.linalg.norm(a_T_obj[:3, 3] - b_T_obj[:3, 3]))
    rel = a_T_obj[:3, :3].T @ b_T_obj[:3, :3]
    angle = float(np.arccos(np.clip((np.trace(rel) - 1.0) / 2.0, -1.0, 1.0)))
    return dp + rot_weight * angle


def interpolate_T(a_T_b0: np.ndarray, a_T_b1: np.ndarray, fractions: np.ndarray) -> np.ndarray:
    """Poses between two transforms at ``fractions`` in [0, 1]: linear in position, slerp in
    rotation (MimicGen's interpolation from the last target into a new segment)."""
    from scipy.spatial.transform import Rotation, Slerp

    fractions = np.asarray(fractions, dtype=np.float64)
    rots = Rotation.from_matrix(np.stack([a_T_b0[:3, :3], a_T_b1[:3, :3]]))
    out = np.zeros((len(fractions), 4, 4))
    out[:, :3, :3] = Slerp([0.0, 1.0], rots)(fractions).as_matrix()
    out[:, :3, 3] = (1 - fractions)[:, None] * a_T_b0[:3, 3] + fractions[:, None] * a_T_b1[:3, 3]
    out[:, 3, 3] = 1.0
    return out
