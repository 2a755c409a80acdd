"""The EquivDP3 encoder (Algorithm 1 of the paper): a SIM(3)-invariant Vector Neuron network."""

from __future__ import annotations

import torch
from torch import nn

from equivdp3.encoders.base import PointCloudEncoder, winners_max_pool
from equivdp3.encoders.registry import register
from equivdp3.encoders.vn import (
    VNBlock,
    VNLinear,
    VNStdFeature,
    screen_blocks,
    vn_max_pool,
)

LIFTS = ("covariance", "none")
KEYPOINT_READS = ("pooled", "attention")
ATTENTION_FRAMES = ("canonical", "sensor")
EVAL_PRECISIONS = ("float64", "module")
SCREEN_TOL = 1e-4  # relative margin of the float32 screen in float64 evaluation (pool_contenders)


def covariance_lift(centred: torch.Tensor, eps: float = 1e-12) -> torch.Tensor:
    """Input vector channels for each centred point p: [p, S p / tr S, S^2 p / (tr S)^2].

    S = mean_n p_n p_n^T is the cloud's second-moment matrix. Under p -> s R p it becomes
    s^2 R S R^T, so every channel maps to s R (channel): equivariant and degree-1 homogeneous,
    as the VN layers need. Why: with p alone (one channel) every VN feature of a point is a
    multiple of p and each gate's sign, sign(w_c a_c |p|^2), is the same for every point; the
    network then collapses to "the farthest point times constants" and, after the LayerNorm,
    to a constant latent. S p and S^2 p bring the cloud's shape (its principal axes) into each
    point so the gates become point dependent. centred: (B, N, 3) -> (B, N, 3, 3 channels)."""
    second = torch.matmul(centred.transpose(1, 2), centred) / centred.shape[1]  # (B, 3, 3)
    trace = second.diagonal(dim1=1, dim2=2).sum(-1)[:, None, None] + eps
    s1 = torch.matmul(centred, second) / trace  # row form: (S p)^T = p^T S, S symmetric
    s2 = torch.matmul(s1, second) / trace
    return torch.stack([centred, s1, s2], dim=-1)


