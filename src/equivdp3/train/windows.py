"""Fixed-length training windows over episodes, padded at the edges as DP3 does.

A window of horizon H starting at episode step i covers steps i .. i + H - 1, each clipped
into [0, L - 1]: steps before the episode repeat its first frame, steps after repeat its
last. Starts run over i in [-pad_before, L - H + pad_after] with pad_before = T_obs - 1 and
pad_after = T_act - 1, so every step can be the current observation of some window and the
executed steps [T_obs - 1, T_obs - 1 + T_act) never leave the episode by more than padding.
A sample is (clouds and states of the first T_obs window steps, actions of all H steps).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

import numpy as np
import torch


def window_indices(
    episode_ends: np.ndarray, horizon: int, pad_before: int, pad_after: int
) -> np.ndarray:
    """(W, horizon) int64 frame indices into the concatenated episodes."""
    out = []
    start = 0
    steps = np.arange(horizon)
    for end in np.asarray(episode_ends, dtype=np.int64):
        length = int(end) - start
        first, last = -pad_before, length - horizon + pad_after
        if last >= first:
            i = np.arange(first, last + 1)[:, None] + steps[None, :]
            out.append(start + np.clip(i, 0, length - 1))
        start = int(end)
    if not out:
        return np.zeros((0, horizon), dtype=np.int64)
    return np.concatenate(out).astype(np.int64)


# per-step arrays a batch carries where the loaded arrays hold them (train/loop.py)
OPTIONAL = ("world_goal", "place_goal", "place_frame", "grasp_point", "before_lift", "shiftable")


class WindowDataset:
    """In-memory windows: ``batch(ids)`` gathers point_cloud (B, T_obs, N, 3), state
    (B, T_obs, S) and action (B, H, A) as float32 tensors, and the per-step flags of
    ``world_goal``, ``place_frame`` or ``before_lift`` (B, H) and goals ``place_goal`` or
    ``grasp_point`` (B, H, 2) where the arrays hold them (``PlannerConfig.goal_frame``,
    ``wrist_frame``, ``keypoint_goal_weight``, ``keypoint_target``), and ``shiftable``
    (B, H) for ``TrainConfig.scene_shift``."""

    def __init__(
        self,
        arrays: Mapping[str, np.ndarray],
        episode_ends: np.ndarray,
        horizon: int,
        n_obs_steps: int,
        n_action_steps: int,
    ):
        self.arrays = {k: np.ascontiguousarray(arrays[k], dtype=np.float32) for k in arrays}
        self.n_obs_steps = n_obs_steps
        self.index = window_indices(episode_ends, horizon, n_obs_steps - 1, n_action_steps - 1)

    def __len__(self) -> int:
        return len(self.index)

    def batch(self, ids: np.ndarray | torch.Tensor, device: str | torch.device = "cpu"):
        return self._gather(self.index[np.asarray(ids, dtype=np.int64)], device, clouds=True)

    def _gather(self, rows: np.ndarray, device, clouds: bool) -> dict[str, torch.Tensor]:
        obs = rows[:, : self.n_obs_steps]
        out = {"state": self.arrays["state"][obs], "action": self.arrays["action"][rows]}
        if clouds:
            out["point_cloud"] = self.arrays["point_cloud"][obs]
        for key in OPTIONAL:
            if key in self.arrays:
                out[key] = self.arrays[key][rows]
        return {k: torch.from_numpy(v).to(device) for k, v in out.items()}

    def count_wholly(self, key: str) -> int:
        """How many windows hold the per-step flag ``key`` on every step."""
        return int((self.arrays[key][self.index] > 0.5).all(axis=1).sum())

    def action_extremes(self, transform: Callable, block: int = 4096) -> torch.Tensor:
        """(2, A'): the smallest and largest entries over every window's actions after
        ``transform(batch)`` (a batch without its clouds), which is all a min-max
        normaliser is fitted on."""
        lo = hi = None
        for start in range(0, len(self), block):
            action = transform(self._gather(self.index[start : start + block], "cpu", clouds=False))
            action = action.reshape(-1, action.shape[-1])
            a, b = action.min(dim=0).values, action.max(dim=0).values
            lo = a if lo is None else torch.minimum(lo, a)
            hi = b if hi is None else torch.maximum(hi, b)
        return torch.stack([lo, hi])
