"""Each VN layer: rotation equivariance (or invariance), scale homogeneity, gate semantics."""

import pytest
import torch

from equivdp3.encoders.pointnet import random_rotations
from equivdp3.encoders.vn import (
    VNBlock,
    VNGate,
    VNLinear,
    VNStdFeature,
    screen_blocks,
    sq_norm,
    vec_dot,
    vn_max_pool,
)

B, N = 4, 50


@pytest.fixture
def gen():
    return torch.Generator().manual_seed(0)


def features(c: int, gen, points: bool = True) -> torch.Tensor:
    shape = (B, N, 3, c) if points else (B, 3, c)
    return torch.randn(shape, generator=gen, dtype=torch.float64)


def rotate(v: torch.Tensor, rot: torch.Tensor) -> torch.Tensor:
    """Apply one rotation per batch item to every channel vector (dim -2)."""
    if v.dim() == 4:
        return torch.einsum("bij,bnjc->bnic", rot, v)
    return torch.einsum("bij,bjc->bic", rot, v)


def seeded(cls, *args, **kw):
    torch.manual_seed(0)
    return cls(*args, **kw).double()


def rotations(gen):
    return random_rotations(B, dtype=torch.float64, generator=gen)


def test_vn_linear_is_equivariant_and_linear_in_scale(gen):
    layer = seeded(VNLinear, 5, 7)
    v, rot = features(5, gen), rotations(gen)
    out = layer(v)
    assert out.shape == (B, N, 3, 7)
    torch.testing.assert_close(layer(rotate(v, rot)), rotate(out, rot))
    torch.testing.assert_close(layer(2.5 * v), 2.5 * out)
    # no bias: the zero feature maps to zero
    assert not any("bias" in n for n, _ in layer.named_parameters())


def test_vn_gate_is_equivariant_and_scale_homogeneous(gen):
    gate = seeded(VNGate, 6)
    v, rot = features(6, gen), rotations(gen)
    out = gate(v)
    torch.testing.assert_close(gate(rotate(v, rot)), rotate(out, rot))
    torch.testing.assert_close(gate(0.3 * v), 0.3 * out)


def test_vn_gate_keeps_or_zeroes_whole_vectors(gen):
    gate = seeded(VNGate, 6)
    v = features(6, gen)
    q = torch.einsum("oc,bndc->bndo", gate.direction.weight, v)
    keep = (v * q).sum(dim=2) >= 0  # (B, N, C)
    expected = torch.where(keep[:, :, None, :], v, torch.zeros_like(v))
    torch.testing.assert_close(gate(v), expected)
    assert 0 < keep.float().mean() < 1  # both branches are exercised


def test_leaky_gate_scales_rejected_vectors_by_alpha(gen):
    gate = seeded(VNGate, 4, alpha=0.25)
    hard = seeded(VNGate, 4, alpha=0.0)
    v = features(4, gen)
    kept = hard(v)
    rejected = v - kept  # the vectors the hard gate zeroed
    torch.testing.assert_close(gate(v), kept + 0.25 * rejected)


def test_gate_surrogate_trains_direction_without_changing_forward(gen):
    v = features(6, gen).requires_grad_(True)
    st = seeded(VNGate, 6, surrogate_temperature=0.1)
    pure = seeded(VNGate, 6, surrogate_temperature=None)
    out_st, out_pure = st(v), pure(v)
    torch.testing.assert_close(out_st, out_pure, rtol=0, atol=0)
    out_st.pow(2).sum().backward()
    assert st.direction.weight.grad.abs().sum() > 0
    out_pure.pow(2).sum().backward()
    assert pure.direction.weight.grad is None or pure.direction.weight.grad.abs().sum() == 0


def test_vn_block_matches_linear_then_gate(gen):
    block = seeded(VNBlock, 3, 8)
    v, rot = features(3, gen), rotations(gen)
    torch.testing.assert_close(block(v), block.gate(block.linear(v)))
    torch.testing.assert_close(block(rotate(v, rot)), rotate(block(v), rot))


