"""Every encoder: registry, sizes, permutation invariance, gradients, bad input, edge cases."""

import pytest
import torch
from torch import nn

from equivdp3.encoders import InvalidPointCloud, UnknownEncoder, available, make
from equivdp3.encoders.base import winners_max_pool
from equivdp3.encoders.invariance import PAPER_PARAMETERS, seeded_encoder
from equivdp3.encoders.pointnet import random_rotations
from equivdp3.encoders.synthetic import structured_clouds
from equivdp3.spec import ENCODERS, SIGHTED_ENCODERS

NAMES = list(ENCODERS)
SIGHTED = list(SIGHTED_ENCODERS)


@pytest.fixture(scope="module")
def clouds():
    return structured_clouds(3, 96, torch.Generator().manual_seed(1)).float()


def test_registry_lists_every_encoder_and_names_unknown_ones():
    assert sorted(available()) == sorted(NAMES)
    with pytest.raises(UnknownEncoder, match="available"):
        make("pointnet++")


@pytest.mark.parametrize("name", NAMES)
def test_parameter_count_within_ten_percent_of_paper(name):
    n = make(name).num_parameters()
    paper = PAPER_PARAMETERS[name]
    assert abs(n - paper) <= 0.1 * paper, (name, n, paper)


@pytest.mark.parametrize("name", NAMES)
@pytest.mark.parametrize("num_points", [1, 7, 96])
def test_shape_and_finiteness_for_any_n(name, num_points, clouds):
    enc = seeded_encoder(name, 0).eval()
    z = enc(clouds[:, :num_points])
    assert z.shape == (3, enc.latent_dim)
    assert torch.isfinite(z).all()


@pytest.mark.parametrize("name", NAMES)
def test_degenerate_clouds_give_finite_latents(name):
    enc = seeded_encoder(name, 0).eval()
    same = torch.full((2, 64, 3), 0.37)
    one = torch.tensor([[[1.0, -2.0, 0.5]]])
    zeros = torch.zeros(1, 10, 3)
    for pts in (same, one, zeros):
        assert torch.isfinite(enc(pts)).all()


@pytest.mark.parametrize("name", SIGHTED)
def test_permutation_invariance(name, clouds):
    enc = seeded_encoder(name, 0).eval()
    perm = torch.randperm(clouds.shape[1], generator=torch.Generator().manual_seed(2))
    with torch.no_grad():
        torch.testing.assert_close(enc(clouds[:, perm]), enc(clouds), rtol=1e-5, atol=1e-5)


@pytest.mark.parametrize("name", SIGHTED)
def test_gradients_reach_every_parameter(name, clouds):
    enc = seeded_encoder(name, 0).train()
    enc(clouds).pow(2).sum().backward()
    missing = [n for n, p in enc.named_parameters() if p.grad is None or not p.grad.abs().sum()]
    assert not missing, missing


@pytest.mark.parametrize("name", SIGHTED)
def test_dtype_follows_the_module(name, clouds):
    enc = seeded_encoder(name, 0).double().eval()
    z = enc(clouds)  # float32 in, module float64
    assert z.dtype == torch.float64


@pytest.mark.parametrize("name", NAMES)
def test_bad_input_raises_named_errors(name):
    enc = make(name)
    with pytest.raises(InvalidPointCloud, match=r"\(B, N, 3\)"):
        enc(torch.zeros(10, 3))
    with pytest.raises(InvalidPointCloud, match=r"\(B, N, 3\)"):
        enc(torch.zeros(2, 10, 6))
    with pytest.raises(InvalidPointCloud, match="N = 0"):
        enc(torch.zeros(2, 0, 3))
    bad = torch.zeros(3, 10, 3)
    bad[0, 1, 2] = float("nan")
    bad[2, 4, 0] = float("inf")
    bad[2, 5, 1] = float("nan")
    with pytest.raises(InvalidPointCloud, match=r"3 non-finite .*item 0: 1, item 2: 2"):
        enc(bad)
    with pytest.raises(InvalidPointCloud):
        enc([[0.0, 0.0, 0.0]])


@pytest.mark.parametrize("name", SIGHTED)
def test_device_mismatch_is_named(name):
    enc = make(name)
    with pytest.raises(InvalidPointCloud, match="move one of them"):
        enc(torch.zeros(1, 4, 3, device="meta"))


