"""Vector Neuron (VN) layers: reusable SO(3)-equivariant building blocks.

Layout (channels last): a VN feature is a tensor ``V`` of shape (B, N, 3, C): for each of
N points, C channels, each a 3-vector along dim -2 (after pooling the point dim is gone:
(B, 3, C)). A rotation R acts on every channel vector, ``V -> R V`` along dim -2 (the paper
writes the row form V R^T). A layer f is *equivariant* when f(R V) = R f(V) and *invariant*
when f(R V) = f(V).

Every layer here is also homogeneous in a uniform scale s > 0: VNLinear and VNGate map
s V -> s f(V) (degree 1), VNStdFeature maps s V -> s^2 f(V) (degree 2). That is what lets a
single LayerNorm on the invariant descriptor make the whole encoder scale invariant.

Channels last makes each channel mix one plain GEMM over a contiguous (B * N * 3, C) view
(``F.linear``), for all points and all three spatial columns at once; nothing loops over
points and nothing is copied to re-layout. Per-channel reductions over the three coordinates
(norms, dots) are sums of three contiguous (..., C) slices. The layers compute in the dtype
of their input (weights are cast on the fly), so a float32 module can run in float64.
"""

from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn


def sq_norm(v: torch.Tensor) -> torch.Tensor:
    """|v|^2 over the spatial dim -2: (..., 3, C) -> (..., C).

    Summed as three contiguous (..., C) slices (x^2 + y^2 + z^2); a reduction over the strided
    size-3 dim (``linalg.vector_norm(dim=-2)``) is ~50x slower on a CPU."""
    x, y, z = v.unbind(-2)
    return torch.addcmul(torch.addcmul(x * x, y, y), z, z)