@pytest.mark.parametrize("alpha", [0.0, 0.2])
@pytest.mark.parametrize("chunk", [7, 512])
def test_screen_blocks_gives_the_blocks_norms_and_their_doubtful_gates(gen, alpha, chunk):
    """The fused, chunked screen against the blocks run one by one: the same squared norms
    (chunks that split a cloud included), and a point is doubtful exactly when one of its
    gates has |cos(y, q)| below the tolerance in some block."""
    torch.manual_seed(0)
    blocks = torch.nn.Sequential(VNBlock(3, 8, alpha=alpha), VNBlock(8, 16, alpha=alpha)).double()
    v = features(3, gen)
    tol = 0.05
    norms, near = screen_blocks(blocks, v, tol, chunk=chunk)
    torch.testing.assert_close(norms, sq_norm(blocks(v)))
    expected = torch.zeros(B, N, dtype=torch.bool)
    h = v
    for block in blocks:
        y = block.linear(h)
        q = block.gate.direction(y)
        cos = vec_dot(y, q) / (sq_norm(y) * sq_norm(q)).sqrt()
        expected |= (cos.abs() < tol).any(dim=-1)
        h = block(h)
    assert expected.any() and not expected.all()  # the tolerance separates some points
    assert torch.equal(near, expected)
    assert screen_blocks(blocks, v)[1] is None


def test_max_pool_by_norm_picks_the_longest_vector_per_channel(gen):
    v, rot = features(5, gen), rotations(gen)
    pooled = vn_max_pool(v)
    assert pooled.shape == (B, 3, 5)
    idx = v.norm(dim=2).argmax(dim=1)  # (B, C)
    for b in range(B):
        for c in range(5):
            torch.testing.assert_close(pooled[b, :, c], v[b, idx[b, c], :, c])
    torch.testing.assert_close(vn_max_pool(rotate(v, rot)), rotate(pooled, rot))
    perm = torch.randperm(N, generator=gen)
    torch.testing.assert_close(vn_max_pool(v[:, perm]), pooled)
    torch.testing.assert_close(vn_max_pool(3.0 * v), 3.0 * pooled)


def test_std_feature_is_invariant_and_quadratic_in_scale(gen):
    std = seeded(VNStdFeature, 16, (8, 4))
    v, rot = features(16, gen, points=False), rotations(gen)
    out = std(v)
    assert out.shape == (B, 48)
    frame = std.frame(v)
    assert frame.shape == (B, 3, 3)
    torch.testing.assert_close(std.frame(rotate(v, rot)), rotate(frame, rot))
    torch.testing.assert_close(std(rotate(v, rot)), out)
    torch.testing.assert_close(std(2.0 * v), 4.0 * out)
    # the scalars are the channels' coordinates on the frame
    coords = torch.einsum("bd,bdk->bk", v[:, :, 3], frame)
    torch.testing.assert_close(out.reshape(B, 16, 3)[:, 3], coords)


MIRROR = torch.diag(torch.tensor([1.0, -1.0, 1.0], dtype=torch.float64))


def test_chiral_std_feature_keeps_rotation_and_scale_invariance(gen):
    std = seeded(VNStdFeature, 16, (8, 4), chiral=True)
    v, rot = features(16, gen, points=False), rotations(gen)
    out = std(v)
    assert out.shape == (B, 48)
    torch.testing.assert_close(std.frame(rotate(v, rot)), rotate(std.frame(v), rot))
    torch.testing.assert_close(std(rotate(v, rot)), out)
    torch.testing.assert_close(std(2.0 * v), 4.0 * out)


def test_std_feature_is_mirror_invariant_unless_chiral(gen):
    v = features(16, gen, points=False)
    mirrored = rotate(v, MIRROR.expand(B, 3, 3))
    plain = seeded(VNStdFeature, 16, (8, 4))
    torch.testing.assert_close(plain(mirrored), plain(v))  # every VN op commutes with O(3)
    chiral = seeded(VNStdFeature, 16, (8, 4), chiral=True)
    out, out_m = chiral(v).reshape(B, 16, 3), chiral(mirrored).reshape(B, 16, 3)
    torch.testing.assert_close(out_m[..., :2], out[..., :2])  # on e_1, e_2: the same
    torch.testing.assert_close(out_m[..., 2], -out[..., 2])  # on e_1 x e_2: the sign flips
    assert out[..., 2].abs().mean() > 1e-2 * out.abs().mean()


def test_layers_reject_bad_widths():
    with pytest.raises(ValueError):
        VNLinear(0, 3)
    with pytest.raises(ValueError):
        VNGate(3, alpha=1.5)
    with pytest.raises(ValueError):
        VNGate(3, surrogate_temperature=0.0)
