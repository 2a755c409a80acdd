"""The pelvis-relative stance goal (policy/goal_frame.py): exact inverse, known values, the
property it exists for (moving robot and goal together leaves the relative goal unchanged),
the per-step mix of the "subtask" frame, and the wrists' "place" frame."""

from __future__ import annotations

import math

import numpy as np
import torch

from equivdp3.policy.goal_frame import (
    from_planned,
    from_planned_beside,
    goal_to_pelvis,
    goal_to_world,
    to_planned,
    to_planned_beside,
    wrists_from_place,
    wrists_to_place,
)
from equivdp3.spec import COMMAND_DIM, STATE_DIM, Command, State


def _state(x, y, yaw):
    """(B, T_obs=2, 28) states whose last step has the pelvis at (x, y) facing yaw."""
    s = torch.randn(len(x), 2, STATE_DIM, dtype=torch.float64)
    s[:, -1, State.BASE_POS] = torch.stack([x, y, torch.full_like(x, 0.75)], -1)
    half = yaw / 2
    quat = [torch.cos(half), torch.zeros_like(x), torch.zeros_like(x), torch.sin(half)]
    s[:, -1, State.BASE_QUAT] = torch.stack(quat, -1)
    return s


def _actions(b, goal):
    a = torch.randn(b, 16, COMMAND_DIM, dtype=torch.float64)
    a[..., Command.BASE_GOAL] = goal
    return a


def test_goal_seen_from_the_pelvis_known_values_and_exact_inverse():
    one = torch.ones(1, dtype=torch.float64)
    state = _state(one, 2 * one, math.pi / 2 * one)  # at (1, 2), facing +y
    action = _actions(1, torch.tensor([1.0, 3.0, math.pi / 2 + 0.1], dtype=torch.float64))
    local = goal_to_pelvis(action, state)
    torch.testing.assert_close(
        local[0, 0, Command.BASE_GOAL], torch.tensor([1.0, 0.0, 0.1], dtype=torch.float64)
    )
    others = [i for i in range(COMMAND_DIM) if i not in range(COMMAND_DIM)[Command.BASE_GOAL]]
    assert torch.equal(local[..., others], action[..., others])
    g = torch.Generator().manual_seed(0)
    x, y, yaw = (torch.rand(64, generator=g, dtype=torch.float64) * 6 - 3 for _ in range(3))
    state = _state(x, y, yaw)
    goal = torch.rand(64, 16, 3, generator=g, dtype=torch.float64) * 6 - 3
    action = _actions(64, goal)
    back = goal_to_world(goal_to_pelvis(action, state), state)
    torch.testing.assert_close(back, action, atol=1e-12, rtol=0)


def test_moving_robot_and_goal_together_leaves_the_relative_goal_unchanged():
    g = torch.Generator().manual_seed(1)
    x, y, yaw = (torch.rand(32, generator=g, dtype=torch.float64) * 2 - 1 for _ in range(3))
    goal = torch.rand(32, 16, 3, generator=g, dtype=torch.float64) * 2 - 1
    dx, dy, dyaw = 0.7, -1.3, 2.4  # one planar motion of the whole scene
    c, s = math.cos(dyaw), math.sin(dyaw)

    def moved(px, py):
        return c * px - s * py + dx, s * px + c * py + dy

    mx, my = moved(x, y)
    gx, gy = moved(goal[..., 0], goal[..., 1])
    moved_goal = torch.stack([gx, gy, goal[..., 2] + dyaw], -1)
    a = goal_to_pelvis(_actions(32, goal), _state(x, y, yaw))
    b = goal_to_pelvis(_actions(32, moved_goal), _state(mx, my, yaw + dyaw))
    torch.testing.assert_close(
        a[..., Command.BASE_GOAL], b[..., Command.BASE_GOAL], atol=1e-12, rtol=0
    )
    assert float(a[..., Command.BASE_GOAL].abs().max()) < 2 * np.sqrt(2) + 1e-9


def test_the_subtask_frame_keeps_flagged_goals_in_the_world_and_inverts_exactly():
    g = torch.Generator().manual_seed(2)
    x, y, yaw = (torch.rand(8, generator=g, dtype=torch.float64) * 4 - 2 for _ in range(3))
    state = _state(x, y, yaw)
    action = _actions(8, torch.rand(8, 16, 3, generator=g, dtype=torch.float64) * 4 - 2)
    world = torch.rand(8, 16, generator=g) > 0.5
    planned = to_planned(action, state, world)
    assert planned.shape == (8, 16, COMMAND_DIM + 1)
    torch.testing.assert_close(planned[..., -1], world.double())
    assert torch.equal(planned[..., :-1][world], action[world])
    relative = goal_to_pelvis(action, state)
    assert torch.equal(planned[..., :-1][~world], relative[~world])
    assert not torch.allclose(relative[~world], action[~world])
    torch.testing.assert_close(from_planned(planned, state), action, atol=1e-12, rtol=0)


