"""Per-dimension min-max normalisation to [-1, 1], fitted on the training split.

x_n = (x - c) * s with c = (max + min) / 2 and s = 2 / max(max - min, min_span), so a
dimension's [min, max] maps into [-1, 1]. DP3's plain min-max divides by the span alone,
which turns a nearly constant input (Task 2's torso pose spans 2e-6 to 3e-4 in the data)
into a noise amplifier: a 0.1 mm deviation at evaluation time became an input of about 84.
``min_span`` (in the dimension's own units: metres, unit-quaternion components, radians)
bounds that gain; ``clip`` clamps normalised inputs far outside the training range.
Dimensions whose training span is at most ``CONSTANT_SPAN`` are ``constant``:
``unnormalize`` returns their training value exactly (the planner does not predict what the
data never varies, e.g. Task 2's locomotion and torso commands).
The statistics are buffers, so they travel with the weights in model.safetensors.
"""

from __future__ import annotations

import torch
from torch import nn

CONSTANT_SPAN = 1e-6


class MinMaxNormalizer(nn.Module):
    def __init__(self, dim: int, min_span: float = 0.0, clip: float | None = None):
        super().__init__()
        self.min_span = float(min_span)
        self.clip = clip
        self.register_buffer("center", torch.zeros(dim))
        self.register_buffer("scale", torch.ones(dim))
        self.register_buffer("constant", torch.zeros(dim, dtype=torch.bool))
        self.register_buffer("fitted", torch.zeros((), dtype=torch.bool))

    @torch.no_grad()
    def fit(self, values: torch.Tensor) -> MinMaxNormalizer:
        """values: (..., dim); statistics over all leading axes."""
        flat = values.reshape(-1, values.shape[-1]).to(self.center)
        lo, hi = flat.min(dim=0).values, flat.max(dim=0).values
        span = hi - lo
        self.constant.copy_(span <= CONSTANT_SPAN)
        effective = span.clamp_min(self.min_span)
        self.center.copy_((hi + lo) / 2)
        self.scale.copy_(torch.where(effective > CONSTANT_SPAN, 2.0 / effective, 1.0))
        self.fitted.fill_(True)
        return self

    def normalize(self, x: torch.Tensor) -> torch.Tensor:
        y = (x - self.center) * self.scale
        return y if self.clip is None else y.clamp(-self.clip, self.clip)

    def unnormalize(self, x: torch.Tensor) -> torch.Tensor:
        return torch.where(self.constant, self.center, x / self.scale + self.center)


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
