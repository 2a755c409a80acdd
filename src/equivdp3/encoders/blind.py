"""Controls that see no scene: the paper's blind planner and a proprioception-only variant."""

from __future__ import annotations

import torch

from equivdp3.encoders.base import PointCloudEncoder, check_points
from equivdp3.encoders.registry import encoder_class, register
from equivdp3.spec import CLOUDLESS_ENCODERS


@register("blind")
class BlindEncoder(PointCloudEncoder):
    """The paper's blind control: a sighted encoder (EquivDP3's by default) that receives a
    zeroed cloud, so the planner keeps its architecture and conditioning width and the
    encoder still runs, on a constant input. The latent is the same for every sample, so it
    is computed once per call, on one zero cloud with the batch's point count, and repeated:
    exactly what B zero clouds give, at 1/B of the cost. The cloud is still validated, so a
    blind run fails on the same bad input as a sighted one."""

    invariances = ("permutation", "rotation", "translation", "scale")

    def __init__(self, latent_dim: int = 128, inner: str = "equivdp3", **inner_kwargs):
        super().__init__()
        if inner in CLOUDLESS_ENCODERS:
            raise ValueError(f"the blind control wraps a sighted encoder, got {inner!r}")
        self.inner = encoder_class(inner)(latent_dim=latent_dim, **inner_kwargs)
        self.latent_dim = int(self.inner.latent_dim)

    def encode(self, points: torch.Tensor) -> torch.Tensor:
        zeros = points.new_zeros(1, points.shape[1], 3)
        return self.inner(zeros).expand(points.shape[0], -1)


@register("proprio")
class ProprioEncoder(PointCloudEncoder):
    """Latent width 0: the conditioning carries proprioception only (a smaller U-Net than
    the sighted planners'; the paper's blind control is ``blind``)."""

    latent_dim = 0
    invariances = ("permutation", "rotation", "translation", "scale")

    def forward(self, points: torch.Tensor) -> torch.Tensor:
        check_points(points, self)
        return points.new_zeros(points.shape[0], 0)