def test_blind_is_its_inner_encoder_fed_zero_clouds(clouds):
    """The paper's blind control: EquivDP3's encoder on a zeroed cloud, whatever it is shown."""
    blind = seeded_encoder("blind", 0).eval()
    inner = seeded_encoder("equivdp3", 0).eval()
    inner.load_state_dict(blind.inner.state_dict())
    assert blind.num_parameters() == inner.num_parameters()
    with torch.no_grad():
        z = blind(clouds)
        torch.testing.assert_close(z, inner(torch.zeros_like(clouds)))
        torch.testing.assert_close(z, blind(torch.randn_like(clouds)))
    assert z.shape == (3, inner.latent_dim) and z.norm() > 0
    blind.train()(clouds).sum().backward()  # a learned constant: its output layers train
    assert any(p.grad is not None and p.grad.abs().sum() > 0 for p in blind.parameters())
    with pytest.raises(ValueError, match="sighted"):
        make("blind", inner="proprio")


def test_proprio_consumes_no_cloud():
    enc = make("proprio")
    z = enc(torch.randn(5, 32, 3))
    assert z.shape == (5, 0) and enc.num_parameters() == 0


def test_pointnet_aug_rotates_in_training_only(clouds):
    aug = seeded_encoder("pointnet_aug", 0, group=2)
    plain = seeded_encoder("pointnet", 0)
    plain.load_state_dict(aug.state_dict())
    pair = torch.cat([clouds[:1], clouds[:1]])  # one sample, two observation steps
    aug.eval()
    torch.testing.assert_close(aug(pair), plain.eval()(pair))
    torch.testing.assert_close(aug(pair), aug(pair))
    aug.train()
    plain.train()
    with torch.no_grad():
        z1, z2 = aug(pair), aug(pair)
        ref = plain(pair)
    torch.testing.assert_close(z1[0], z1[1])  # the two steps share one rotation
    assert (z1 - z2).norm() > 1e-3 * z1.norm()  # a fresh rotation per call
    assert (z1 - ref).norm() > 1e-3 * ref.norm()  # differs from the unrotated network


def test_chunks_never_split_a_pointnet_aug_sample(clouds):
    """Chunks of 4 clouds asked for, 3 observation steps per sample: chunks hold whole
    samples (3 clouds), so each sample's steps still share one rotation."""
    aug = make("pointnet_aug", group=3).train()
    aug.chunk_points = 4 * clouds.shape[1]
    batch = clouds.repeat_interleave(3, dim=0)  # 3 samples, each one cloud seen 3 times
    with torch.no_grad():
        z = aug(batch).view(3, 3, -1)
    torch.testing.assert_close(z, z[:, :1].expand_as(z))


def test_pointnet_aug_rejects_a_batch_that_splits_a_sample(clouds):
    aug = make("pointnet_aug", group=2).train()
    with pytest.raises(InvalidPointCloud, match="multiple of 2"):
        aug(clouds)  # 3 clouds
    aug.eval()
    assert aug(clouds).shape == (3, 128)  # no rotation, no constraint
    with pytest.raises(ValueError):
        make("pointnet_aug", group=0)


@pytest.mark.parametrize("name", ["equivdp3", "pointnet", "dgcnn", "pct"])
def test_batch_chunking_does_not_change_the_latent(name, clouds):
    enc = seeded_encoder(name, 0).eval()
    batch = torch.cat([clouds, clouds.flip(1), 2 * clouds])[:, :32]  # 9 clouds of 32 points
    with torch.no_grad():
        enc.chunk_points = None
        whole = enc(batch)
        enc.chunk_points = 64  # chunks of 2 clouds
        chunked = enc(batch)
    torch.testing.assert_close(chunked, whole, rtol=1e-5, atol=1e-6)


def test_equivdp3_layernorm_switch_removes_both_norms():
    with_ln = make("equivdp3")
    without = make("equivdp3", layernorm=False)
    n_ln = sum(isinstance(m, torch.nn.LayerNorm) for m in with_ln.modules())
    assert n_ln == 2
    assert not any(isinstance(m, torch.nn.LayerNorm) for m in without.modules())
    assert "scale" in with_ln.invariances and "scale" not in without.invariances


def test_equivdp3_latent_depends_on_the_cloud(clouds):
    """The covariance lift makes the latent informative; with p alone (Algorithm 1 taken
    literally) every VN feature is parallel to its point and the latent is a constant."""
    other = structured_clouds(3, 96, torch.Generator().manual_seed(7)).float()
    lifted = seeded_encoder("equivdp3", 0).eval()
    literal = seeded_encoder("equivdp3", 0, lift="none").eval()
    with torch.no_grad():
        z_a, z_b = lifted(clouds), lifted(other)
        assert ((z_a - z_b).norm(dim=1) > 0.05 * z_a.norm(dim=1)).all()
        y_a, y_b = literal(clouds), literal(other)
        assert ((y_a - y_b).norm(dim=1) < 1e-3 * y_a.norm(dim=1)).all()


