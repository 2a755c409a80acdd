"""The fast VN layers against a straightforward reference written here, value and gradient.

The reference is the textbook form of each rule (linalg norms over dim -2, the
straight-through gate as hard + (soft - soft.detach()), a plain autograd graph); the library
fuses the gate into one autograd Function and sums coordinates as contiguous slices. Both
must agree to round-off, forward and backward, and the encoder assembled from reference
layers must give the library encoder's latent."""

import pytest
import torch

from equivdp3.encoders.equivdp3 import SCREEN_TOL, covariance_lift, pool_contenders
from equivdp3.encoders.invariance import seeded_encoder
from equivdp3.encoders.pointnet import random_rotations
from equivdp3.encoders.synthetic import structured_clouds
from equivdp3.encoders.vn import VNBlock, VNGate, vn_max_pool


def ref_gate(v, q, alpha, temperature, eps):
    dot = (v * q).sum(dim=-2, keepdim=True)
    gate = (dot >= 0).to(v.dtype)
    if temperature is not None and torch.is_grad_enabled() and v.requires_grad:
        norms = torch.linalg.vector_norm(v, dim=-2, keepdim=True) * torch.linalg.vector_norm(
            q, dim=-2, keepdim=True
        )
        soft = torch.sigmoid(dot / (norms + eps) / temperature)
        gate = gate + (soft - soft.detach())
    if alpha:
        gate = alpha + (1.0 - alpha) * gate
    return v * gate


def ref_block(block: VNBlock, v):
    y = torch.einsum("oc,...dc->...do", block.linear.weight.to(v.dtype), v)
    q = torch.einsum("oc,...dc->...do", block.gate.direction.weight.to(v.dtype), y)
    g = block.gate
    return ref_gate(y, q, g.alpha, g.surrogate_temperature, g.eps)


def ref_max_pool(v):
    idx = torch.linalg.vector_norm(v, dim=-2).argmax(dim=1)  # (B, C)
    b = torch.arange(v.shape[0])[:, None]
    c = torch.arange(v.shape[-1])[None, :]
    return v.permute(0, 1, 3, 2)[b, idx, c].transpose(1, 2)  # (B, 3, C)


def ref_encoder(enc, points):
    x = points - points.mean(dim=1, keepdim=True)
    v = covariance_lift(x)
    for block in enc.blocks:
        v = ref_block(block, v)
    v = ref_max_pool(v)
    std = enc.std_feature
    h = v
    for block in std.frame_net:
        h = ref_block(block, h)
    frame = torch.einsum("oc,bdc->bdo", std.to_frame.weight.to(v.dtype), h)
    inv = torch.einsum("bdc,bdk->bck", v, frame).flatten(1).to(enc.proj.weight.dtype)
    return enc.norm_out(enc.proj(enc.norm_in(inv)))


@pytest.fixture
def gen():
    return torch.Generator().manual_seed(0)


@pytest.mark.parametrize("alpha", [0.0, 0.2])
@pytest.mark.parametrize("temperature", [0.1, None])
def test_gate_value_and_gradient_match_the_reference(gen, alpha, temperature):
    torch.manual_seed(0)
    gate = VNGate(6, alpha=alpha, surrogate_temperature=temperature).double()
    v = torch.randn(3, 40, 3, 6, generator=gen, dtype=torch.float64)
    v[0, :5] = 0.0  # zero vectors (padding, fully gated channels): finite gradients
    v[1, 7] = v[1, 8]  # exact duplicates
    grad_out = torch.randn(v.shape, generator=gen, dtype=torch.float64)

    def run(fn):
        x = v.clone().requires_grad_(True)
        gate.zero_grad(set_to_none=True)
        out = fn(x)
        out.backward(grad_out)
        w = gate.direction.weight.grad
        return out.detach(), x.grad, torch.zeros_like(gate.direction.weight) if w is None else w

    fast = run(gate)
    ref = run(lambda x: ref_gate(x, gate.direction(x), alpha, temperature, gate.eps))
    torch.testing.assert_close(fast[0], ref[0], rtol=0, atol=0)
    for a, b in zip(fast[1:], ref[1:], strict=True):
        assert torch.isfinite(a).all()
        torch.testing.assert_close(a, b, rtol=1e-10, atol=1e-12)
    if temperature is not None:
        assert fast[2].abs().sum() > 0