def vec_dot(a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
    """a . b over the spatial dim -2, per channel: (..., 3, C) x 2 -> (..., C)."""
    a0, a1, a2 = a.unbind(-2)
    b0, b1, b2 = b.unbind(-2)
    return torch.addcmul(torch.addcmul(a0 * b0, a1, b1), a2, b2)


def _gate_factor(dot: torch.Tensor, alpha: float) -> torch.Tensor:
    """The per-channel gate factor (..., C): alpha + (1 - alpha) 1[v . q >= 0]."""
    factor = (dot >= 0).to(dot.dtype)
    if alpha:
        factor = factor.mul_(1.0 - alpha).add_(alpha)
    return factor


class _StraightThroughGate(torch.autograd.Function):
    """VN-Gate with the surrogate gradient, fused: forward v * factor, backward computed by
    hand from v, q and four per-channel (..., C) scalars (factor, cos, |v|, |q|), instead of
    the ~15 full-size (..., 3, C) temporaries autograd keeps for the same expression.

    With c = cos(v, q) = v . q / D, D = |v| |q| + eps, and sigma = sigmoid(c / tau), the
    forward value is v * factor and the backward is that of v * (factor + (1 - alpha) sigma)
    with factor held constant (the straight-through estimator):

        dL/dv = g factor + k (q / D - c |q| / (D |v|) v),   dL/dq = k (v / D - c |v| / (D |q|) q),
        k = (1 - alpha) sigma (1 - sigma) / tau * (g . v).
    """

    @staticmethod
    def forward(ctx, v, q, alpha: float, temperature: float, eps: float):
        dot = vec_dot(v, q)
        nv, nq = sq_norm(v).sqrt_(), sq_norm(q).sqrt_()
        denom = torch.addcmul(torch.full_like(nv, eps), nv, nq)
        factor = _gate_factor(dot, alpha)
        ctx.save_for_backward(v, q, factor, dot.div_(denom), nv, nq, denom)
        ctx.consts = (alpha, temperature)
        return v * factor.unsqueeze(-2)

    @staticmethod
    def backward(ctx, grad):
        v, q, factor, cos, nv, nq, denom = ctx.saved_tensors
        alpha, temperature = ctx.consts
        sig = torch.sigmoid(cos / temperature)
        k = vec_dot(grad, v).mul_(sig * (1.0 - sig)).mul_((1.0 - alpha) / temperature)
        tiny = torch.finfo(v.dtype).tiny  # |v| = 0 means v = 0 and c = 0: that term is 0
        kc = k * cos / denom
        b = (k / denom).unsqueeze(-2)
        a_v = (kc * nq / nv.clamp_min(tiny)).unsqueeze(-2)
        a_q = (kc * nv / nq.clamp_min(tiny)).unsqueeze(-2)
        grad_v = (grad * factor.unsqueeze(-2)).addcmul_(q, b).addcmul_(v, a_v, value=-1.0)
        grad_q = torch.mul(v, b).addcmul_(q, a_q, value=-1.0)
        return grad_v, grad_q, None, None, None


def _gate(
    v: torch.Tensor,
    q: torch.Tensor,
    alpha: float,
    temperature: float | None,
    eps: float,
    inplace: bool = False,
) -> torch.Tensor:
    """The VN-Gate rule (see VNGate) for features v and directions q of the same shape.
    ``inplace``: v is a temporary of the caller's and may be overwritten when no gradient
    is recorded."""
    needs_grad = torch.is_grad_enabled() and (v.requires_grad or q.requires_grad)
    if temperature is not None and needs_grad:
        return _StraightThroughGate.apply(v, q, alpha, temperature, eps)
    # v . q is rotation invariant; the step has zero derivative, so q gets no gradient
    factor = _gate_factor(vec_dot(v, q).detach(), alpha).unsqueeze(-2)
    return v.mul_(factor) if inplace and not needs_grad else v * factor


class VNLinear(nn.Module):
    """VN-Linear: V' = W V with W in R^{C_out x C_in}, applied identically to the three spatial
    columns and with no bias (a bias vector would not rotate with the input).

    Equivariant: W (R V) = R (W V) because W mixes channels and R mixes coordinates.
    Degree-1 homogeneous in scale."""

    def __init__(self, in_channels: int, out_channels: int):
        super().__init__()
        if in_channels < 1 or out_channels < 1:
            raise ValueError(
                f"VNLinear needs positive channel counts, got {in_channels} -> {out_channels}"
            )
        self.weight = nn.Parameter(torch.empty(out_channels, in_channels))
        # He init, std sqrt(2 / C_in): |W v|^2 ~ 2 |v|^2 and the gate keeps about half the
        # channels, so feature norms stay O(|p|) through depth (a shrinking init would push the
        # degree-2 invariants below the LayerNorm eps and cost scale invariance).
        nn.init.normal_(self.weight, std=math.sqrt(2.0 / in_channels))

    def forward(self, v: torch.Tensor) -> torch.Tensor:
        return F.linear(v, self.weight.to(v.dtype))


class VNGate(nn.Module):
    """VN-Gate (the paper's directional hard gate): a learned direction per channel
    q = W_q V (channel mixing), then

        VNGate(v) = v          if v . q >= 0
                    alpha * v  otherwise          (alpha = 0: a hard gate)

    v . q is an inner product of two vectors that rotate together, hence invariant, so the
    output rotates with v (equivariant); the sign of v . q does not change under a uniform
    scale, so the gate is degree-1 homogeneous.

    With alpha = 0 the forward value is a step function of q, so W_q would never receive a
    gradient. ``surrogate_temperature`` (tau) adds a straight-through gradient: the forward
    value is exactly the hard gate, the backward pass uses
    sigmoid(cos(v, q) / tau), cos = v . q / (|v| |q| + eps), which is itself rotation and scale
    invariant. ``surrogate_temperature=None`` gives the pure hard gate (W_q frozen in effect).
    """

    def __init__(
        self,
        channels: int,
        alpha: float = 0.0,
        surrogate_temperature: float | None = 0.1,
        eps: float = 1e-12,
    ):
        super().__init__()
        if not 0.0 <= alpha < 1.0:
            raise ValueError(f"VNGate alpha must lie in [0, 1), got {alpha}")
        if surrogate_temperature is not None and surrogate_temperature <= 0:
            raise ValueError(
                f"surrogate_temperature must be positive or None, got {surrogate_temperature}"
            )
        self.direction = VNLinear(channels, channels)
        self.alpha = alpha
        self.surrogate_temperature = surrogate_temperature
        self.eps = eps

    def forward(self, v: torch.Tensor) -> torch.Tensor:
        q = self.direction(v)
        return _gate(v, q, self.alpha, self.surrogate_temperature, self.eps)


class VNBlock(nn.Module):
    """VN-Linear followed by VN-Gate: one of the encoder's four per-point blocks.

    Computed as y = W v and q = W_q y = (W_q W) v: two GEMMs on the block input, which is
    cheaper than W_q applied to y whenever C_in < C_out, and keeps y and q contiguous."""

    def __init__(self, in_channels: int, out_channels: int, **gate_cfg):
        super().__init__()
        self.linear = VNLinear(in_channels, out_channels)
        self.gate = VNGate(out_channels, **gate_cfg)

    def forward(self, v: torch.Tensor) -> torch.Tensor:
        w = self.linear.weight.to(v.dtype)
        g = self.gate
        y = F.linear(v, w).to(v.dtype)
        q = F.linear(v, g.direction.weight.to(v.dtype) @ w).to(v.dtype)
        return _gate(y, q, g.alpha, g.surrogate_temperature, g.eps, inplace=True)


@torch.no_grad()
def screen_blocks(
    blocks: nn.Sequential, v: torch.Tensor, tol: float | None = None, chunk: int = 1024
) -> tuple[torch.Tensor, torch.Tensor | None]:
    """Squared norms (B, N, C) of the gated output of a chain of VNBlocks on v (B, N, 3, c),
    without a graph; with ``tol``, also which points (B, N) have a gate within ``tol`` of
    its threshold, |cos(y, q)| < tol, where round-off of that size may flip it.

    The same arithmetic as the blocks, arranged for a CPU: each block is one GEMM of the
    block input with [W; W_q W] (y and q side by side), the gate is applied in place on y,
    and the next block reads y where it lies (a strided view, no copy); the points go
    through in chunks of ``chunk`` (about 3 MB of features at C = 128) so every
    temporary stays in cache. Why: the winners search of training and the float32 screen
    of evaluation run every point through the blocks and dominate an EquivDP3 step; with
    one (B * N * 3, C) tensor per op they are memory-bound (docs/learning.md)."""
    b, n, _, c_in = v.shape
    flat = v.reshape(b * n, 3, c_in)
    stacked = []
    for block in blocks:
        w = block.linear.weight.to(v.dtype)
        stacked.append((torch.cat([w, block.gate.direction.weight.to(v.dtype) @ w]).t(), block))
    norms = v.new_empty(b * n, stacked[-1][0].shape[1] // 2)
    near = torch.zeros(b * n, dtype=torch.bool, device=v.device) if tol is not None else None
    for start in range(0, b * n, chunk):
        h = flat[start : start + chunk]
        m = h.shape[0]
        h = h.reshape(3 * m, h.shape[-1])
        for weights, block in stacked:
            c = weights.shape[1] // 2
            out = torch.mm(h, weights).view(m, 3, 2 * c)
            y, q = out[..., :c], out[..., c:]
            dot = vec_dot(y, q)
            if near is not None:
                doubt = dot * dot < (tol * tol) * sq_norm(y) * sq_norm(q)
                near[start : start + m] |= doubt.any(dim=-1)
            y.mul_(_gate_factor(dot, block.gate.alpha).unsqueeze(-2))
            h = y.reshape(3 * m, c)  # a view: rows of y are 2c apart in out
        norms[start : start + m] = sq_norm(y)
    return norms.view(b, n, -1), None if near is None else near.view(b, n)


def vn_max_pool(v: torch.Tensor) -> torch.Tensor:
    """Per-channel max-pool by vector norm: (B, N, 3, C) -> (B, 3, C).

    For each channel keep the vector of the point with the largest norm (a gather, so the
    pooled vector is one of the inputs and rotates with them). Norms are invariant, so the
    chosen point does not change under rotation or scale; the result is invariant to the
    order of the points and equivariant / degree-1 homogeneous in the cloud."""
    idx = sq_norm(v).argmax(dim=1)  # (B, C)
    idx = idx[:, None, None, :].expand(-1, 1, v.shape[-2], -1)
    return v.gather(1, idx).squeeze(1)


class VNStdFeature(nn.Module):
    """VN-StdFeature: invariant scalars from an equivariant frame learned from the features.

    A small VN network (VNBlock widths ``frame_widths``, then VN-Linear to 3 channels) maps the
    pooled features V (B, 3, C) to a frame E (B, 3, 3) of three equivariant vectors e_1..e_3
    (column k is e_k).
    The output is every channel projected on the frame, s_{c,k} = v_c . e_k, flattened to
    (B, 3C). Under a rotation both v_c and e_k rotate, so s is invariant; under a scale s both
    are degree 1, so the scalars are degree-2 homogeneous.

    Every VN operation commutes with any orthogonal map, reflections included, so these
    scalars are also mirror invariant: a scene and its mirror image give one latent.
    ``chiral=True`` learns e_1, e_2 and sets e_3 = (e_1 x e_2) / (|e_1| + |e_2|), which a
    rotation carries along (degree 1, as the others) and a reflection flips: the scalars on
    e_3 change sign in a mirror, so left and right layouts differ while rotation,
    translation and scale invariance hold exactly."""

    def __init__(
        self,
        channels: int,
        frame_widths: tuple[int, ...] = (64, 32),
        chiral: bool = False,
        **gate_cfg,
    ):
        super().__init__()
        blocks: list[nn.Module] = []
        c_in = channels
        for c in frame_widths:
            blocks.append(VNBlock(c_in, c, **gate_cfg))
            c_in = c
        self.frame_net = nn.Sequential(*blocks)
        self.chiral = chiral
        self.to_frame = VNLinear(c_in, 2 if chiral else 3)
        self.out_features = 3 * channels

    def frame(self, v: torch.Tensor) -> torch.Tensor:
        """The learned equivariant frame E (B, 3, 3): column k is e_k."""
        e = self.to_frame(self.frame_net(v))
        if not self.chiral:
            return e
        e1, e2 = e[..., 0], e[..., 1]
        size = e1.norm(dim=1, keepdim=True) + e2.norm(dim=1, keepdim=True)
        e3 = torch.linalg.cross(e1, e2, dim=1) / size.clamp_min(torch.finfo(e.dtype).tiny)
        return torch.stack([e1, e2, e3], dim=-1)

    def forward(self, v: torch.Tensor) -> torch.Tensor:
        e = self.frame(v)  # (B, 3, 3)
        s = torch.matmul(v.transpose(-1, -2), e)  # (B, C, 3): s[b, c, k] = v_c . e_k
        return s.flatten(1)
