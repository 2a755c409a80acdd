"""The frame the planner predicts a stance task's pelvis goal in (``PlannerConfig.goal_frame``).

The datasets and the simulator keep command entries 16-18 of a stance task as a pelvis goal
(x, y, yaw) in the world. With ``goal_frame="pelvis"`` the planner learns and samples that
goal relative to the pelvis's planar pose at the window's current observation (state entries
21-27), and ``sample`` turns it back into the world frame. The cloud is egocentric, so "where
to stand, seen from where I stand" is what an encoder can read off it; the world goal asks it
to add that offset to a world pose it only gets from the state. This is the relative-action
representation of UMI (Chi et al., 2024), a departure from DP3, whose actions are absolute.
"""

from __future__ import annotations

import math

import torch

from equivdp3.spec import Command, State


def _pelvis_planar(state: torch.Tensor) -> tuple[torch.Tensor, ...]:
    """(x, y, yaw) of the pelvis, each (B, 1), from the current (last) observation's state."""
    now = state[:, -1]
    pos, q = now[:, State.BASE_POS], now[:, State.BASE_QUAT]
    w, x, y, z = q.unbind(-1)
    yaw = torch.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    return pos[:, 0:1], pos[:, 1:2], yaw[:, None]


def _wrap(angle: torch.Tensor) -> torch.Tensor:
    return torch.remainder(angle + math.pi, 2 * math.pi) - math.pi


def goal_to_pelvis(action: torch.Tensor, state: torch.Tensor) -> torch.Tensor:
    """action (B, H, A) with world goals, state (B, T_obs, S) -> the same with the goal in the
    frame of the current pelvis (a copy; the other entries untouched)."""
    px, py, pyaw = _pelvis_planar(state.to(action.dtype))
    g = action[..., Command.BASE_GOAL]
    dx, dy = g[..., 0] - px, g[..., 1] - py
    c, s = torch.cos(pyaw), torch.sin(pyaw)
    local = torch.stack([c * dx + s * dy, -s * dx + c * dy, _wrap(g[..., 2] - pyaw)], dim=-1)
    out = action.clone()
    out[..., Command.BASE_GOAL] = local
    return out


def goal_to_world(action: torch.Tensor, state: torch.Tensor) -> torch.Tensor:
    """The inverse of ``goal_to_pelvis``."""
    px, py, pyaw = _pelvis_planar(state.to(action.dtype))
    g = action[..., Command.BASE_GOAL]
    c, s = torch.cos(pyaw), torch.sin(pyaw)
    world = torch.stack(
        [
            px + c * g[..., 0] - s * g[..., 1],
            py + s * g[..., 0] + c * g[..., 1],
            _wrap(g[..., 2] + pyaw),
        ],
        dim=-1,
    )
    out = action.clone()
    out[..., Command.BASE_GOAL] = world
    return out