@register("equivdp3")
class EquivDP3Encoder(PointCloudEncoder):
    """Mean-centre; lift; 4 x (VN-Linear without bias -> VN-Gate, alpha = 0) at widths
    32, 64, 128, 128; per-channel max-pool by vector norm; VN-StdFeature (frame from VN blocks
    128 -> 64 -> 32 -> 3, scalars v_c . e_k, 3 x 128 = 384); LayerNorm(384); Linear 384 -> 128;
    LayerNorm(128). 130,368 parameters with the default covariance lift (paper: 127k).

    Invariances by construction: translation (centring), rotation (VN layers, invariant
    StdFeature scalars), scale (the VN part is homogeneous, the StdFeature scalars scale by
    s^2 and the first LayerNorm divides that factor out), permutation (max-pool).
    ``layernorm=False`` drops both LayerNorms (the paper's ablation): rotation and translation
    stay, scale invariance goes. ``ln_eps`` is small because a LayerNorm eps comparable with
    the descriptor's variance (which is quadratic in the cloud's size) breaks scale invariance.

    ``lift="covariance"`` (default) feeds [p, S p / tr S, S^2 p / (tr S)^2] to the first
    VN-Linear (see ``covariance_lift``); ``lift="none"`` feeds p alone as Algorithm 1 writes
    it, which makes the latent input independent once the LayerNorm is on (kept for the
    record and tested as such).

    The VN part is mirror invariant too (``VNStdFeature``): a scene and its mirror image give
    one latent, so a box yawed left and one yawed right by as much, or a layout and its
    left-right swap, look the same. ``chiral=True`` (a departure from Algorithm 1) keeps the
    three invariances and tells mirror images apart.

    ``eval_precision="float64"`` (default): in eval mode the VN part (centring, lift, VN
    blocks, pool, StdFeature) runs in float64 and the invariant descriptor is cast back.
    Why: the hard gate and the max-pool by norm are discontinuous, and float32 round-off in
    the GEMMs and the lift moves cos(v, q) by ~1e-6, which is enough to flip a gate that sits
    that close to its threshold (measured: seed 0, trial 28, block 2, one gate at
    cos = -2.6e-7 in f(P) and +9.3e-7 in f(R P); that point then won 5 max-pool channels and
    the latent moved by 4e-2). In float64 the only perturbation left is the float32
    quantisation of the input, ~6e-8 of each coordinate. Making the gate or the pool
    continuous instead (a linear ramp in cos, a softmax by norm) was measured and is worse:
    the ramp's slope amplifies the round-off at every layer. Training stays float32 (speed;
    the round-off is far below SGD noise). Without a gradient, the float64 blocks run only
    on the points a float32 pass cannot rule out of the max-pool (``pool_contenders``, 1-6 %
    of them): the same pooled features as float64 on every point, for about half the time.
    ``"module"``: compute in the module's dtype.

    ``winners_backward=True`` (default): where a gradient is recorded, the VN blocks run on
    every point without a graph to find each channel's max-norm point, then with the graph
    on those C = 128 points only (``base.winners_max_pool``): the same features and
    gradients for an eighth of the recorded work at N = 1024. ``False``: the graph covers
    all N points.

    ``centroid=True`` (a departure from Algorithm 1) feeds the cloud's mean, in the cloud's
    own frame, to the projection beside the invariant descriptor. Why: centring removes the
    one quantity that says where the scene lies relative to the sensor (for a pelvis-frame
    cloud, the robot's offset from what it sees); with it the latent keeps permutation
    invariance only.

    ``keypoints=K`` (a departure from Algorithm 1) feeds K points to the projection as well:
    p_k = mean + u_k, where u_k = VN-Linear(pooled features) are K equivariant vectors, so
    each p_k moves exactly with the cloud under any rotation, translation and uniform scale
    (SIM(3)-equivariant). Why: the centroid alone does not say where a part of the scene (the
    box along a long shelf) lies relative to the sensor, because the direction from the
    centroid to it is what the invariant scalars drop; learned equivariant points can carry
    that offset in the cloud's own frame while the descriptor stays the invariant one. The
    latent keeps permutation invariance only.

    ``keypoint_read="attention"`` reads each keypoint off the cloud's own points instead:
    p_k = mean + sum_i w_ik (x_i - mean), with w_k a softmax over the points of a small MLP's
    score of each point's canonical coordinates E^T (x_i - mean) / (|E| rms), E the
    StdFeature frame and rms the cloud's radius. The coordinates are invariant, so the
    weights are, and p_k moves exactly with the cloud, as above. Why: a pooled keypoint is a
    linear map of max-pooled feature vectors and need not lie near anything in the scene (on
    loco_manip_long its walk goal stayed a median 10.6 cm off); a weighted mean of the
    points lies on the scene. Measured there at budget 10 (docs/results/task1-long-attention)
    it walks and places far better than the pooled read-out, with its keypoints together on
    the shelf rather than on the box. ``attention_width``: the score MLP's hidden width.

    ``attention_frame="sensor"`` scores the centred points in the sensor's own axes, E^T left
    out: the keypoints then move with a translation and a uniform scale of the cloud, not
    with a rotation. Why (beyond the paper): taught the grasp point on loco_manip_deep, the
    canonical score leaves keypoint 0 11-12 cm from it on held-out demos (one constant point:
    14.6 cm) and the sensor's axes 6 cm: the canonical frame does not keep "above the shelf"
    in one place from scene to scene (docs/results/task1-deep-grasp)."""

    latent_dim = 128
    invariances = ("permutation", "rotation", "translation", "scale")
    chunk_points = 8192  # 8 clouds of 1024 points: a (8, 1024, 3, 128) feature is 12.6 MB

    def __init__(
        self,
        latent_dim: int = 128,
        widths: tuple[int, ...] = (32, 64, 128, 128),
        frame_widths: tuple[int, ...] = (64, 32),
        layernorm: bool = True,
        lift: str = "covariance",
        alpha: float = 0.0,
        surrogate_temperature: float | None = 0.1,
        ln_eps: float = 1e-10,
        eval_precision: str = "float64",
        chiral: bool = False,
        winners_backward: bool = True,
        centroid: bool = False,
        keypoints: int = 0,
        keypoint_read: str = "pooled",
        attention_width: int = 64,
        attention_frame: str = "canonical",
    ):
        super().__init__()
        if lift not in LIFTS:
            raise ValueError(f"lift must be one of {LIFTS}, got {lift!r}")
        if not widths:
            raise ValueError("widths must name at least one VN block width")
        self.latent_dim = latent_dim
        self.layernorm = layernorm
        self.lift = lift
        if eval_precision not in EVAL_PRECISIONS:
            raise ValueError(
                f"eval_precision must be one of {EVAL_PRECISIONS}, got {eval_precision!r}"
            )
        self.eval_precision = eval_precision
        self.winners_backward = winners_backward
        self.centroid = centroid
        if keypoints < 0:
            raise ValueError(f"keypoints must be >= 0, got {keypoints}")
        self.num_keypoints = keypoints
        if keypoint_read not in KEYPOINT_READS:
            raise ValueError(
                f"keypoint_read must be one of {KEYPOINT_READS}, got {keypoint_read!r}"
            )
        self.keypoint_read = keypoint_read
        if attention_frame not in ATTENTION_FRAMES:
            raise ValueError(
                f"attention_frame must be one of {ATTENTION_FRAMES}, got {attention_frame!r}"
            )
        self.attention_frame = attention_frame
        if centroid or keypoints:
            self.invariances = ("permutation",)
        elif not layernorm:
            self.invariances = ("permutation", "rotation", "translation")
        gate_cfg = {
            "alpha": alpha,
            "surrogate_temperature": surrogate_temperature,
        }
        c_in = 3 if lift == "covariance" else 1
        blocks: list[nn.Module] = []
        for c in widths:
            blocks.append(VNBlock(c_in, c, **gate_cfg))
            c_in = c
        self.blocks = nn.Sequential(*blocks)
        self.std_feature = VNStdFeature(c_in, frame_widths, chiral=chiral, **gate_cfg)
        d_inv = self.std_feature.out_features
        self.norm_in = nn.LayerNorm(d_inv, eps=ln_eps) if layernorm else nn.Identity()
        self.to_keypoints = None
        self.point_scores = None
        if keypoints and keypoint_read == "pooled":
            self.to_keypoints = VNLinear(c_in, keypoints)
        elif keypoints:
            self.point_scores = nn.Sequential(
                nn.Linear(3, attention_width),
                nn.GELU(),
                nn.Linear(attention_width, attention_width),
                nn.GELU(),
                nn.Linear(attention_width, keypoints),
            )
        located = (3 if centroid else 0) + 3 * keypoints
        self.proj = nn.Linear(d_inv + located, latent_dim)
        self.norm_out = nn.LayerNorm(latent_dim) if layernorm else nn.Identity()

    def encode(self, points: torch.Tensor) -> torch.Tensor:
        return self._latent_and_keypoints(points)[0]

    def encode_located(self, points: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        if not self.num_keypoints:
            raise ValueError("this encoder has no keypoints (keypoints=0)")
        latent, keypoints = self._latent_and_keypoints(points)
        return latent, keypoints.transpose(1, 2).to(points.dtype)

    def keypoints(self, points: torch.Tensor) -> torch.Tensor:
        """The K equivariant points the projection reads (``keypoints=K``): (B, K, 3), in the
        cloud's frame."""
        return self.located(points)[1]

    def _latent_and_keypoints(
        self, points: torch.Tensor
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        """The latent and the keypoints (B, 3, K) in the evaluation dtype (None without)."""
        inv, mean, pooled = self._vn(points)
        located = [mean] if self.centroid else []
        keypoints = self._keypoints(points, mean, pooled) if self.num_keypoints else None
        if keypoints is not None:
            located.append(keypoints.flatten(1))
        features = self.norm_in(inv.to(points.dtype))
        if located:
            features = torch.cat([features, *(x.to(points.dtype) for x in located)], dim=-1)
        return self.norm_out(self.proj(features)), keypoints

    def _vn(self, points: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """The invariant descriptor (B, 3C), the cloud's mean (B, 3) and the pooled
        equivariant features (B, 3, C), in the evaluation dtype."""
        promote = not self.training and self.eval_precision == "float64"
        x = points.double() if promote else points
        mean = x.mean(dim=1, keepdim=True)
        centred = x - mean  # translation invariance
        if self.lift == "covariance":
            v = covariance_lift(centred)
        else:
            v = centred.unsqueeze(-1)  # (B, N, 3, 1)
        if promote and not torch.is_grad_enabled():
            v = pool_contenders(self.blocks, v, SCREEN_TOL)
        pooled = self._pooled(v)
        return self.std_feature(pooled), mean[:, 0], pooled  # invariant, degree 2

    def _keypoints(
        self, points: torch.Tensor, mean: torch.Tensor, pooled: torch.Tensor
    ) -> torch.Tensor:
        """mean + u_k, u_k = VN-Linear(pooled) or the attention-weighted mean of the centred
        points (``keypoint_read``): (B, 3, K), in the evaluation dtype."""
        if self.to_keypoints is not None:
            return mean[:, :, None] + self.to_keypoints(pooled)
        centred = points.to(mean.dtype) - mean[:, None]  # (B, N, 3)
        rms = centred.square().sum(-1).mean(-1).sqrt()  # (B,), degree 1
        if self.attention_frame == "sensor":
            canonical = centred / rms.clamp_min(1e-12)[:, None, None]
        else:
            frame = self.std_feature.frame(pooled)  # (B, 3, 3), equivariant, degree 1
            size = frame.flatten(1).norm(dim=1) * rms
            canonical = torch.matmul(centred, frame) / size.clamp_min(1e-12)[:, None, None]
        weights = self.point_scores(canonical.to(points.dtype)).softmax(dim=1)  # (B, N, K)
        return mean[:, :, None] + torch.matmul(centred.transpose(1, 2), weights.to(mean.dtype))

    def _pooled(self, v: torch.Tensor) -> torch.Tensor:
        """The VN blocks and the per-channel max-pool: (B, N, 3, c_in) -> (B, 3, C)."""
        if self.winners_backward and torch.is_grad_enabled():
            return winners_max_pool(
                self.blocks, v, screen=lambda x: screen_blocks(self.blocks, x)[0]
            )
        return vn_max_pool(self.blocks(v))


def pool_contenders(blocks: nn.Sequential, v: torch.Tensor, tol: float) -> torch.Tensor:
    """The points of v (B, N, 3, c) whose float64 features could win a channel of the
    max-pool, in their order, found by one float32 pass over every point: those whose
    float32 norm is within ``tol`` of the channel's maximum, and those with a gate within
    ``tol`` of its threshold. Why: float32 round-off moves norms and cosines by ~1e-6, so a
    point outside both sets wins in float64 nowhere; the float64 pass then runs on 1-6 % of
    the points and pools to the same vectors as on all of them (ties go to the first point
    in both). Clouds with fewer contenders are padded with their first one, which cannot
    change a max; a cloud with none (every channel 0, e.g. the blind control's) keeps point 0."""
    norms, doubtful = screen_blocks(blocks, v.float(), tol)  # (B, N, C), (B, N)
    top = norms.amax(dim=1, keepdim=True)  # a channel that is 0 everywhere pools to 0 anyway
    doubtful |= ((norms >= top * (1.0 - tol)) & (top > 0)).any(dim=-1)
    counts = doubtful.sum(dim=1, keepdim=True).clamp_min(1)  # none: every channel pools to 0
    order = torch.argsort((~doubtful).to(torch.uint8), dim=1, stable=True)[:, : int(counts.max())]
    slot = torch.arange(order.shape[1], device=order.device)
    order = torch.where(slot < counts, order, order[:, :1])
    return v.gather(1, order[:, :, None, None].expand(-1, -1, *v.shape[2:]))


@register("equivdp3_chiral")
class ChiralEquivDP3Encoder(EquivDP3Encoder):
    """EquivDP3 with the chiral frame (``chiral=True``), beyond the paper: rotation,
    translation, scale and permutation invariant, but a scene and its mirror image differ."""

    def __init__(self, **cfg):
        super().__init__(**{"chiral": True, **cfg})


@register("equivdp3_centroid")
class CentroidEquivDP3Encoder(EquivDP3Encoder):
    """EquivDP3 told where its cloud's centroid lies (``centroid=True``), beyond the paper:
    the invariant descriptor of the scene's shape plus the offset the centring removes."""

    def __init__(self, **cfg):
        super().__init__(**{"centroid": True, **cfg})


@register("equivdp3_attention")
class AttentionEquivDP3Encoder(EquivDP3Encoder):
    """EquivDP3 with 4 equivariant keypoints read off its own points by invariant attention
    (``keypoints=4, keypoint_read="attention"``), beyond the paper: where a part of the scene
    lies relative to the sensor, as a weighted mean of the points that show it."""

    def __init__(self, **cfg):
        super().__init__(**{"keypoints": 4, "keypoint_read": "attention", **cfg})


@register("equivdp3_keypoints")
class KeypointEquivDP3Encoder(EquivDP3Encoder):
    """EquivDP3 that also reads out 4 learned SIM(3)-equivariant points (``keypoints=4``),
    beyond the paper: the invariant descriptor of the scene's shape plus where its parts lie
    relative to the sensor."""

    def __init__(self, **cfg):
        super().__init__(**{"keypoints": 4, **cfg})
