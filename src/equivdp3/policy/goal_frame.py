"""The frame the planner predicts a stance task's pelvis goal in (``PlannerConfig.goal_frame``).

The datasets and the simulator keep command entries 16-18 of a stance task as a pelvis goal
(x, y, yaw) in the world. With ``goal_frame="pelvis"`` the planner learns and samples that
goal relative to the pelvis's planar pose at the window's current observation (state entries
21-27), and ``sample`` turns it back into the world frame. The cloud is egocentric, so "where
to stand, seen from where I stand" is what an encoder can read off it; the world goal asks it
to add that offset to a world pose it only gets from the state. This is the relative-action
representation of UMI (Chi et al., 2024), a departure from DP3, whose actions are absolute.
The maths is ``geometry``'s (float64 numpy); these wrappers carry batched planner tensors.

``goal_frame="subtask"`` mixes the two per step. A pelvis-relative goal brought EquivDP3 to
Task 1's box in every episode and then dropped most boxes beside the bin, whose place is a
constant only in the world (docs/learning.md). So in the task's ``world_goal_subtasks`` (the
carry and the place) the goal stays as recorded, elsewhere it is relative, and the planner
predicts one more entry per step, the flag saying which (1: world): it is part of the
denoised window, so the planner decides the phase from what it observes, and ``sample``
reads the frame of each step from its own flag. Measured, it is not the default: near the
box the relative goal falls inside the stance tracker's stop tolerance and the robot stalls
(docs/results/task1-long-subtask).

``goal_frame="keypoint"`` is the subtask frame with the relative steps' goal x, y planned
from the grasp point instead of the pelvis, and their yaw in the world: training subtracts
the demo's grasp point seen from the current pelvis (the window's ``grasp_point``), ``sample``
adds the first keypoint of the current cloud, which ``keypoint_target="grasp"`` teaches to
lie on it. Why: the stance in front of a box is the box's grasp point plus an offset nearly
the same in every demo, so the U-Net plans a near-constant offset, neither composing a world
pose from a keypoint it sees from the pelvis (the world goal) nor shrinking towards zero as
the robot nears the box (the subtask frame's stall); where the box is comes from an
equivariant point. The yaw stays in the world because a yaw relative to the pelvis shrinks
the same way (measured: with it the robot stood 0.01-0.20 rad off the box's yaw, code
0d3740f, docs/results/task1-deep-grasp-keypoint-relyaw). Measured, it is not the default:
the planner lifts more boxes and then holds them over the bin (docs/learning.md).

``goal_frame="keypoint_world"`` plans both: every step's goal as recorded (the world frame's
entries, unchanged), and beside them two entries with the walk's goal x, y relative to the
grasp point (0 on the flagged steps) and the flag; ``sample`` reads an unflagged step's goal
x, y from those two plus the first keypoint, its yaw and every flagged step's goal from the
world entries. Why: with the walk's goal in another frame the planners seldom start the
lowering at the bin (offline, on the demos' own observations 24 steps into the place, the
world-frame planners plan it in 75-88 % of draws, the flagged frames in 0-50 %), so the
world frame's entries are kept as they are and the keypoint's only added. Measured, it is
not the default: offline it plans the lowering in 62 %, closed loop it lifts 4 boxes of 50
(docs/results/task1-deep-grasp-keypoint-world).

``PlannerConfig.wrist_frame="place"`` does the same for the wrists of a task that stands
(Task 2): from the carry on (the window's ``place_frame`` flags, 1 there), both wrists' x, y
are planned relative to the place goal, elsewhere as recorded, with the flag appended.
Training subtracts the demo's own goal (``place_goal``); ``sample`` adds the first keypoint
of the current cloud, which ``keypoint_goal_weight`` teaches to lie on that goal. Why: the
carry's targets are the bin's place plus an offset the demos share, so the U-Net need not
learn to read a position out of its conditioning; that is left to an equivariant point
(an equivariant action head for the carry, the paper's own future work).
"""

from __future__ import annotations

import numpy as np
import torch

from equivdp3 import geometry as tf
from equivdp3.spec import Command, State


def _numpy(t: torch.Tensor) -> np.ndarray:
    return t.detach().to("cpu", torch.float64).numpy()


def pelvis_planar(states: np.ndarray) -> np.ndarray:
    """(..., S) states -> the pelvis's planar pose (x, y, yaw) in the world, (..., 3)."""
    pose7 = np.concatenate([states[..., State.BASE_POS], states[..., State.BASE_QUAT]], axis=-1)
    return tf.planar(tf.pose_to_T(pose7))


def _reframe(action: torch.Tensor, state: torch.Tensor, maths) -> torch.Tensor:
    pelvis = pelvis_planar(_numpy(state[:, -1]))[:, None]  # (B, 1, 3)
    goal = maths(_numpy(action[..., Command.BASE_GOAL]), pelvis)
    out = action.clone()
    out[..., Command.BASE_GOAL] = torch.as_tensor(goal, dtype=action.dtype, device=action.device)
    return out


def goal_to_pelvis(action: torch.Tensor, state: torch.Tensor) -> torch.Tensor:
    """action (B, H, A) with world goals, state (B, T_obs, S) -> the same with the goal in the
    frame of the current pelvis (a copy; the other entries untouched)."""
    return _reframe(action, state, tf.planar_in_frame)