def test_equivdp3_sees_a_mirrored_scene_as_the_same_unless_chiral(clouds):
    """The paper's encoder is invariant to reflections too (every VN op commutes with O(3)):
    a box yawed left and one yawed right look alike. The chiral frame tells them apart and
    keeps rotation, translation and scale invariance."""
    mirror = torch.tensor([1.0, -1.0, 1.0])
    plain = seeded_encoder("equivdp3", 0).eval()
    chiral = seeded_encoder("equivdp3_chiral", 0).eval()
    rot = random_rotations(len(clouds), generator=torch.Generator().manual_seed(1))
    moved = 1.7 * clouds @ rot.transpose(1, 2) + torch.tensor([0.3, -0.2, 0.5])
    with torch.no_grad():
        z = plain(clouds)
        torch.testing.assert_close(plain(clouds * mirror), z, atol=1e-5, rtol=0)
        zc = chiral(clouds)
        torch.testing.assert_close(chiral(moved), zc, atol=1e-4, rtol=0)
        gap = (chiral(clouds * mirror) - zc).norm(dim=1) / zc.norm(dim=1)
    assert gap.min() > 1e-2, gap  # invariance errors are below 1e-5


def test_equivdp3_centroid_sees_where_the_scene_lies_and_nothing_else_new(clouds):
    """The centroid variant keeps the invariant descriptor of the scene's shape (a rotation
    about the centroid leaves its latent alone) and adds where the scene lies: a translation,
    which the plain encoder cannot see, moves its latent."""
    plain = seeded_encoder("equivdp3", 0).eval()
    located = seeded_encoder("equivdp3_centroid", 0).eval()
    rot = random_rotations(len(clouds), generator=torch.Generator().manual_seed(1))
    mean = clouds.mean(dim=1, keepdim=True)
    turned = (clouds - mean) @ rot.transpose(1, 2) + mean
    shifted = clouds + torch.tensor([0.3, -0.2, 0.0])
    with torch.no_grad():
        z = located(clouds)
        torch.testing.assert_close(located(turned), z, atol=1e-4, rtol=0)
        torch.testing.assert_close(plain(shifted), plain(clouds), atol=1e-5, rtol=0)
        gap = (located(shifted) - z).norm(dim=1) / z.norm(dim=1)
    assert gap.min() > 1e-2, gap


@pytest.mark.parametrize("mode", ["train", "eval"])
def test_located_gives_the_latent_and_keypoints_of_separate_calls_across_chunks(mode):
    """``located``: one pass gives ``forward``'s latent and ``keypoints``' points, also when
    the batch is split into the encoder's chunks of clouds (here 3 chunks of 2)."""
    enc = seeded_encoder("equivdp3_attention", 0).train(mode == "train")
    enc.chunk_points = 2 * 96
    x = structured_clouds(5, 96, torch.Generator().manual_seed(4)).float()
    with torch.no_grad():
        latent, keypoints = enc.located(x)
        torch.testing.assert_close(latent, enc(x), rtol=0, atol=0)
        torch.testing.assert_close(keypoints, enc.keypoints(x), rtol=0, atol=0)
        one = [enc.located(c[None]) for c in x]
    torch.testing.assert_close(latent, torch.cat([z for z, _ in one]), rtol=1e-4, atol=1e-5)
    torch.testing.assert_close(keypoints, torch.cat([k for _, k in one]), rtol=1e-4, atol=1e-5)
    with pytest.raises(ValueError, match="no keypoints"):
        seeded_encoder("pointnet", 0).located(x)


@pytest.mark.parametrize(
    "name, learned",
    [("equivdp3_keypoints", "to_keypoints"), ("equivdp3_attention", "point_scores")],
)
def test_equivdp3_keypoints_move_exactly_with_the_cloud(name, learned, clouds):
    """The keypoints are SIM(3)-equivariant: under P -> s P R^T + t each point maps to
    s p R^T + t (float64 evaluation, so to round-off), and they are learned (the planner's
    loss reaches their weights); the latent that reads them sees a translation."""
    enc = seeded_encoder(name, 0).eval()
    rot = random_rotations(len(clouds), generator=torch.Generator().manual_seed(1))
    shift = torch.tensor([0.3, -0.2, 0.5])
    moved = 1.7 * clouds @ rot.transpose(1, 2) + shift
    with torch.no_grad():
        k = enc.keypoints(clouds)
        assert k.shape == (len(clouds), 4, 3)
        torch.testing.assert_close(enc.keypoints(moved), 1.7 * k @ rot.transpose(1, 2) + shift)
        z = enc(clouds)
        gap = (enc(clouds + shift) - z).norm(dim=1) / z.norm(dim=1)
    assert gap.min() > 1e-2, gap
    enc.train()
    enc(clouds).square().sum().backward()
    assert sum(p.grad.abs().sum() for p in getattr(enc, learned).parameters()) > 0
    with pytest.raises(ValueError, match="no keypoints"):
        seeded_encoder("equivdp3", 0).keypoints(clouds)


