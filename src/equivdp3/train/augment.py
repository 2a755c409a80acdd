"""Scene-shift augmentation (``TrainConfig.scene_shift``): more places to walk to than a
budget's demonstrations hold.

In a stance task's walk to the box (``spec.SHIFT_SUBTASK``) the pelvis goal is a place
relative to the box and the wrists hold a fixed pose in the pelvis frame. Ten demos give a
planner ten boxes to walk to, and between them its planned stance shrinks towards their
mean (Task 1 deep: it follows the box at +0.7 per metre, README). A window of that walk with
the scene moved by a planar offset d, seen from its current pelvis, is the window of a demo
whose box stood d further: the clouds' scene points move by d (as seen from each
observation's pelvis), the world goals and the grasp point with them. The robot's own points
(``HAND_BOX`` around each wrist of the state) stay, and points moved outside the extent of
every training cloud (the camera's crop) are replaced by copies of kept points, as the camera
pads a short cloud. Not re-created: points that would enter the crop, and changes of
occlusion, so offsets stay small (centimetres to a decimetre). Validation windows are never
moved. Measured on Task 1 deep it does not help (docs/learning.md, "Tried and not adopted:
scene-shift augmentation"), so it is off by default.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import torch

from equivdp3 import geometry as tf
from equivdp3.policy.goal_frame import pelvis_planar
from equivdp3.spec import Command, State

GOAL = slice(Command.BASE_GOAL.start, Command.BASE_GOAL.start + 2)  # the pelvis goal's x, y

# the hand's points around its wrist in the pelvis frame (metres), measured on Task 1 deep's
# clouds with the wrists at the walk's ready pose: they lie 3-15 cm ahead of the wrist, within
# 4 cm of it sideways and 6 cm below to 6 cm above it
HAND_BOX = ((-0.03, -0.05, -0.07), (0.17, 0.05, 0.08))


def _turned(xy: np.ndarray, yaw: np.ndarray, inverse: bool = False) -> np.ndarray:
    """(..., 2) planar vectors turned by ``yaw`` (...,), or by -yaw with ``inverse``."""
    vector = np.concatenate([xy, np.zeros_like(xy[..., :1])], axis=-1)
    frame = np.stack(np.broadcast_arrays(0.0, 0.0, yaw), axis=-1)
    turn = tf.planar_in_frame if inverse else tf.planar_from_frame
    return turn(vector, frame)[..., :2]


@dataclass(frozen=True)
class SceneShift:
    """Draws and applies the offsets of one batch; ``lo``, ``hi``: the training clouds' extent."""

    max_shift: float
    lo: torch.Tensor  # (3,)
    hi: torch.Tensor

    @classmethod
    def fit(cls, max_shift: float, clouds: np.ndarray) -> SceneShift:
        flat = np.asarray(clouds).reshape(-1, 3)
        return cls(max_shift, torch.as_tensor(flat.min(0)), torch.as_tensor(flat.max(0)))

    @staticmethod
    def eligible(batch: dict[str, torch.Tensor]) -> torch.Tensor:
        """(B,) bool: the windows whose every step lies in the walk (``shiftable`` flags)."""
        return (batch["shiftable"] > 0.5).all(dim=1)

    def __call__(self, batch: dict[str, torch.Tensor], generator: torch.Generator) -> dict:
        eligible = self.eligible(batch).cpu()
        u = torch.rand(len(eligible), 2, generator=generator, dtype=torch.float64)
        offset = (2 * u - 1) * self.max_shift * eligible[:, None]
        return self.apply(batch, offset.numpy(), generator)

    def apply(
        self,
        batch: dict[str, torch.Tensor],
        offset: np.ndarray,
        generator: torch.Generator | None = None,
    ) -> dict[str, torch.Tensor]:
        """``offset`` (B, 2): each window's scene offset in its current pelvis's frame (0:
        unmoved) -> a new batch; the clouds only where the batch has them."""
        out = dict(batch)
        idx = np.flatnonzero(np.any(offset != 0, axis=1))
        if not len(idx):
            return out
        rows, offset = torch.as_tensor(idx), offset[idx]
        state = batch["state"][rows].detach().cpu().double().numpy()  # (R, T, S)
        yaw = pelvis_planar(state)[..., 2]  # (R, T)
        world = _turned(offset, yaw[:, -1])  # (R, 2)
        action = batch["action"].clone()
        action[rows, :, GOAL] += _tensor(world[:, None], action)
        out["action"] = action
        if "grasp_point" in batch:  # seen from the current pelvis, which the loss reads
            grasp = batch["grasp_point"].clone()
            grasp[rows] += _tensor(offset[:, None], grasp)
            out["grasp_point"] = grasp
        if "point_cloud" in batch:
            seen = _turned(world[:, None], yaw, inverse=True)  # (R, T, 2) from each pelvis
            out["point_cloud"] = self._move_clouds(batch, rows, seen, generator)
        return out

    def _move_clouds(self, batch, rows, seen: np.ndarray, generator) -> torch.Tensor:
        clouds = batch["point_cloud"].clone()
        points = clouds[rows]  # (R, T, N, 3)
        state = batch["state"][rows]
        wrists = torch.stack(
            [state[..., State.LEFT_WRIST_POS], state[..., State.RIGHT_WRIST_POS]], dim=2
        )  # (R, T, 2, 3)
        lo, hi = (torch.tensor(b, dtype=points.dtype, device=points.device) for b in HAND_BOX)
        rel = points[:, :, None] - wrists[..., None, :]  # (R, T, 2, N, 3)
        robot = ((rel >= lo) & (rel <= hi)).all(-1).any(2)  # (R, T, N)
        move = torch.zeros_like(points)
        move[..., :2] = _tensor(seen[:, :, None], points)
        moved = torch.where(robot[..., None], points, points + move)
        lo, hi = self.lo.to(points), self.hi.to(points)
        outside = ((moved < lo) | (moved > hi)).any(-1)  # (R, T, N)
        for r, t in zip(*torch.nonzero(outside.any(-1), as_tuple=True), strict=True):
            kept = torch.nonzero(~outside[r, t]).flatten()
            if not len(kept):  # nothing left in view: keep the window's cloud as recorded
                moved[r, t] = points[r, t]
                continue
            lost = torch.nonzero(outside[r, t]).flatten()
            pick = torch.randint(len(kept), (len(lost),), generator=generator)
            moved[r, t, lost] = moved[r, t, kept[pick.to(kept.device)]]
        clouds[rows] = moved
        return clouds

    def widened(self, transform: Callable) -> Callable:
        """``transform`` of ``WindowDataset.action_extremes`` over a batch and the batch with
        its walk windows moved to each corner of the offset square, so a min-max normaliser
        covers the goals the augmentation makes."""

        def extremes(batch):
            out = [transform(batch)]
            eligible = self.eligible(batch).cpu().numpy()[:, None]
            for corner in ((1, 1), (1, -1), (-1, 1), (-1, -1)):
                offset = np.asarray(corner, dtype=np.float64) * self.max_shift * eligible
                out.append(transform(self.apply(batch, offset)))
            return torch.cat(out)

        return extremes


def _tensor(values: np.ndarray, like: torch.Tensor) -> torch.Tensor:
    return torch.as_tensor(values, dtype=like.dtype, device=like.device)
