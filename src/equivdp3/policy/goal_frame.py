"""The frame the planner predicts a stance task's pelvis goal in (``PlannerConfig.goal_frame``).

The datasets and the simulator keep command entries 16-18 of a stance task as a pelvis goal
(x, y, yaw) in the world. With ``goal_frame="pelvis"`` the planner learns and samples that
goal relative to the pelvis's planar pose at the window's current observation (state entries
21-27), and ``sample`` turns it back into the world frame. The cloud is egocentric, so "where
to stand, seen from where I stand" is what an encoder can read off it; the world goal asks it
to add that offset to a world pose it only gets from the state. This is the relative-action
representation of UMI (Chi et al., 2024), a departure from DP3, whose actions are absolute.
The maths is ``geometry``'s (float64 numpy); these wrappers carry batched planner tensors.
"""

from __future__ import annotations

import numpy as np
import torch

from equivdp3 import geometry as tf
from equivdp3.spec import Command, State


def _numpy(t: torch.Tensor) -> np.ndarray:
    return t.detach().to("cpu", torch.float64).numpy()


def _reframe(action: torch.Tensor, state: torch.Tensor, maths) -> torch.Tensor:
    now = _numpy(state[:, -1])
    pose7 = np.concatenate([now[:, State.BASE_POS], now[:, State.BASE_QUAT]], axis=-1)
    pelvis = tf.planar(tf.pose_to_T(pose7))[:, None]  # (B, 1, 3)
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
