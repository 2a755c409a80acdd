"""The 1-D conditional U-Net that denoises an action chunk (DP3 / Diffusion Policy shape).

Input x: (B, H, A) noisy normalised chunk, k: diffusion step, c: (B, C) observation
conditioning. The step is embedded as e(k) = MLP(sinusoid(k)) (sinusoid width D, MLP
D -> 4D -> D, Mish) and the FiLM input is f = [e(k); c]. Every residual block computes

    h = ConvBlock_1(x);  (gamma, beta) = Linear(Mish(f));  h = gamma * h + beta
    y = ConvBlock_2(h) + Residual(x)      with ConvBlock = Conv1d(k=5) -> GroupNorm(8) -> Mish

Two blocks per level; down-sampling by a stride-2 convolution, up-sampling by a stride-2
transposed convolution, skip connections concatenated on the way up. No BatchNorm anywhere
(EMA of weights is then exact).
"""

from __future__ import annotations

import math

import torch
from torch import nn

from equivdp3.policy.fast import TrainableGemmConv1d

CONV_IMPLS = {"torch": nn.Conv1d, "gemm": TrainableGemmConv1d}


class SinusoidalEmbedding(nn.Module):
    """sinusoid(k)_i = sin(k w_i) for i < D/2, cos(k w_{i-D/2}) after, w_i = 10000^(-i/(D/2-1))."""

    def __init__(self, dim: int):
        super().__init__()
        half = dim // 2
        freqs = torch.exp(-math.log(10000.0) * torch.arange(half) / max(half - 1, 1))
        self.register_buffer("freqs", freqs, persistent=False)

    def forward(self, steps: torch.Tensor) -> torch.Tensor:
        # angles in float32 whatever the module dtype (bf16 cannot resolve k * w for k ~ 100)
        angles = steps.float()[:, None] * self.freqs.float()[None, :]
        return torch.cat([angles.sin(), angles.cos()], dim=-1).to(self.freqs.dtype)


class ConvBlock(nn.Sequential):
    """Conv1d (same padding) -> GroupNorm -> Mish."""

    def __init__(self, c_in: int, c_out: int, kernel: int, groups: int, conv=nn.Conv1d):
        super().__init__(
            conv(c_in, c_out, kernel, padding=kernel // 2),
            nn.GroupNorm(groups, c_out),
            nn.Mish(),
        )


class FiLMResidualBlock(nn.Module):
    """Two ConvBlocks with FiLM (per-channel scale gamma and bias beta) after the first."""

    def __init__(
        self, c_in: int, c_out: int, film_dim: int, kernel: int, groups: int, conv=nn.Conv1d
    ):
        super().__init__()
        self.first = ConvBlock(c_in, c_out, kernel, groups, conv)
        self.second = ConvBlock(c_out, c_out, kernel, groups, conv)
        self.film = nn.Sequential(nn.Mish(), nn.Linear(film_dim, 2 * c_out))
        self.residual = conv(c_in, c_out, 1) if c_in != c_out else nn.Identity()
        self.c_out = c_out

    def forward(self, x: torch.Tensor, film: torch.Tensor) -> torch.Tensor:
        h = self.first(x)
        gamma, beta = self.film(film).unsqueeze(-1).chunk(2, dim=1)
        h = gamma * h + beta
        return self.second(h) + self.residual(x)


class ConditionalUnet1D(nn.Module):
    """(B, H, A) x step x (B, cond_dim) -> (B, H, A); see the module docstring.
    ``conv_impl`` "torch" uses nn.Conv1d, "gemm" the same layers evaluated as matmuls
    (identical parameters; outputs agree to float32 rounding)."""

    def __init__(
        self,
        action_dim: int,
        cond_dim: int,
        down_dims: tuple[int, ...] = (512, 1024, 2048),
        kernel: int = 5,
        groups: int = 8,
        step_embed_dim: int = 256,
        conv_impl: str = "gemm",
    ):
        super().__init__()
        if conv_impl not in CONV_IMPLS:
            raise ValueError(f"conv_impl must be one of {sorted(CONV_IMPLS)}, got {conv_impl!r}")
        conv = CONV_IMPLS[conv_impl]
        d = step_embed_dim
        self.step_embedding = nn.Sequential(
            SinusoidalEmbedding(d), nn.Linear(d, 4 * d), nn.Mish(), nn.Linear(4 * d, d)
        )
        film = d + cond_dim
        widths = [action_dim, *down_dims]
        pairs = list(zip(widths[:-1], widths[1:], strict=True))

        self.down = nn.ModuleList()
        for i, (c_in, c_out) in enumerate(pairs):
            last = i == len(pairs) - 1
            self.down.append(
                nn.ModuleList(
                    [
                        FiLMResidualBlock(c_in, c_out, film, kernel, groups, conv),
                        FiLMResidualBlock(c_out, c_out, film, kernel, groups, conv),
                        nn.Identity() if last else conv(c_out, c_out, 3, 2, 1),
                    ]
                )
            )
        c_mid = down_dims[-1]
        self.mid = nn.ModuleList(
            [FiLMResidualBlock(c_mid, c_mid, film, kernel, groups, conv) for _ in range(2)]
        )
        self.up = nn.ModuleList()
        for c_in, c_out in reversed(pairs[1:]):
            self.up.append(
                nn.ModuleList(
                    [
                        FiLMResidualBlock(2 * c_out, c_in, film, kernel, groups, conv),
                        FiLMResidualBlock(c_in, c_in, film, kernel, groups, conv),
                        nn.ConvTranspose1d(c_in, c_in, 4, 2, 1),
                    ]
                )
            )
        c0 = down_dims[0]
        self.head = nn.Sequential(ConvBlock(c0, c0, kernel, groups, conv), conv(c0, action_dim, 1))

    def film_input(self, steps: torch.Tensor, cond: torch.Tensor) -> torch.Tensor:
        """f = [e(k); c] for a batch; steps (B,) or a scalar broadcast over the batch."""
        if steps.dim() == 0:
            steps = steps.expand(cond.shape[0])
        return torch.cat([self.step_embedding(steps.to(cond.device)).to(cond.dtype), cond], -1)

    def forward(
        self, sample: torch.Tensor, steps: torch.Tensor | int, cond: torch.Tensor
    ) -> torch.Tensor:
        if not torch.is_tensor(steps):
            steps = torch.tensor(steps, device=sample.device)
        film = self.film_input(steps, cond)
        x = sample.transpose(1, 2)  # (B, A, H)
        skips = []
        for block1, block2, downsample in self.down:
            x = block2(block1(x, film), film)
            skips.append(x)
            x = downsample(x)
        for block in self.mid:
            x = block(x, film)
        for block1, block2, upsample in self.up:
            x = torch.cat([x, skips.pop()], dim=1)
            x = upsample(block2(block1(x, film), film))
        return self.head(x).transpose(1, 2)
