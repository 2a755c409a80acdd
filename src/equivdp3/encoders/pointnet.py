"""DP3's PointNet encoder, and the same network with SO(3) training augmentation."""

from __future__ import annotations

import torch
from torch import nn

from equivdp3.encoders.base import PointCloudEncoder, point_mlp, winners_max_pool
from equivdp3.encoders.exceptions import InvalidPointCloud
from equivdp3.encoders.registry import register


@register("pointnet")
class PointNetEncoder(PointCloudEncoder):
    """Per-point MLP 3 -> 64 -> 128 -> 256 (Linear, LayerNorm, ReLU each), max-pool over points,
    Linear 256 -> latent_dim, LayerNorm. 75,648 parameters at latent_dim = 128 (paper: 76k).
    Invariant to point order only.

    ``winners_backward=True`` (default): where a gradient is recorded, the graph covers
    each channel's winning point only (``base.winners_max_pool``; 256 of 1024 points), with
    the same values and gradients."""

    chunk_points = 8192  # 8 clouds of 1024 points: a (8, 1024, 256) feature is 8.4 MB

    def __init__(
        self,
        latent_dim: int = 128,
        widths: tuple[int, ...] = (64, 128, 256),
        winners_backward: bool = True,
    ):
        super().__init__()
        self.latent_dim = latent_dim
        self.winners_backward = winners_backward
        self.mlp = point_mlp(widths)
        self.head = nn.Sequential(nn.Linear((3, *widths)[-1], latent_dim), nn.LayerNorm(latent_dim))

    def encode(self, points: torch.Tensor) -> torch.Tensor:
        if self.winners_backward and torch.is_grad_enabled():
            return self.head(winners_max_pool(self.mlp, points))
        return self.head(self.mlp(points).amax(dim=1))


def random_rotations(
    n: int, device=None, dtype=None, generator: torch.Generator | None = None
) -> torch.Tensor:
    """n rotation matrices drawn uniformly from SO(3) (normalised Gaussian quaternions)."""
    q = torch.randn(n, 4, generator=generator, device=device, dtype=torch.float64)
    q = q / q.norm(dim=1, keepdim=True)
    w, x, y, z = q.unbind(1)
    rot = torch.stack(
        [
            1 - 2 * (y * y + z * z),
            2 * (x * y - w * z),
            2 * (x * z + w * y),
            2 * (x * y + w * z),
            1 - 2 * (x * x + z * z),
            2 * (y * z - w * x),
            2 * (x * z - w * y),
            2 * (y * z + w * x),
            1 - 2 * (x * x + y * y),
        ],
        dim=1,
    ).reshape(n, 3, 3)
    return rot.to(dtype or torch.get_default_dtype())


@register("pointnet_aug")
class PointNetAugEncoder(PointNetEncoder):
    """PointNet trained with a uniformly random SO(3) rotation per sample, in training mode only.

    The planner calls the encoder on (B * T_obs) clouds; ``group`` consecutive clouds (the
    observation steps of one sample) share one rotation, so the history stays consistent.
    """

    def __init__(
        self,
        latent_dim: int = 128,
        widths: tuple[int, ...] = (64, 128, 256),
        group: int = 1,
        winners_backward: bool = True,
    ):
        super().__init__(latent_dim=latent_dim, widths=widths, winners_backward=winners_backward)
        if group < 1:
            raise ValueError(f"group (observation steps per sample) must be >= 1, got {group}")
        self.group = self.chunk_multiple = group

    def encode(self, points: torch.Tensor) -> torch.Tensor:
        if self.training:
            b, g = points.shape[0], self.group
            if b % g:
                raise InvalidPointCloud(
                    f"pointnet_aug shares one rotation per sample over group = {g} consecutive "
                    f"clouds, so the batch must be a multiple of {g}; got {b} clouds. Pass "
                    "(B * T_obs, N, 3) with each sample's observation steps adjacent."
                )
            rot = random_rotations(b // g, device=points.device, dtype=points.dtype)
            rot = rot.repeat_interleave(g, dim=0)
            points = points @ rot.transpose(1, 2)
        return super().encode(points)
