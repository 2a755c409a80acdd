"""PCT (Guo et al. 2021): a point-cloud transformer with offset-attention layers."""

from __future__ import annotations

import torch
from torch import nn

from equivdp3.encoders.base import PointCloudEncoder, point_mlp
from equivdp3.encoders.registry import register


class OffsetAttention(nn.Module):
    """Offset-attention: F_out = F + LBR(F - SA(F)).

    SA(F) = A V with A = softmax(Q K^T / sqrt(d_qk)) over keys, then each key's column
    re-normalised to sum 1 over the queries (PCT's double normalisation); Q and K share one
    projection (W_q = W_k, as in PCT). The offset F - SA(F) acts like a discrete Laplacian
    of the features on the attention graph. LBR = Linear, LayerNorm, ReLU (LayerNorm instead
    of BatchNorm because the planner's EMA does not track normalisation buffers)."""

    def __init__(self, dim: int, qk_dim: int):
        super().__init__()
        self.qk = nn.Linear(dim, qk_dim, bias=False)
        self.v = nn.Linear(dim, dim)
        self.lbr = nn.Sequential(nn.Linear(dim, dim), nn.LayerNorm(dim), nn.ReLU())
        self.scale = qk_dim**-0.5

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        qk = self.qk(x)  # (B, N, d_qk)
        attn = torch.softmax(torch.matmul(qk, qk.transpose(1, 2)) * self.scale, dim=-1)
        attn = attn / (attn.sum(dim=1, keepdim=True) + 1e-9)
        sa = torch.matmul(attn, self.v(x))  # (B, N, dim)
        return x + self.lbr(x - sa)


@register("pct")
class PCTEncoder(PointCloudEncoder):
    """Input embedding 3 -> 64 -> 128 (Linear, LayerNorm, ReLU each); 4 offset-attention
    layers at width 128 (Q/K width 32); concatenation of the four outputs (512) -> Linear
    512 -> 160 + LayerNorm + ReLU per point; max-pool and mean-pool concatenated (320);
    Linear 320 -> latent_dim, LayerNorm. 283,232 parameters at latent_dim = 128 (paper: 282k).
    Attention is O(N^2) in memory and time. Invariant to point order only."""

    chunk_points = 4096  # 4 clouds of 1024 points: a (4, 1024, 1024) attention map is 16 MB

    def __init__(
        self,
        latent_dim: int = 128,
        embed_widths: tuple[int, ...] = (64, 128),
        num_layers: int = 4,
        qk_dim: int = 32,
        fuse_dim: int = 160,
    ):
        super().__init__()
        self.latent_dim = latent_dim
        self.embed = point_mlp(embed_widths)
        c_in = (3, *embed_widths)[-1]
        self.attention = nn.ModuleList(OffsetAttention(c_in, qk_dim) for _ in range(num_layers))
        self.fuse = nn.Sequential(
            nn.Linear(num_layers * c_in, fuse_dim), nn.LayerNorm(fuse_dim), nn.ReLU()
        )
        self.head = nn.Sequential(nn.Linear(2 * fuse_dim, latent_dim), nn.LayerNorm(latent_dim))

    def encode(self, points: torch.Tensor) -> torch.Tensor:
        x = self.embed(points)
        feats = []
        for layer in self.attention:
            x = layer(x)
            feats.append(x)
        f = self.fuse(torch.cat(feats, dim=-1))
        return self.head(torch.cat([f.amax(dim=1), f.mean(dim=1)], dim=-1))