def goal_to_world(action: torch.Tensor, state: torch.Tensor) -> torch.Tensor:
    """The inverse of ``goal_to_pelvis``."""
    return _reframe(action, state, tf.planar_from_frame)


GOAL_XY = [Command.BASE_GOAL.start, Command.BASE_GOAL.start + 1]
GOAL_YAW = Command.BASE_GOAL.start + 2


def to_planned(
    action: torch.Tensor,
    state: torch.Tensor,
    world: torch.Tensor,
    anchor: torch.Tensor | None = None,
) -> torch.Tensor:
    """``goal_frame="subtask"``: action (B, H, A) with world goals and world (B, H), 1 where
    the step's goal stays in the world -> (B, H, A + 1), the others' goal relative to the
    current pelvis and the flag appended. ``anchor`` (B, 2), a point seen from the current
    pelvis (``goal_frame="keypoint"``: the grasp point): the others' goal x, y relative to
    it instead, and their yaw in the world."""
    flag = world.to(action.dtype)[..., None]
    relative = goal_to_pelvis(action, state)
    if anchor is not None:
        relative[..., GOAL_XY] -= anchor.to(action.dtype)[:, None]
        relative[..., GOAL_YAW] = action[..., GOAL_YAW]
    return torch.cat([torch.where(flag > 0.5, action, relative), flag], dim=-1)


def from_planned(
    planned: torch.Tensor, state: torch.Tensor, anchor: torch.Tensor | None = None
) -> torch.Tensor:
    """The inverse of ``to_planned`` for a sampled window (B, H, A + 1) -> (B, H, A) with
    world goals: a step's goal is read as world where its flag is above one half, else as
    relative to the pelvis, or to ``anchor`` (the first keypoint, for "keypoint")."""
    action, flag = planned[..., :-1], planned[..., -1:]
    if anchor is None:
        relative = goal_to_world(action, state)
    else:
        shifted = action.clone()
        shifted[..., GOAL_XY] += anchor.to(action.dtype)[:, None]
        relative = goal_to_world(shifted, state)
        relative[..., GOAL_YAW] = action[..., GOAL_YAW]
    return torch.where(flag > 0.5, action, relative)


def to_planned_beside(
    action: torch.Tensor, state: torch.Tensor, world: torch.Tensor, anchor: torch.Tensor
) -> torch.Tensor:
    """``goal_frame="keypoint_world"``: action (B, H, A) with world goals, world (B, H) 1
    where the step's goal is a world one, anchor (B, 2) seen from the current pelvis ->
    (B, H, A + 3): the action as recorded, the unflagged steps' goal x, y relative to the
    anchor (0 on the flagged ones), the flag."""
    flag = world.to(action.dtype)[..., None]
    relative = goal_to_pelvis(action, state)[..., GOAL_XY] - anchor.to(action.dtype)[:, None]
    relative = torch.where(flag > 0.5, torch.zeros_like(relative), relative)
    return torch.cat([action, relative, flag], dim=-1)


def from_planned_beside(
    planned: torch.Tensor, state: torch.Tensor, anchor: torch.Tensor
) -> torch.Tensor:
    """The inverse of ``to_planned_beside`` for a sampled window (B, H, A + 3) -> (B, H, A):
    an unflagged step's goal x, y is ``anchor`` (the first keypoint) plus its relative
    entries, seen from the pelvis, its yaw the world entry's; a flagged step is read as
    planned."""
    action, relative, flag = planned[..., :-3], planned[..., -3:-1], planned[..., -1:]
    walk = action.clone()
    walk[..., GOAL_XY] = relative + anchor.to(action.dtype)[:, None]
    walk = goal_to_world(walk, state)
    walk[..., GOAL_YAW] = action[..., GOAL_YAW]
    return torch.where(flag > 0.5, action, walk)


WRIST_XY = [Command.LEFT_WRIST_POS.start, Command.LEFT_WRIST_POS.start + 1]
WRIST_XY += [Command.RIGHT_WRIST_POS.start, Command.RIGHT_WRIST_POS.start + 1]


def _shift_wrists(action: torch.Tensor, flag: torch.Tensor, goal: torch.Tensor, sign: float):
    """action (B, H, A) with ``sign * goal`` (B, H, 2) added to both wrists' x, y where
    flag (B, H, 1) is above one half (a copy)."""
    out = action.clone()
    shift = torch.where(flag > 0.5, sign * goal.to(action.dtype), torch.zeros_like(goal))
    out[..., WRIST_XY] = action[..., WRIST_XY] + shift.repeat(1, 1, 2)
    return out


def wrists_to_place(action: torch.Tensor, place: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
    """``wrist_frame="place"``: action (B, H, A), place (B, H) 1 from the carry on, goal
    (B, H, 2) -> (B, H, A + 1), the flagged steps' wrist x, y relative to the goal and the
    flag appended."""
    flag = place.to(action.dtype)[..., None]
    return torch.cat([_shift_wrists(action, flag, goal, -1.0), flag], dim=-1)


def wrists_from_place(planned: torch.Tensor, goal: torch.Tensor) -> torch.Tensor:
    """The inverse of ``wrists_to_place`` for a sampled window (B, H, A + 1) and a goal
    (B, 2) -> (B, H, A): a step's wrists are read as relative where its flag is above one
    half."""
    action, flag = planned[..., :-1], planned[..., -1:]
    return _shift_wrists(action, flag, goal[:, None].expand(-1, action.shape[1], -1), 1.0)
