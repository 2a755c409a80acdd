"""DGCNN (Wang et al. 2019): EdgeConv layers over a dynamic k-nearest-neighbour graph."""

from __future__ import annotations

import torch
import torch.nn.functional as F
from torch import nn

from equivdp3.encoders.base import PointCloudEncoder
from equivdp3.encoders.registry import register


def knn_indices(x: torch.Tensor, k: int) -> torch.Tensor:
    """Indices (B, N, k) of each point's k nearest neighbours in feature space x (B, N, C),
    itself included (distance 0). k is clamped to N so tiny clouds still work."""
    k = min(k, x.shape[1])
    dist = torch.cdist(x, x)  # (B, N, N)
    return dist.topk(k, dim=-1, largest=False).indices


class EdgeConv(nn.Module):
    """EdgeConv with a linear edge function: h_i = LeakyReLU(LN(max_{j in kNN(i)} W [x_i, x_j - x_i])).

    W [x_i, x_j - x_i] = (W_a - W_b) x_i + W_b x_j, so the max over neighbours only needs
    W_b x_j, computed once per point and gathered per edge: max_j W [..] =
    (W_a - W_b) x_i + max_j W_b x_j. Normalisation and activation come after the
    aggregation, which keeps the per-edge work to one gather and one max (the per-edge
    LayerNorm of a deeper edge MLP made this encoder 5x slower on a CPU). LayerNorm, not
    BatchNorm: the planner keeps an EMA of the weights and BatchNorm running statistics
    would not follow it.
    """

    def __init__(self, in_channels: int, out_channels: int, k: int = 20):
        super().__init__()
        if k < 1:
            raise ValueError(f"EdgeConv needs k >= 1 neighbours, got {k}")
        self.k = k
        self.center = nn.Linear(in_channels, out_channels)  # W_a - W_b, carries the bias
        self.neighbour = nn.Linear(in_channels, out_channels, bias=False)  # W_b
        self.norm = nn.LayerNorm(out_channels)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        b, n, _ = x.shape
        idx = knn_indices(x, self.k)  # graph rebuilt from this layer's input features
        nb = self.neighbour(x)  # (B, N, C_out)
        flat = idx.reshape(b, -1, 1).expand(-1, -1, nb.shape[-1])
        gathered = nb.gather(1, flat).reshape(b, n, idx.shape[-1], -1)  # (B, N, k, C_out)
        message = gathered.amax(dim=2) + self.center(x)  # max_j W [x_i, x_j - x_i]
        return F.leaky_relu(self.norm(message), 0.2)


@register("dgcnn")
class DGCNNEncoder(PointCloudEncoder):
    """EdgeConv (see EdgeConv) 3 -> 64 -> 64 -> 128 -> 128 (k = 20, k-NN graph rebuilt per layer from that
    layer's features, torch.cdist + topk), skip-concatenation of the four outputs (384),
    per-point Linear 384 -> 112 + LayerNorm + LeakyReLU, max-pool over points, Linear
    112 -> latent_dim, LayerNorm. 116,944 parameters at latent_dim = 128 (paper: 117k).
    Invariant to point order only."""

    chunk_points = 2048  # the (B, N, k, C) neighbour gather is k = 20 times a point feature

    def __init__(
        self,
        latent_dim: int = 128,
        widths: tuple[int, ...] = (64, 64, 128, 128),
        embed_dim: int = 112,
        k: int = 20,
    ):
        super().__init__()
        self.latent_dim = latent_dim
        self.k = k
        layers = []
        c_in = 3
        for c in widths:
            layers.append(EdgeConv(c_in, c, k))
            c_in = c
        self.edge_convs = nn.ModuleList(layers)
        self.embed = nn.Sequential(
            nn.Linear(sum(widths), embed_dim), nn.LayerNorm(embed_dim), nn.LeakyReLU(0.2)
        )
        self.head = nn.Sequential(nn.Linear(embed_dim, latent_dim), nn.LayerNorm(latent_dim))

    def encode(self, points: torch.Tensor) -> torch.Tensor:
        x = points
        feats = []
        for conv in self.edge_convs:
            x = conv(x)
            feats.append(x)
        return self.head(self.embed(torch.cat(feats, dim=-1)).amax(dim=1))
