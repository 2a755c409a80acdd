"""The proprioception-only control: the planner sees no point cloud at all."""

from __future__ import annotations

import torch

from equivdp3.encoders.base import PointCloudEncoder, check_points
from equivdp3.encoders.registry import register


@register("blind")
class BlindEncoder(PointCloudEncoder):
    """Latent width 0: the conditioning carries proprioception only. The cloud is still
    validated, so a blind run fails on the same bad input as a sighted one."""

    latent_dim = 0
    invariances = ("permutation", "rotation", "translation", "scale")

    def __init__(self, latent_dim: int = 0):
        super().__init__()
        if latent_dim != 0:
            raise ValueError(f"the blind encoder has latent_dim 0, got {latent_dim}")

    def forward(self, points: torch.Tensor) -> torch.Tensor:
        check_points(points, self)
        return points.new_zeros(points.shape[0], 0)