def test_block_and_pool_match_the_reference(gen):
    torch.manual_seed(0)
    block = VNBlock(5, 16)
    v = torch.randn(2, 64, 3, 5, generator=gen)
    with torch.no_grad():
        fast, ref = block(v), ref_block(block, v)
        torch.testing.assert_close(fast, ref, rtol=1e-5, atol=1e-6)
        torch.testing.assert_close(vn_max_pool(ref), ref_max_pool(ref), rtol=0, atol=0)


def test_encoder_matches_the_reference_in_train_and_eval(gen):
    clouds = structured_clouds(3, 256, gen).float()
    enc = seeded_encoder("equivdp3", 0)
    enc.train()
    x = clouds.clone()
    z_fast = enc(x)
    z_ref = ref_encoder(enc, x)
    torch.testing.assert_close(z_fast, z_ref, rtol=1e-5, atol=1e-6)
    # gradients of every parameter agree with the plain autograd graph
    grads = torch.autograd.grad(z_fast.pow(2).sum(), list(enc.parameters()))
    grads_ref = torch.autograd.grad(z_ref.pow(2).sum(), list(enc.parameters()))
    for a, b in zip(grads, grads_ref, strict=True):
        torch.testing.assert_close(a, b, rtol=1e-4, atol=1e-5)
    enc.eval()
    with torch.no_grad():
        z_eval = enc(clouds)
        assert z_eval.dtype == torch.float32
        torch.testing.assert_close(z_eval, ref_encoder(enc, clouds.double()), rtol=1e-6, atol=1e-6)
        # float64 eval arithmetic and float32 training arithmetic: the same function
        torch.testing.assert_close(z_eval, z_fast.detach(), rtol=1e-4, atol=1e-5)


def test_eval_precision_module_computes_in_the_module_dtype(gen):
    clouds = structured_clouds(2, 128, gen).float()
    enc = seeded_encoder("equivdp3", 0, eval_precision="module").eval()
    with torch.no_grad():
        torch.testing.assert_close(enc(clouds), ref_encoder(enc, clouds), rtol=1e-5, atol=1e-6)
    with pytest.raises(ValueError, match="eval_precision"):
        seeded_encoder("equivdp3", 0, eval_precision="half")


def test_the_seed0_trial28_cloud_is_invariant():
    """The cloud that broke the table: in float32 one gate of a pool-winning point sat at
    cos = -2.6e-7 and flipped under rotation (latent error 4e-2). Same draw order as
    run_invariance_check(seed=0)."""
    g = torch.Generator().manual_seed(0)
    clouds = structured_clouds(100, 1024, g)
    rot = random_rotations(100, dtype=torch.float64, generator=g)
    cloud, world_R = clouds[28:29], rot[28]
    enc = seeded_encoder("equivdp3", 0).eval()
    with torch.no_grad():
        z = enc(cloud.float())
        z_rot = enc((cloud @ world_R.T).float())
    assert float((z_rot - z).norm() / z.norm()) < 1e-5


def test_float64_eval_pools_over_itspool_contenders_as_over_every_point():
    """The float32 screen (equivdp3.pool_contenders) keeps every point that can win a channel in
    float64: pooled over the contenders, the float64 features equal those pooled over every
    point, exactly, on clouds with a gate at round-off from its threshold (seed 0, trial 28,
    rotated), exact ties (duplicated points), a channel that is 0 everywhere and an all-zero cloud; and the
    contenders are a small share of the points."""
    g = torch.Generator().manual_seed(0)
    clouds = structured_clouds(100, 1024, g)
    rot = random_rotations(100, dtype=torch.float64, generator=g)
    tied = clouds[:1].clone()
    tied[:, 512:] = tied[:, :512]
    zeros = torch.zeros_like(tied)  # the blind control's cloud: no contender at all
    batch = torch.cat([clouds[20:30], clouds[28:29] @ rot[28].T, tied, zeros]).float().double()
    enc = seeded_encoder("equivdp3", 0).eval()
    with torch.no_grad():
        enc.blocks[-1].linear.weight[5] = 0.0  # channel 5 of the last block: 0 everywhere
        v = covariance_lift(batch - batch.mean(dim=1, keepdim=True))
        contenders = pool_contenders(enc.blocks, v, SCREEN_TOL)
        pooled = vn_max_pool(enc.blocks(contenders))
        assert torch.equal(pooled, vn_max_pool(enc.blocks(v)))
    assert contenders.shape[1] < 1024 // 4