def test_the_place_frame_moves_only_the_flagged_wrists_xy_and_inverts_exactly():
    """From the carry on both wrists' x, y are relative to the episode's place goal, every
    other entry as recorded; the same goal given back restores the command, and moving the
    bin and the carry together leaves the planned window unchanged."""
    g = torch.Generator().manual_seed(3)
    action = torch.randn(4, 16, COMMAND_DIM, generator=g, dtype=torch.float64)
    goal = torch.rand(4, 2, generator=g, dtype=torch.float64)
    place = torch.zeros(4, 16)
    place[:, 9:] = 1.0
    planned = wrists_to_place(action, place, goal[:, None].expand(-1, 16, -1))
    assert planned.shape == (4, 16, COMMAND_DIM + 1)
    torch.testing.assert_close(planned[..., -1], place.double())
    for wrist in (Command.LEFT_WRIST_POS, Command.RIGHT_WRIST_POS):
        xy = slice(wrist.start, wrist.start + 2)
        torch.testing.assert_close(planned[:, 9:, xy], action[:, 9:, xy] - goal[:, None])
    kept = torch.ones(COMMAND_DIM, dtype=torch.bool)
    kept[[Command.LEFT_WRIST_POS.start, Command.LEFT_WRIST_POS.start + 1]] = False
    kept[[Command.RIGHT_WRIST_POS.start, Command.RIGHT_WRIST_POS.start + 1]] = False
    assert torch.equal(planned[:, 9:, :-1][..., kept], action[:, 9:][..., kept])
    assert torch.equal(planned[:, :9, :-1], action[:, :9])
    torch.testing.assert_close(wrists_from_place(planned, goal), action, atol=1e-12, rtol=0)
    shift = torch.tensor([0.05, -0.1], dtype=torch.float64)
    carried = action.clone()
    for wrist in (Command.LEFT_WRIST_POS, Command.RIGHT_WRIST_POS):
        carried[:, 9:, wrist.start : wrist.start + 2] += shift
    again = wrists_to_place(carried, place, (goal + shift)[:, None].expand(-1, 16, -1))
    torch.testing.assert_close(again, planned, atol=1e-12, rtol=0)


def _flagged_walk(seed: int):
    """8 random pelvis poses, their 16-step windows with world goals flagged from step 10 on,
    and an anchor point each: (state, action, world, anchor, pelvis yaw)."""
    g = torch.Generator().manual_seed(seed)
    x, y, yaw = (torch.rand(8, generator=g, dtype=torch.float64) * 4 - 2 for _ in range(3))
    action = _actions(8, torch.rand(8, 16, 3, generator=g, dtype=torch.float64) * 4 - 2)
    world = torch.zeros(8, 16, dtype=torch.bool)
    world[:, 10:] = True
    anchor = torch.rand(8, 2, generator=g, dtype=torch.float64)
    return _state(x, y, yaw), action, world, anchor, yaw


def test_the_keypoint_frame_plans_the_walk_from_the_grasp_point_and_inverts_exactly():
    """``goal_frame="keypoint"``: the relative steps' goal x, y are planned from an anchor
    seen from the pelvis and their yaw as recorded (the world steps as in the subtask
    frame), the same anchor given back restores the command, and a box moved along the
    shelf with its stance (the grasp point and the goal together) leaves the planned window
    unchanged."""
    state, action, world, anchor, yaw = _flagged_walk(4)
    planned = to_planned(action, state, world, anchor)
    subtask = to_planned(action, state, world)
    goal = range(COMMAND_DIM)[Command.BASE_GOAL]
    torch.testing.assert_close(
        planned[:, :10, goal[:2]], subtask[:, :10, goal[:2]] - anchor[:, None]
    )
    assert torch.equal(planned[:, :10, goal[2]], action[:, :10, goal[2]])
    others = [i for i in range(COMMAND_DIM + 1) if i not in goal]
    assert torch.equal(planned[:, :10][..., others], subtask[:, :10][..., others])
    assert torch.equal(planned[:, 10:], subtask[:, 10:])
    torch.testing.assert_close(from_planned(planned, state, anchor), action, atol=1e-12, rtol=0)
    along = torch.stack([-torch.sin(yaw), torch.cos(yaw)], -1) * 0.3  # 30 cm along the pelvis's y
    moved = action.clone()
    moved[..., goal[:2]] += along[:, None]
    again = to_planned(moved, state, world, anchor + torch.tensor([0.0, 0.3], dtype=torch.float64))
    torch.testing.assert_close(again[:, :10], planned[:, :10], atol=1e-12, rtol=0)


def test_the_keypoint_world_frame_keeps_every_goal_and_plans_the_walk_beside_it():
    """``goal_frame="keypoint_world"``: the recorded action comes first, unchanged; the two
    entries beside it are the "keypoint" frame's x, y on the unflagged steps and 0 on the
    flagged ones; the flag is last; the same anchor given back restores the command, and
    the walk is read from the relative entries, not the world ones."""
    state, action, world, anchor, _ = _flagged_walk(5)
    planned = to_planned_beside(action, state, world, anchor)
    assert planned.shape == (8, 16, COMMAND_DIM + 3)
    assert torch.equal(planned[..., :COMMAND_DIM], action)
    goal_xy = list(range(COMMAND_DIM)[Command.BASE_GOAL])[:2]
    keypoint = to_planned(action, state, world, anchor)
    assert torch.equal(planned[:, :10, COMMAND_DIM : COMMAND_DIM + 2], keypoint[:, :10, goal_xy])
    assert not planned[:, 10:, COMMAND_DIM : COMMAND_DIM + 2].any()
    assert torch.equal(planned[..., -1], world.double())
    torch.testing.assert_close(
        from_planned_beside(planned, state, anchor), action, atol=1e-12, rtol=0
    )
    wrong = planned.clone()
    wrong[:, :, goal_xy] += 1.0  # the world entries moved: the walk's steps do not follow
    back = from_planned_beside(wrong, state, anchor)
    torch.testing.assert_close(back[:, :10], action[:, :10], atol=1e-12, rtol=0)
    torch.testing.assert_close(back[:, 10:], wrong[:, 10:, :COMMAND_DIM])
