"""Per-dimension min-max normalisation to [-1, 1], fitted on the training split.

x_n = (x - c) * s with c = (max + min) / 2 and s = 2 / (max - min), so [min, max] -> [-1, 1].
A constant dimension (max - min below ``eps``) gets s = 1: it maps to 0 and stays finite.
The statistics are buffers, so they travel with the weights in model.safetensors.
"""

from __future__ import annotations

import torch
from torch import nn


class MinMaxNormalizer(nn.Module):
    def __init__(self, dim: int, eps: float = 1e-6):
        super().__init__()
        self.eps = eps
        self.register_buffer("center", torch.zeros(dim))
        self.register_buffer("scale", torch.ones(dim))
        self.register_buffer("fitted", torch.zeros((), dtype=torch.bool))

    @torch.no_grad()
    def fit(self, values: torch.Tensor) -> MinMaxNormalizer:
        """values: (..., dim); statistics over all leading axes."""
        flat = values.reshape(-1, values.shape[-1]).to(self.center)
        lo, hi = flat.min(dim=0).values, flat.max(dim=0).values
        span = hi - lo
        self.center.copy_((hi + lo) / 2)
        self.scale.copy_(torch.where(span > self.eps, 2.0 / span.clamp_min(self.eps), 1.0))
        self.fitted.fill_(True)
        return self

    def normalize(self, x: torch.Tensor) -> torch.Tensor:
        return (x - self.center) * self.scale

    def unnormalize(self, x: torch.Tensor) -> torch.Tensor:
        return x / self.scale + self.center


class IsotropicScale(nn.Module):
    """Optional cloud normalisation p -> p / r with one scalar r (the largest point norm of
    the training clouds): isotropic, so rotations, translations and scales of the scene stay
    rotations, translations and scales. r = 1 means no normalisation (the default)."""

    def __init__(self):
        super().__init__()
        self.register_buffer("radius", torch.ones(()))

    @torch.no_grad()
    def fit(self, points: torch.Tensor) -> IsotropicScale:
        r = points.reshape(-1, 3).norm(dim=-1).max()
        self.radius.copy_(torch.where(r > 0, r, torch.ones_like(r)))
        return self

    def forward(self, points: torch.Tensor) -> torch.Tensor:
        return points / self.radius