@pytest.mark.parametrize(
    "name",
    [
        "equivdp3",
        "equivdp3_chiral",
        "equivdp3_centroid",
        "equivdp3_keypoints",
        "equivdp3_attention",
        "pointnet",
        "pointnet_aug",
    ],
)
def test_winners_backward_gives_the_plain_values_and_gradients(name, clouds):
    """The graph on each channel's winning point only (training's fast path) against the
    graph on every point: same latents, same weight gradients; and the fast path does run
    the per-point network on fewer than C points."""
    x = structured_clouds(4, 512, torch.Generator().manual_seed(2)).float()
    torch.manual_seed(0)
    fast = make(name).train()
    plain = make(name, winners_backward=False).train()
    plain.load_state_dict(fast.state_dict())
    weights = torch.randn(4, fast.latent_dim, generator=torch.Generator().manual_seed(3))
    per_point = "blocks" if name.startswith("equivdp3") else "mlp"
    seen = []
    getattr(fast, per_point).register_forward_pre_hook(lambda m, a: seen.append(a[0].shape[1]))
    latents, grads = [], []
    for enc in (fast, plain):
        torch.manual_seed(4)  # pointnet_aug's rotation
        z = enc(x)
        (z * weights).sum().backward()
        latents.append(z.detach())
        grads.append({k: p.grad for k, p in enc.named_parameters()})
    channels = fast.blocks[-1].linear.weight.shape[0] if per_point == "blocks" else 256
    # the graph runs on each cloud's distinct winners (fewer than C: one point wins many
    # channels); EquivDP3 ranks the points by its fused screen (vn.screen_blocks)
    *screen, graph = seen
    assert screen == ([] if per_point == "blocks" else [512]) and 0 < graph < channels
    torch.testing.assert_close(latents[0], latents[1], rtol=1e-5, atol=1e-6)
    for k, g in grads[1].items():
        assert (grads[0][k] - g).norm() <= 1e-4 * g.norm() + 1e-9, k


def test_sensor_frame_attention_keypoints_follow_translation_and_scale_not_rotation(clouds):
    """``attention_frame="sensor"``: the scores read the centred points in the sensor's axes,
    so the keypoints map exactly under P -> s P + t and not under a rotation; an unknown
    frame is refused."""
    with pytest.raises(ValueError, match="attention_frame"):
        make("equivdp3_attention", attention_frame="world")
    enc = seeded_encoder("equivdp3_attention", 0, attention_frame="sensor").eval()
    shift = torch.tensor([0.3, -0.2, 0.5])
    rot = random_rotations(len(clouds), generator=torch.Generator().manual_seed(1))
    with torch.no_grad():
        k = enc.keypoints(clouds)
        torch.testing.assert_close(enc.keypoints(1.7 * clouds + shift), 1.7 * k + shift)
        turned = enc.keypoints(clouds @ rot.transpose(1, 2))
    assert (turned - k @ rot.transpose(1, 2)).norm(dim=-1).min() > 1e-3


def test_attention_keypoints_sit_on_the_points_they_weigh(clouds):
    """An attention keypoint is a convex combination of the cloud's points: inside its
    bounding box, and the cloud's mean when every point scores the same."""
    enc = seeded_encoder("equivdp3_attention", 0).eval()
    with torch.no_grad():
        k = enc.keypoints(clouds)
        low, high = clouds.amin(dim=1, keepdim=True), clouds.amax(dim=1, keepdim=True)
        assert bool(((k >= low - 1e-6) & (k <= high + 1e-6)).all())
        last = enc.point_scores[-1]
        last.weight.zero_()
        last.bias.zero_()
        torch.testing.assert_close(enc.keypoints(clouds), clouds.mean(1, keepdim=True).expand_as(k))


def test_winners_max_pool_reads_each_channel_off_its_own_winner():
    """A per-point network whose winners repeat across channels and differ across clouds:
    the pooled values and the weight gradients are the plain max's."""
    torch.manual_seed(0)
    net = nn.Sequential(nn.Linear(3, 16), nn.ReLU(), nn.Linear(16, 24))
    x = torch.randn(3, 40, 3, generator=torch.Generator().manual_seed(1))
    winners = net(x).argmax(dim=1)
    assert all(len(set(w.tolist())) < 24 for w in winners)  # repeats, as in the encoders
    weights = torch.randn(3, 24, generator=torch.Generator().manual_seed(2))
    pooled, grads = [], []
    for pool in (winners_max_pool(net, x), net(x).amax(dim=1)):
        net.zero_grad()
        (pool * weights).sum().backward()
        pooled.append(pool.detach())
        grads.append([p.grad.clone() for p in net.parameters()])
    torch.testing.assert_close(pooled[0], pooled[1])
    for fast, plain in zip(*grads, strict=True):
        torch.testing.assert_close(fast, plain)
