"""The interface every point-cloud encoder implements: (B, N, 3) -> (B, latent_dim)."""

from __future__ import annotations

from collections.abc import Callable

import torch
from torch import nn

from equivdp3.encoders.exceptions import InvalidPointCloud


def point_mlp(widths: tuple[int, ...], in_features: int = 3) -> nn.Sequential:
    """The per-point Linear -> LayerNorm -> ReLU stack of PointNet (DP3's, no BatchNorm) and
    of PCT's embedding, at the given widths."""
    layers: list[nn.Module] = []
    for width in widths:
        layers += [nn.Linear(in_features, width), nn.LayerNorm(width), nn.ReLU()]
        in_features = width
    return nn.Sequential(*layers)


def winners_max_pool(
    per_point: Callable[[torch.Tensor], torch.Tensor],
    x: torch.Tensor,
    screen: Callable[[torch.Tensor], torch.Tensor] | None = None,
) -> torch.Tensor:
    """Max-pool over points (dim 1) of ``per_point(x)`` per channel (last dim), ranked by
    ``screen(x)`` (default: the feature itself), for a network that acts on each point alone,
    recording the autograd graph on the winners only.

    Every point runs once without a graph to find each channel's winner; each cloud's
    distinct winners run again with it. A max passes its gradient to its winner alone, so
    values and gradients are the plain max's (to float round-off, and but for exact ties),
    while the graph and the backward pass cover at most C points instead of N, and in
    practice far fewer, since one point wins many channels (a trained EquivDP3 on Task 1
    clouds: 11-21 distinct winners of its 128 channels; docs/learning.md, "Training speed").
    ``screen``: the scores (B, N, C) of every point without a graph, e.g. a norm computed by a
    faster route than ``per_point``."""
    with torch.no_grad():
        winners = (per_point(x) if screen is None else screen(x)).argmax(dim=1)  # (B, C)
        won = torch.zeros(x.shape[:2], dtype=torch.bool, device=x.device)
        won.scatter_(1, winners, True)
        # each cloud's distinct winners first (in point order), then points never read
        distinct = torch.argsort((~won).to(torch.uint8), dim=1, stable=True)
        distinct = distinct[:, : int(won.sum(dim=1).max())]  # (B, U)
        slot = (won.cumsum(dim=1) - 1).gather(1, winners)  # (B, C): winner c's row in distinct
    b, u = distinct.shape
    index = distinct.view(b, u, *([1] * (x.dim() - 2))).expand(-1, -1, *x.shape[2:])
    out = per_point(x.gather(1, index))  # (B, U, ..., C)
    pick = slot.view(b, 1, *([1] * (out.dim() - 3)), -1).expand(-1, 1, *out.shape[2:])
    return out.gather(1, pick).squeeze(1)  # channel c of winner c


def check_points(points: torch.Tensor, module: nn.Module) -> None:
    """Raise InvalidPointCloud for anything an encoder cannot turn into a finite latent."""
    if not isinstance(points, torch.Tensor):
        raise InvalidPointCloud(
            f"expected a torch.Tensor of shape (B, N, 3), got {type(points).__name__}"
        )
    if points.dim() != 3 or points.shape[-1] != 3:
        raise InvalidPointCloud(
            f"expected shape (B, N, 3), got {tuple(points.shape)}; "
            "pass xyz only (drop colour channels) and add a batch dimension"
        )
    if points.shape[1] == 0:
        raise InvalidPointCloud("the cloud has N = 0 points; an encoder needs at least one point")
    param = next(module.parameters(), None)
    if param is not None and points.device != param.device:
        raise InvalidPointCloud(
            f"points are on {points.device} but the encoder is on {param.device}; "
            "move one of them with .to(device)"
        )
    finite = torch.isfinite(points).all(dim=-1)  # (B, N)
    if not bool(finite.all()):
        bad = (~finite).sum(dim=1)
        items = [(i, int(n)) for i, n in enumerate(bad.tolist()) if n]
        total = sum(n for _, n in items)
        desc = ", ".join(f"item {i}: {n}" for i, n in items[:8])
        raise InvalidPointCloud(f"{total} non-finite (NaN/inf) points in batch items [{desc}]")


class PointCloudEncoder(nn.Module):
    """Base class: subclasses implement ``encode`` on validated input and set ``latent_dim``.

    ``invariances`` names the symmetries the encoder has by construction (not by training),
    a subset of {"permutation", "rotation", "translation", "scale"}.

    ``chunk_points``: when set, ``forward`` encodes the batch in chunks of about
    chunk_points // N clouds (a multiple of ``chunk_multiple``, for encoders whose
    consecutive clouds belong together) and concatenates. Every encoder treats clouds (or
    those groups) independently, so the result is the same; the point is that per-point
    tensors stay a few MB, below the allocator's mmap threshold, instead of hundreds of MB
    that are page-faulted in anew on every call (that made B = 64 ten times slower than
    32 x B = 2 on a CPU, and PointNet's training step 1.4x slower at batch 16).
    """

    latent_dim: int = 128
    invariances: tuple[str, ...] = ("permutation",)
    chunk_points: int | None = None
    chunk_multiple: int = 1

    def forward(self, points: torch.Tensor) -> torch.Tensor:
        return self._by_chunks(self.encode, points)

    def located(self, points: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """The latent (B, L) and the encoder's K equivariant points (B, K, 3), in the
        cloud's frame, from one pass: a planner that reads both (its keypoint loss, a goal
        frame anchored on a keypoint) need not run the network twice on a cloud."""
        return self._by_chunks(self.encode_located, points)

    def encode(self, points: torch.Tensor) -> torch.Tensor:  # pragma: no cover - abstract
        raise NotImplementedError

    def encode_located(self, points: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        raise ValueError(f"{type(self).__name__} has no keypoints")

    def _by_chunks(self, encode: Callable, points: torch.Tensor):
        check_points(points, self)
        param = next(self.parameters(), None)
        if param is not None:
            points = points.to(param.dtype)
        if self.chunk_points is None:
            return encode(points)
        m = self.chunk_multiple
        chunk = max(1, self.chunk_points // points.shape[1] // m) * m
        if points.shape[0] <= chunk:
            return encode(points)
        parts = [encode(p) for p in points.split(chunk)]
        if isinstance(parts[0], tuple):
            return tuple(torch.cat(column) for column in zip(*parts, strict=True))
        return torch.cat(parts)

    def num_parameters(self) -> int:
        return sum(p.numel() for p in self.parameters())
