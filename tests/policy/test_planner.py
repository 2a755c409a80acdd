"""The DP3 planner: sizes, conditioning, the policy API, save/load, the fast path."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from equivdp3 import encoders
from equivdp3.policy import (
    CheckpointMismatch,
    DP3Planner,
    InvalidObservation,
    PolicyConfigError,
    fast,
    preset,
)
from equivdp3.policy.fast import (
    GemmConv1d,
    Int8Matmul,
    inference_copy,
    int8_available,
    weight_bytes,
)
from equivdp3.policy.normalizer import MinMaxNormalizer
from equivdp3.policy.planner import apply_deadband
from equivdp3.policy.unet import ConditionalUnet1D

TINY = dict(down_dims=(16, 32, 64), step_embed_dim=16, state_dim=5, action_dim=4, num_points=32)


def tiny(encoder="pointnet", **kw):
    return DP3Planner(preset("cpu", encoder=encoder, **{**TINY, **kw}), seed=0)


def obs(rng, n=32, s=5):
    return {"point_cloud": rng.normal(size=(n, 3)), "state": rng.normal(size=(s,))}


def test_paper_unet_size_matches_dp3():
    cfg = preset("paper")
    with torch.device("meta"):
        unet = ConditionalUnet1D(
            cfg.action_dim,
            2 * (128 + 64),
            cfg.down_dims,
            cfg.kernel_size,
            cfg.n_groups,
            cfg.step_embed_dim,
        )
    n = sum(p.numel() for p in unet.parameters())
    assert abs(n - 262.88e6) / 262.88e6 < 0.02, n
    assert not any(isinstance(m, torch.nn.modules.batchnorm._BatchNorm) for m in unet.modules())


@pytest.mark.parametrize("name", encoders.available())
def test_every_encoder_plugs_in(name):
    torch.manual_seed(0)
    planner = tiny(name)
    latent = planner.encoder.latent_dim
    assert planner.cond_dim == 2 * (latent + 64)
    batch = {
        "point_cloud": torch.randn(3, 2, 32, 3),
        "state": torch.randn(3, 2, 5),
        "action": torch.randn(3, 16, 4),
    }
    planner.fit_normalizers(batch["action"], batch["state"])
    loss = planner.compute_loss(batch, generator=torch.Generator().manual_seed(0))
    loss.backward()
    assert torch.isfinite(loss)
    chunk = planner.predict_action_chunk([obs(np.random.default_rng(0))] * 2)
    assert chunk.shape == (8, 4) and np.isfinite(chunk).all()


def test_blind_and_paper_conditioning_widths():
    assert tiny("blind").cond_dim == tiny("equivdp3").cond_dim  # the paper's: same architecture
    assert tiny("proprio").cond_dim == 128
    if "pointnet_aug" in encoders.available():
        assert tiny("pointnet_aug").encoder.group == 2  # T_obs clouds share a rotation


def test_policy_api_queues_and_determinism():
    rng = np.random.default_rng(0)
    planner = tiny()
    history = [obs(rng), obs(rng)]
    a = planner.predict_action_chunk(history, generator=torch.Generator().manual_seed(3))
    b = planner.predict_action_chunk(history, generator=torch.Generator().manual_seed(3))
    c = planner.predict_action_chunk(history, generator=torch.Generator().manual_seed(4))
    np.testing.assert_array_equal(a, b)
    assert not np.allclose(a, c)
    assert planner.n_obs_steps == 2 and planner.n_action_steps == 8

    planner.reset(seed=7)
    stream = [obs(rng) for _ in range(9)]
    actions = [planner.select_action(o) for o in stream]
    assert all(x.shape == (4,) for x in actions)
    planner.reset(seed=7)  # the same seed replays the same plans
    first = planner.predict_action_chunk([stream[0], stream[0]])
    second = planner.predict_action_chunk(stream[7:9])
    np.testing.assert_allclose(np.stack(actions[:8]), first, atol=1e-6)
    np.testing.assert_allclose(actions[8], second[0], atol=1e-6)


@pytest.mark.fault("planner", "bad observation", "named error")
def test_bad_observations_raise_named_errors():
    rng = np.random.default_rng(0)
    planner = tiny()
    bad = obs(rng)
    bad["point_cloud"][3, 1] = np.nan
    with pytest.raises(encoders.InvalidPointCloud, match="non-finite"):
        planner.predict_action_chunk([obs(rng), bad])
    with pytest.raises(encoders.InvalidPointCloud):
        planner.predict_action_chunk([{**obs(rng), "point_cloud": np.zeros((32, 6))}] * 2)
    with pytest.raises(InvalidObservation, match="state has shape"):
        planner.predict_action_chunk([{**obs(rng), "state": np.zeros(7)}] * 2)
    with pytest.raises(InvalidObservation, match="NaN"):
        planner.predict_action_chunk([{**obs(rng), "state": np.full(5, np.nan)}] * 2)
    with pytest.raises(InvalidObservation, match="last 2 observations"):
        planner.predict_action_chunk([obs(rng)])


@pytest.mark.fault("policy", "mismatched checkpoint", "named error")
def test_save_load_round_trip_and_mismatches(tmp_path):
    rng = np.random.default_rng(0)
    planner = tiny()
    planner.fit_normalizers(torch.randn(50, 4) * 3, torch.randn(50, 5))
    planner.save_pretrained(tmp_path / "p")
    loaded = DP3Planner.from_pretrained(tmp_path / "p", expect={"encoder": "pointnet"})
    for k, v in planner.state_dict().items():
        torch.testing.assert_close(loaded.state_dict()[k], v, rtol=0, atol=0)
    history = [obs(rng), obs(rng)]
    g = torch.Generator
    np.testing.assert_array_equal(
        planner.predict_action_chunk(history, generator=g().manual_seed(1)),
        loaded.predict_action_chunk(history, generator=g().manual_seed(1)),
    )
    fast = DP3Planner.from_pretrained(tmp_path / "p", precision="bf16")
    assert fast.precision == "bf16"
    with pytest.raises(CheckpointMismatch, match="encoder='pointnet', expected 'equivdp3'"):
        DP3Planner.from_pretrained(tmp_path / "p", expect={"encoder": "equivdp3"})
    # a config that builds other shapes than the tensors hold
    meta = json.loads((tmp_path / "p" / "config.json").read_text())
    meta["planner"]["down_dims"] = [16, 32, 128]
    (tmp_path / "p" / "config.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointMismatch, match="shape mismatches"):
        DP3Planner.from_pretrained(tmp_path / "p")
    meta["planner"]["down_dims"] = [16, 32, 64]
    meta["planner"]["encoder"] = "proprio"
    meta.pop("encoder_class")
    (tmp_path / "p" / "config.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointMismatch, match="unexpected tensors.*encoder"):
        DP3Planner.from_pretrained(tmp_path / "p")
    meta["planner"]["from_the_future"] = 1
    (tmp_path / "p" / "config.json").write_text(json.dumps(meta))
    with pytest.raises(CheckpointMismatch, match="from_the_future"):
        DP3Planner.from_pretrained(tmp_path / "p")
    with pytest.raises(CheckpointMismatch, match="missing"):
        DP3Planner.from_pretrained(tmp_path / "nothing")


def test_normalizer_maps_range_and_survives_constant_dims():
    x = torch.tensor([[0.0, 5.0, 2.0], [10.0, 5.0, 4.0], [5.0, 5.0, 3.0]])
    norm = MinMaxNormalizer(3).fit(x)
    y = norm.normalize(x)
    assert torch.isfinite(y).all()
    torch.testing.assert_close(y[:, 0], torch.tensor([-1.0, 1.0, 0.0]))
    torch.testing.assert_close(y[:, 1], torch.zeros(3))
    torch.testing.assert_close(norm.unnormalize(y), x)


def test_normalizer_bounds_the_gain_of_nearly_constant_dims():
    # Task 2's torso pose spans ~2e-6 in the data: plain min-max turned a 0.1 mm deviation
    # into an input of ~100; the minimum span keeps it at the scale of the physical change
    x = torch.tensor([[0.0, 0.300000], [1.0, 0.300002]])
    norm = MinMaxNormalizer(2, min_span=0.02, clip=2.0).fit(x)
    moved = norm.normalize(torch.tensor([[0.5, 0.300101]]))
    assert abs(float(moved[0, 1])) < 0.02
    assert float(norm.normalize(torch.tensor([[0.5, 1.0]]))[0, 1]) == 2.0  # clamped
    torch.testing.assert_close(norm.normalize(x)[:, 0], torch.tensor([-1.0, 1.0]))


def test_planner_pins_constant_commands(tmp_path):
    """Command entries the training data never varies come out at their training value
    exactly, whatever the network predicts; the mask travels with the saved model."""
    cfg = preset("cpu", encoder="proprio", state_dim=5, action_dim=4, horizon=8, n_action_steps=4)
    planner = DP3Planner(cfg, seed=0)
    action = torch.randn(50, 4)
    action[:, 2] = 0.793
    planner.fit_normalizers(action, torch.randn(50, 5))
    planner.save_pretrained(tmp_path / "p")
    loaded = DP3Planner.from_pretrained(tmp_path / "p")
    obs = {"point_cloud": np.zeros((16, 3), np.float32), "state": np.zeros(5, np.float32)}
    chunk = loaded.predict_action_chunk([obs, obs])
    assert loaded.action_normalizer.constant.tolist() == [False, False, True, False]
    assert np.all(chunk[:, 2] == np.float32(0.793))
    assert np.ptp(chunk[:, 0]) > 0  # the others are predicted


def test_planner_snaps_entries_inside_the_deadband_to_zero(tmp_path):
    """Predicted entries within their deadband of zero come out as exactly zero (a standing
    base instead of stepping in place); the thresholds travel with the saved model."""
    cfg = preset("cpu", encoder="proprio", state_dim=5, action_dim=4, horizon=8, n_action_steps=4)
    obs = {"point_cloud": np.zeros((16, 3), np.float32), "state": np.zeros(5, np.float32)}
    chunks = {}
    for band in ((), (0.0, 10.0, 0.0, 0.0)):
        torch.manual_seed(0)  # the same weights and normalisers, only the deadband differs
        planner = DP3Planner(cfg.replace(action_deadband=band), seed=0)
        planner.fit_normalizers(torch.randn(50, 4), torch.randn(50, 5))
        planner.save_pretrained(tmp_path / str(len(band)))
        loaded = DP3Planner.from_pretrained(tmp_path / str(len(band)))
        assert loaded.config.action_deadband == band
        chunks[len(band)] = loaded.predict_action_chunk([obs, obs])
    assert np.all(chunks[0][:, 1] != 0) and np.all(chunks[4][:, 1] == 0)
    np.testing.assert_array_equal(chunks[4][:, [0, 2, 3]], chunks[0][:, [0, 2, 3]])
    with pytest.raises(PolicyConfigError, match="action_deadband"):
        cfg.replace(action_deadband=(0.1,))


def test_the_deadband_stands_only_when_every_banded_entry_is_inside():
    """A small heading correction while walking is kept: the banded entries go to zero
    together, at the steps where all of them are inside their thresholds."""
    x = torch.tensor([[0.02, 0.01, 0.5], [0.02, 0.04, 0.5], [0.0, 0.0, 0.0]])
    band = torch.tensor([0.03, 0.03, 0.0])
    out = apply_deadband(x, band)
    torch.testing.assert_close(out, torch.tensor([[0.0, 0.0, 0.5], [0.02, 0.04, 0.5], [0.0] * 3]))


def test_gemm_conv_matches_conv1d():
    torch.manual_seed(0)
    for conv in (torch.nn.Conv1d(16, 24, 5, padding=2), torch.nn.Conv1d(16, 16, 3, 2, 1)):
        x = torch.randn(3, 16, 8)
        torch.testing.assert_close(
            GemmConv1d(conv, torch.float32)(x), conv(x), rtol=1e-5, atol=1e-5
        )
    # the whole U-Net: same parameters, both convolution paths, forward and gradients
    args = (4, 20, (16, 32, 64), 5, 8, 16)
    ref = ConditionalUnet1D(*args, conv_impl="torch")
    gemm = ConditionalUnet1D(*args, conv_impl="gemm")
    gemm.load_state_dict(ref.state_dict())
    x, c, k = torch.randn(2, 16, 4), torch.randn(2, 20), torch.tensor([3, 50])
    out_ref, out_gemm = ref(x, k, c), gemm(x, k, c)
    torch.testing.assert_close(out_gemm, out_ref, rtol=1e-5, atol=1e-5)
    frozen = inference_copy(ref, torch.float32)  # also ConvTranspose1d as a GEMM
    assert not any(type(m) is torch.nn.ConvTranspose1d for m in frozen.modules())
    torch.testing.assert_close(frozen(x, k, c), out_ref, rtol=1e-5, atol=1e-5)
    # gradients in float64, where both paths' sums agree to round-off on any CPU (in float32
    # they differ by ~4e-6 of the largest entry, more than an elementwise tolerance allows
    # on CPUs whose GEMM kernels sum in another order: measured on an AVX2-only AMD EPYC)
    ref, gemm = ref.double(), gemm.double()
    ref(x.double(), k, c.double()).square().sum().backward()
    gemm(x.double(), k, c.double()).square().sum().backward()
    for (name, a), b in zip(ref.named_parameters(), gemm.parameters(), strict=True):
        torch.testing.assert_close(b.grad, a.grad, rtol=1e-9, atol=1e-9, msg=name)


def plan_on(planner: DP3Planner, precision: str):
    """A chunk from fixed noise and history on fp32, then on ``precision``; and the call."""
    history = [obs(np.random.default_rng(1)), obs(np.random.default_rng(2))]

    def plan():
        return planner.predict_action_chunk(history, generator=torch.Generator().manual_seed(5))

    ref = plan()
    assert planner.set_inference(precision) == precision
    return ref, plan(), plan


def test_fast_path_matches_fp32_within_tolerance():
    torch.manual_seed(0)
    planner = tiny()
    ref, fast, plan = plan_on(planner, "bf16")
    assert np.abs(fast - ref).max() < 0.05  # normalised actions span [-1, 1]
    net = inference_copy(planner.unet)
    assert all(p.dtype == torch.bfloat16 for p in net.parameters())
    assert planner.set_inference("auto") == "fp32"  # small U-Nets are overhead-bound
    np.testing.assert_array_equal(plan(), ref)


def test_config_validation_names_the_field():
    with pytest.raises(PolicyConfigError, match="horizon"):
        preset("cpu", horizon=6)
    with pytest.raises(PolicyConfigError, match="cloud_normalisation"):
        preset("cpu", cloud_normalisation="per_axis")
    with pytest.raises(PolicyConfigError, match="unknown preset"):
        preset("gpu")
    with pytest.raises(PolicyConfigError, match="n_groups"):
        preset("cpu", down_dims=(12, 24, 48))


needs_int8 = pytest.mark.skipif(not int8_available(), reason="torch lacks the FBGEMM engine")


@needs_int8
def test_int8_path_quantises_the_large_convolutions_and_stays_close():
    # this CPU's rule: 7-bit inputs without VNNI, and then fewer layers in int8
    share = fast.INT8_MIN_SHARE["7-bit inputs" if fast.int8_reduced_range() else "8-bit inputs"]
    torch.manual_seed(0)
    unet = ConditionalUnet1D(4, 20, (16, 32, 64), 5, 8, 16).eval()
    net = inference_copy(unet, torch.int8)
    quantised = [m for m in net.modules() if isinstance(m, Int8Matmul)]
    assert all(m.reduce_range == fast.int8_reduced_range() for m in quantised)
    convs = [m for m in unet.modules() if isinstance(m, torch.nn.Conv1d | torch.nn.ConvTranspose1d)]
    largest = max(m.weight.numel() for m in convs)
    assert len(quantised) == sum(m.weight.numel() >= share * largest for m in convs) > 0
    assert weight_bytes(net) < 0.6 * weight_bytes(unet)  # int8 holds most of the weights
    x, c, k = torch.randn(2, 16, 4), torch.randn(2, 20), torch.tensor([3, 50])
    with torch.no_grad():
        ref, out = unet(x, k, c), net(x, k, c)
    assert out.dtype == torch.float32
    err = (out - ref).abs().max() / ref.abs().max()
    assert 0 < err < 0.03, err  # int8 rounding is there, and small
    # a planner plans on it from the same noise, close to fp32
    ref_chunk, chunk, _ = plan_on(tiny(), "int8")
    assert 0 < np.abs(chunk - ref_chunk).max() < 0.05


def test_explicit_precisions_are_checked():
    from equivdp3.policy.planner import resolve_precision

    unet = ConditionalUnet1D(4, 20, (16, 32, 64), 5, 8, 16)
    inputs = (torch.randn(1, 16, 4), torch.tensor(0), torch.randn(1, 20))
    with pytest.raises(PolicyConfigError, match="int8 is a CPU path"):
        resolve_precision("int8", unet, "cuda", inputs)
    with pytest.raises(PolicyConfigError, match="precision must be one of"):
        resolve_precision("fp16", unet, "cpu", inputs)
    assert resolve_precision("bf16", unet, "cpu", inputs) == "bf16"  # asked for: honoured


def test_auto_times_the_candidates_once_per_machine_and_never_picks_slower(monkeypatch, tmp_path):
    """``auto`` on a CPU: the fastest candidate by timing, only when clearly faster than
    fp32, cached per machine; capabilities and timings faked both ways."""
    from equivdp3 import machine
    from equivdp3.policy import planner as planner_module

    monkeypatch.setenv("EQUIVDP3_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(planner_module, "AUTO_MIN_PARAMS", 0)
    planner = tiny("proprio")
    timings = []

    def fake_times(seconds):
        def time_paths(unet, candidates, inputs):
            timings.append(list(candidates))
            return {p: seconds[p] for p in candidates}

        return time_paths

    def never(*args):
        raise AssertionError("timed although the answer was known")

    # no bf16 units and no int8 engine: fp32 without timing anything
    monkeypatch.setattr(machine, "has_cpu_flag", lambda flag: False)
    monkeypatch.setattr(planner_module, "int8_available", lambda: False)
    monkeypatch.setattr(planner_module, "time_paths", never)
    assert planner.set_inference("auto") == "fp32"
    # AVX512-BF16 without AMX: bf16 is timed, and taken only where it pays
    monkeypatch.setattr(machine, "has_cpu_flag", lambda flag: flag == "avx512_bf16")
    monkeypatch.setattr(planner_module, "time_paths", fake_times({"fp32": 1.0, "bf16": 1.3}))
    assert planner.set_inference("auto") == "fp32"  # emulated-speed bf16: never slower
    assert timings == [["fp32", "bf16"]]
    # int8 too, and faster: taken, written to the cache, read back without timing
    monkeypatch.setattr(planner_module, "int8_available", lambda: True)
    seconds = {"fp32": 1.0, "bf16": 0.5, "int8": 0.3}
    monkeypatch.setattr(planner_module, "time_paths", fake_times(seconds))
    assert planner.set_inference("auto") == "int8"
    assert timings[-1] == ["fp32", "bf16", "int8"]
    cache = json.loads((tmp_path / "inference_paths.json").read_text())
    assert [v["choice"] for v in cache.values()] == ["fp32", "int8"]
    monkeypatch.setattr(planner_module, "time_paths", never)
    assert planner.set_inference("auto") == "int8"
    # a damaged cache is measured again; a gain inside the margin is not taken
    (tmp_path / "inference_paths.json").write_text("{not json")
    seconds = {"fp32": 1.0, "bf16": 0.97, "int8": 0.95}
    monkeypatch.setattr(planner_module, "time_paths", fake_times(seconds))
    assert planner.set_inference("auto") == "fp32"
    # AMX tiles (another machine, so another cache): bf16 is timed against the others too
    monkeypatch.setenv("EQUIVDP3_CACHE_DIR", str(tmp_path / "amx"))
    monkeypatch.setattr(machine, "has_cpu_flag", lambda flag: flag == "amx_bf16")
    seconds = {"fp32": 1.0, "bf16": 0.4, "int8": 0.5}
    monkeypatch.setattr(planner_module, "time_paths", fake_times(seconds))
    assert planner.set_inference("auto") == "bf16"


def test_auto_measures_for_real(monkeypatch, tmp_path):
    """The real timing on this machine: one of this CPU's candidates, the same on a rerun."""
    from equivdp3.policy import planner as planner_module

    monkeypatch.setenv("EQUIVDP3_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(planner_module, "AUTO_MIN_PARAMS", 0)
    planner = tiny("proprio")
    choice = planner.set_inference("auto")
    assert choice in planner_module.cpu_candidates()
    (entry,) = json.loads((tmp_path / "inference_paths.json").read_text()).values()
    assert set(entry["seconds"]) == set(planner_module.cpu_candidates())
    assert all(v > 0 for v in entry["seconds"].values())
    assert planner.set_inference("auto") == choice


def test_a_pelvis_frame_planner_samples_world_goals_from_its_relative_ones():
    """The same weights and noise: the pelvis-frame planner's chunk is the world-frame
    planner's with its goal entries read as relative to the current pelvis."""
    from equivdp3.policy.goal_frame import goal_to_world
    from equivdp3.spec import COMMAND_DIM, STATE_DIM, Command, State

    rng = np.random.default_rng(0)
    history = []
    for _ in range(2):
        state = rng.normal(size=STATE_DIM).astype(np.float32)
        state[State.BASE_QUAT] = [np.cos(0.4), 0.0, 0.0, np.sin(0.4)]  # pelvis facing 0.8 rad
        history.append({"point_cloud": rng.normal(size=(16, 3)).astype(np.float32), "state": state})
    chunks = {}
    for frame in ("world", "pelvis"):
        cfg = preset("cpu", encoder="proprio", horizon=8, n_action_steps=4, goal_frame=frame)
        torch.manual_seed(0)
        planner = DP3Planner(cfg, seed=0)
        planner.fit_normalizers(torch.randn(50, COMMAND_DIM), torch.randn(50, STATE_DIM))
        chunks[frame] = torch.as_tensor(planner.predict_action_chunk(history))
    states = torch.as_tensor(np.stack([h["state"] for h in history]))[None]
    expected = goal_to_world(chunks["world"][None], states)[0]
    torch.testing.assert_close(chunks["pelvis"], expected, atol=1e-5, rtol=0)
    goal = Command.BASE_GOAL
    assert not torch.allclose(chunks["pelvis"][:, goal], chunks["world"][:, goal])


def _shelf_scenes(rng, n):
    """n clouds of 64 points in the pelvis frame: a fixed shelf slab and a box whose place
    along y varies, the robot at the world origin facing +x; the demo's stance goal is the
    box's place on the floor (a point the cloud shows: from a centred cloud alone no
    equivariant point can know which side the robot stands on)."""
    from equivdp3.spec import COMMAND_DIM, STATE_DIM, Command, State

    box_y = rng.uniform(-0.4, 0.4, n)
    shelf = rng.uniform([0.8, -0.6, 0.0], [1.0, 0.6, 0.05], size=(n, 48, 3))
    box = np.array([0.9, 0.0, 0.2]) + rng.normal(0.0, 0.03, size=(n, 16, 3))
    box[..., 1] += box_y[:, None]
    clouds = np.concatenate([shelf, box], axis=1)
    state = np.zeros((n, 2, STATE_DIM))
    state[..., State.BASE_QUAT] = [1.0, 0.0, 0.0, 0.0]
    action = np.zeros((n, 8, COMMAND_DIM))
    action[..., Command.BASE_GOAL.start] = 0.9
    action[..., Command.BASE_GOAL.start + 1] = box_y[:, None]
    batch = {
        "point_cloud": np.repeat(clouds[:, None], 2, axis=1),
        "state": state,
        "action": action,
    }
    return {k: torch.as_tensor(v, dtype=torch.float32) for k, v in batch.items()}, box_y


def _bin_scenes(rng, n):
    """n clouds of 160 points in the pelvis frame: a table slab and the walls of a round bin
    whose place on it varies; the place goal is the bin's centre (x, y), every step."""
    table = rng.uniform([0.1, -0.4, 0.0], [0.8, 0.4, 0.02], size=(n, 128, 3))
    centre = rng.uniform([0.25, -0.25], [0.65, 0.25], size=(n, 2))
    angle = rng.uniform(0.0, 2 * np.pi, size=(n, 32))
    walls = np.stack([0.1 * np.cos(angle), 0.1 * np.sin(angle), rng.uniform(0.1, 0.2, (n, 32))], -1)
    walls[..., :2] += centre[:, None]
    clouds = np.concatenate([table, walls], axis=1)
    batch = {
        "point_cloud": np.repeat(clouds[:, None], 2, axis=1),
        "place_goal": np.repeat(centre[:, None], 8, axis=1),
    }
    return {k: torch.as_tensor(v, dtype=torch.float32) for k, v in batch.items()}, centre


def test_the_keypoint_goal_loss_on_a_standing_task_teaches_the_keypoint_the_bin():
    """With a batch's ``place_goal`` the loss is the first keypoint's squared planar
    distance to it, whatever the commands say, and optimising it alone moves an attention
    keypoint onto the bin as the bin moves."""
    torch.manual_seed(0)
    small = dict(down_dims=(16, 32, 64), step_embed_dim=16, horizon=8, n_action_steps=4)
    planner = DP3Planner(
        preset("cpu", encoder="equivdp3_attention", keypoint_goal_weight=1.0, **small), seed=0
    )
    rng = np.random.default_rng(0)
    batch, _ = _bin_scenes(rng, 4)
    batch["place_goal"][:, 1] = torch.tensor([0.4, 0.1])  # the current step's goal counts
    keypoint = planner.encoder.keypoints(batch["point_cloud"][:, -1])[:, 0, :2]
    expected = ((keypoint - torch.tensor([0.4, 0.1])) ** 2).mean()
    torch.testing.assert_close(planner.keypoint_goal_loss(batch), expected, atol=1e-6, rtol=1e-5)

    opt = torch.optim.Adam(planner.encoder.parameters(), lr=1e-2)
    test, centre = _bin_scenes(np.random.default_rng(1), 64)

    def held_out():  # the loss, and the least slope of keypoint on bin centre over x and y
        with torch.no_grad():
            planner.encoder.eval()
            keypoint = planner.encoder.keypoints(test["point_cloud"][:, -1])[:, 0, :2].numpy()
            loss = float(planner.keypoint_goal_loss(test))
            planner.encoder.train()
        return loss, min(np.polyfit(centre[:, j], keypoint[:, j], 1)[0] for j in range(2))

    first, first_slope = held_out()  # the cloud's mean follows the bin a little
    for _ in range(300):
        loss = planner.keypoint_goal_loss(_bin_scenes(rng, 16)[0])
        opt.zero_grad()
        loss.backward()
        opt.step()
    last, slope = held_out()
    print("KP", first, last, first_slope, slope)
    # Adam at this rate amplifies float round-off into different paths (the winners and the
    # every-point graph, equal to 1e-6, end at 0.23-0.53 of the first loss and slopes of
    # 0.40-0.62 over rates 3e-3 to 1e-2): the bounds leave room for that spread
    assert last < 0.6 * first and first_slope < 0.25 and slope > 0.35


def _sample_flagged_window(planner, monkeypatch, flagged_from: int):
    """``planner.sample`` of random clouds and states, with its DDIM chain and normaliser
    replaced so it returns a known planned window (B = 2, H = 8, the flag entry 1 from step
    ``flagged_from`` on): (sampled, window, points, state)."""
    c = planner.config
    points, state = torch.randn(2, 2, 32, 3), torch.randn(2, 2, c.state_dim)
    window = torch.rand(2, 8, c.planned_dim) * 2 - 1
    window[..., -1] = (torch.arange(8) >= flagged_from).float()
    monkeypatch.setattr(planner, "denoise", lambda cond, noise, held=None: window.clone())
    monkeypatch.setattr(planner.action_normalizer, "unnormalize", lambda x: x)
    return planner.sample(points, state, return_window=True), window, points, state


def test_the_place_frame_plans_the_carry_relative_to_the_first_keypoint(monkeypatch):
    """``wrist_frame="place"``: settings that cannot work are refused; the planned window
    has the flag entry; training needs the batch's place flags and goals; and sampling adds
    the first keypoint of the current cloud to the flagged steps' wrist x, y only."""
    from equivdp3.policy.goal_frame import WRIST_XY
    from equivdp3.spec import COMMAND_DIM

    with pytest.raises(PolicyConfigError, match="wrist_frame"):
        preset("cpu", wrist_frame="bin")
    with pytest.raises(PolicyConfigError, match="keypoint_goal_weight"):
        preset("cpu", wrist_frame="place")
    with pytest.raises(PolicyConfigError, match="choose one"):
        preset("cpu", wrist_frame="place", keypoint_goal_weight=1.0, goal_frame="subtask")
    torch.manual_seed(0)
    small = dict(TINY, action_dim=COMMAND_DIM, horizon=8, n_action_steps=4)
    cfg = preset(
        "cpu", encoder="equivdp3_attention", keypoint_goal_weight=1.0, wrist_frame="place", **small
    )
    assert cfg.planned_dim == COMMAND_DIM + 1
    planner = DP3Planner(cfg, seed=0)
    batch = {"state": torch.randn(2, 2, 5), "action": torch.randn(2, 8, COMMAND_DIM)}
    with pytest.raises(PolicyConfigError, match="place_frame"):
        planner.planner_actions(batch)
    sampled, window, points, _ = _sample_flagged_window(planner, monkeypatch, 4)  # the carry
    keypoint = planner.encoder.keypoints(points[:, -1])[:, 0, :2]
    assert sampled.shape == (2, 8, COMMAND_DIM)
    torch.testing.assert_close(sampled[:, :4], window[:, :4, :-1])
    torch.testing.assert_close(
        sampled[:, 4:, WRIST_XY], window[:, 4:, WRIST_XY] + keypoint.repeat(1, 2)[:, None]
    )
    others = [i for i in range(COMMAND_DIM) if i not in WRIST_XY]
    torch.testing.assert_close(sampled[:, 4:, others], window[:, 4:, others])


def test_the_keypoint_frame_plans_the_walk_relative_to_the_first_keypoint(monkeypatch):
    """``goal_frame="keypoint"``: settings that cannot work are refused; training needs the
    batch's world flags and grasp points; and sampling reads an unflagged step's goal x, y
    as seen from the first keypoint of the current cloud and its yaw as in the world, a
    flagged one as in the world."""
    from equivdp3.policy.goal_frame import GOAL_XY, GOAL_YAW, goal_to_world
    from equivdp3.spec import COMMAND_DIM, STATE_DIM

    grasp = dict(keypoint_goal_weight=1.0, keypoint_target="grasp")
    with pytest.raises(PolicyConfigError, match="keypoint_target='grasp'"):
        preset("cpu", goal_frame="keypoint", keypoint_goal_weight=1.0)
    with pytest.raises(PolicyConfigError, match="choose one"):
        preset("cpu", goal_frame="keypoint", wrist_frame="place", keypoint_goal_weight=1.0)
    torch.manual_seed(0)
    small = dict(TINY, action_dim=COMMAND_DIM, state_dim=STATE_DIM, horizon=8, n_action_steps=4)
    cfg = preset("cpu", encoder="equivdp3_attention", goal_frame="keypoint", **grasp, **small)
    assert cfg.planned_dim == COMMAND_DIM + 1
    planner = DP3Planner(cfg, seed=0)
    batch = {"state": torch.randn(2, 2, STATE_DIM), "action": torch.randn(2, 8, COMMAND_DIM)}
    batch["world_goal"] = torch.zeros(2, 8)
    with pytest.raises(PolicyConfigError, match="grasp_point"):
        planner.planner_actions(batch)
    sampled, window, points, state = _sample_flagged_window(planner, monkeypatch, 5)
    keypoint = planner.encoder.keypoints(points[:, -1])[:, 0, :2]
    shifted = window[..., :-1].clone()
    shifted[..., GOAL_XY] += keypoint[:, None]
    want = goal_to_world(shifted, state)
    want[..., GOAL_YAW] = window[..., GOAL_YAW]
    torch.testing.assert_close(sampled[:, :5], want[:, :5])
    torch.testing.assert_close(sampled[:, 5:], window[:, 5:, :-1])


def test_the_keypoint_world_frame_samples_the_walk_from_the_first_keypoint(monkeypatch):
    """``goal_frame="keypoint_world"``: it needs the grasp target too, plans three more
    entries, and sampling reads an unflagged step's goal x, y as the first keypoint plus its
    relative entries seen from the pelvis (yaw and the flagged steps from the world entries)."""
    from equivdp3.policy.goal_frame import GOAL_XY, GOAL_YAW, goal_to_world
    from equivdp3.spec import COMMAND_DIM, STATE_DIM

    with pytest.raises(PolicyConfigError, match="keypoint_target='grasp'"):
        preset("cpu", goal_frame="keypoint_world", keypoint_goal_weight=1.0)
    torch.manual_seed(0)
    small = dict(TINY, action_dim=COMMAND_DIM, state_dim=STATE_DIM, horizon=8, n_action_steps=4)
    grasp = dict(keypoint_goal_weight=1.0, keypoint_target="grasp")
    cfg = preset("cpu", encoder="equivdp3_attention", goal_frame="keypoint_world", **grasp, **small)
    assert cfg.planned_dim == COMMAND_DIM + 3 and cfg.flags_world_goal
    planner = DP3Planner(cfg, seed=0)
    sampled, window, points, state = _sample_flagged_window(planner, monkeypatch, 5)
    keypoint = planner.encoder.keypoints(points[:, -1])[:, 0, :2]
    walk = window[..., :COMMAND_DIM].clone()
    walk[..., GOAL_XY] = window[..., COMMAND_DIM : COMMAND_DIM + 2] + keypoint[:, None]
    want = goal_to_world(walk, state)
    want[..., GOAL_YAW] = window[..., GOAL_YAW]
    torch.testing.assert_close(sampled[:, :5], want[:, :5])
    torch.testing.assert_close(sampled[:, 5:], window[:, 5:, :COMMAND_DIM])


def test_shares_of_disjoint_rows_add_up_to_the_batch_loss_and_its_gradient():
    """``compute_loss(rows=...)`` (data-parallel training): the noise and steps are drawn for
    the whole batch, the masked keypoint term divides by the whole batch's count, so two
    halves' losses and gradients sum to the whole batch's; an empty share is zero and still
    draws (the generator stays in step)."""
    small = dict(down_dims=(16, 32, 64), step_embed_dim=16, horizon=8, n_action_steps=4)
    cfg = preset(
        "cpu", encoder="equivdp3_attention", keypoint_goal_weight=1.0, keypoint_target="grasp"
    )
    torch.manual_seed(0)
    planner = DP3Planner(cfg.replace(**small), seed=0)
    batch, _ = _shelf_scenes(np.random.default_rng(0), 6)
    batch["grasp_point"] = torch.randn(6, 8, 2)
    batch["before_lift"] = torch.tensor([1.0, 1.0, 0.0, 1.0, 0.0, 0.0])[:, None].repeat(1, 8)
    planner.fit_normalizers(batch["action"], batch["state"])

    def loss_and_grads(rows):
        planner.zero_grad()
        loss = planner.compute_loss(batch, torch.Generator().manual_seed(3), rows=rows)
        loss.backward()
        return loss.detach(), [p.grad.clone() for p in planner.parameters()]

    whole, whole_grads = loss_and_grads(None)
    first, first_grads = loss_and_grads(slice(0, 4))  # all three rows before the lift
    second, second_grads = loss_and_grads(slice(4, 6))
    torch.testing.assert_close(first + second, whole, rtol=1e-5, atol=0)
    for a, b, w in zip(first_grads, second_grads, whole_grads, strict=True):
        # float32 round-off of two partial sums against one, on the scale of the tensor's
        # largest entry (an entry near cancellation has a large relative error on any CPU)
        torch.testing.assert_close(a + b, w, rtol=1e-4, atol=1e-5 * float(w.abs().max()) + 1e-9)
    gen = torch.Generator().manual_seed(3)
    empty = planner.compute_loss(batch, gen, rows=slice(6, 6))
    assert float(empty) == 0.0 and not empty.requires_grad
    assert not torch.equal(gen.get_state(), torch.Generator().manual_seed(3).get_state())


def test_the_grasp_target_compares_the_keypoint_with_the_grasp_point_before_the_lift():
    """``keypoint_target="grasp"``: settings that cannot work are refused, a batch without
    grasp points is refused, and the loss is the first keypoint's squared planar distance
    to the current step's grasp point over the windows flagged before the lift only."""
    with pytest.raises(PolicyConfigError, match="keypoint_target"):
        preset("cpu", keypoint_target="box", keypoint_goal_weight=1.0)
    with pytest.raises(PolicyConfigError, match="keypoint_goal_weight > 0"):
        preset("cpu", keypoint_target="grasp")
    with pytest.raises(PolicyConfigError, match="keypoint_target='goal'"):
        preset("cpu", keypoint_target="grasp", keypoint_goal_weight=1.0, wrist_frame="place")
    torch.manual_seed(0)
    small = dict(down_dims=(16, 32, 64), step_embed_dim=16, horizon=8, n_action_steps=4)
    planner = DP3Planner(
        preset(
            "cpu",
            encoder="equivdp3_attention",
            keypoint_goal_weight=1.0,
            keypoint_target="grasp",
            **small,
        ),
        seed=0,
    )
    batch, _ = _shelf_scenes(np.random.default_rng(0), 4)
    with pytest.raises(PolicyConfigError, match="grasp_point"):
        planner.keypoint_goal_loss(batch)
    batch["grasp_point"] = torch.zeros(4, 8, 2)
    batch["grasp_point"][:, 1] = torch.tensor([0.7, -0.2])  # the current step's counts
    batch["before_lift"] = torch.ones(4, 8)
    batch["before_lift"][2:, 1] = 0.0  # these two hold the box already
    batch["grasp_point"][2:, 1] = 50.0
    keypoint = planner.encoder.keypoints(batch["point_cloud"][:, -1])[:, 0, :2]
    expected = ((keypoint[:2] - torch.tensor([0.7, -0.2])) ** 2).mean()
    torch.testing.assert_close(planner.keypoint_goal_loss(batch), expected, atol=1e-6, rtol=1e-5)


def test_the_keypoint_loss_reads_the_keypoints_of_the_conditioning_pass(monkeypatch):
    """``compute_loss`` with a keypoint loss runs the encoder once per cloud: the loss is
    the one of a second pass for the keypoints (the code before) and its gradients agree to
    round-off, with half the encoder passes."""
    torch.manual_seed(0)
    small = dict(down_dims=(16, 32, 64), step_embed_dim=16, horizon=8, n_action_steps=4)
    config = preset(
        "cpu", encoder="equivdp3_attention", keypoint_goal_weight=10.0, keypoint_target="grasp"
    )
    planner = DP3Planner(config.replace(**small), seed=0)
    batch, _ = _shelf_scenes(np.random.default_rng(0), 4)
    batch["grasp_point"] = torch.full((4, 8, 2), 0.5)
    batch["before_lift"] = torch.ones(4, 8)
    passes = []
    vn = planner.encoder._vn
    monkeypatch.setattr(planner.encoder, "_vn", lambda p: passes.append(len(p)) or vn(p))

    def loss_and_grads():
        planner.zero_grad()
        loss = planner.compute_loss(batch, torch.Generator().manual_seed(3))
        loss.backward()
        return loss.detach(), [p.grad.clone() for p in planner.encoder.parameters()]

    loss, grads = loss_and_grads()
    assert passes == [8]  # the batch's 4 x 2 clouds, once
    original = DP3Planner.keypoint_goal_loss
    monkeypatch.setattr(
        DP3Planner, "keypoint_goal_loss", lambda self, b, rows, keypoint: original(self, b, rows)
    )
    passes.clear()
    twice, twice_grads = loss_and_grads()
    assert passes == [8, 4]  # the current clouds again
    torch.testing.assert_close(loss, twice, rtol=1e-6, atol=0)
    for one, two in zip(grads, twice_grads, strict=True):
        torch.testing.assert_close(one, two, rtol=1e-4, atol=1e-7)


def test_the_keypoint_goal_loss_reads_the_goal_from_the_pelvis_and_teaches_the_keypoint():
    """The auxiliary loss compares the first keypoint with the current step's stance goal in
    the current pelvis frame, and optimising it alone moves that keypoint onto the goal as
    the box moves (docs/learning.md, "a keypoint told where to stand")."""
    from equivdp3.spec import Command, State

    with pytest.raises(PolicyConfigError, match="keypoint_goal_weight"):
        preset("cpu", keypoint_goal_weight=-1.0)
    with pytest.raises(PolicyConfigError, match="keypoints"):
        DP3Planner(preset("cpu", encoder="pointnet", keypoint_goal_weight=1.0, **TINY))
    torch.manual_seed(0)
    small = dict(down_dims=(16, 32, 64), step_embed_dim=16, horizon=8, n_action_steps=4)
    planner = DP3Planner(
        preset("cpu", encoder="equivdp3_keypoints", keypoint_goal_weight=1.0, **small), seed=0
    )
    rng = np.random.default_rng(0)
    batch, _ = _shelf_scenes(rng, 4)
    # known values: the pelvis at (1, 0) facing +y sees the world point (1, 1) 1 m ahead
    batch["state"][:, :, State.BASE_POS] = torch.tensor([1.0, 0.0, 0.8])
    batch["state"][:, :, State.BASE_QUAT] = torch.tensor(
        [np.cos(np.pi / 4), 0, 0, np.sin(np.pi / 4)]
    )
    batch["action"][:, :, Command.BASE_GOAL] = torch.tensor([1.0, 1.0, 0.0])
    keypoint = planner.encoder.keypoints(batch["point_cloud"][:, -1])[:, 0, :2]
    expected = ((keypoint - torch.tensor([1.0, 0.0])) ** 2).mean()
    torch.testing.assert_close(planner.keypoint_goal_loss(batch), expected, atol=1e-5, rtol=1e-5)
    # windows whose current step carries to the bin (world_goal flag 1) do not count
    flagged = dict(batch, world_goal=torch.zeros(4, 8))
    flagged["world_goal"][2:, 1] = 1.0
    flagged["action"] = batch["action"].clone()
    flagged["action"][2:, :, Command.BASE_GOAL] = 50.0
    expected = ((keypoint[:2] - torch.tensor([1.0, 0.0])) ** 2).mean()
    torch.testing.assert_close(planner.keypoint_goal_loss(flagged), expected, atol=1e-5, rtol=1e-5)

    opt = torch.optim.Adam(planner.encoder.parameters(), lr=3e-3)
    test, box_y = _shelf_scenes(np.random.default_rng(1), 64)

    def held_out():
        with torch.no_grad():
            planner.encoder.eval()
            keypoint = planner.encoder.keypoints(test["point_cloud"][:, -1])[:, 0].numpy()
            loss = float(planner.keypoint_goal_loss(test))
            planner.encoder.train()
        return loss, np.corrcoef(keypoint[:, 1], box_y)[0, 1]

    first, first_corr = held_out()
    for _ in range(100):
        loss = planner.keypoint_goal_loss(_shelf_scenes(rng, 16)[0])
        opt.zero_grad()
        loss.backward()
        opt.step()
    last, corr = held_out()
    assert last < 0.05 * first and corr > max(0.8, first_corr + 0.1)


def test_withheld_state_parts_do_not_reach_the_plan(tmp_path):
    from equivdp3.spec import STATE_DIM, State

    planner = tiny(state_dim=STATE_DIM, state_withheld=["base_pos"])
    planner.fit_normalizers(torch.randn(50, 4) * 3, torch.randn(50, STATE_DIM))
    planner.save_pretrained(tmp_path / "p")
    loaded = DP3Planner.from_pretrained(tmp_path / "p")
    assert loaded.config.state_withheld == ("base_pos",)
    rng = np.random.default_rng(0)
    history = [obs(rng, s=STATE_DIM), obs(rng, s=STATE_DIM)]
    moved = [dict(o, state=o["state"].copy()) for o in history]
    for o in moved:
        o["state"][State.BASE_POS] += (1.5, -2.0, 0.3)
    turned = [dict(o, state=o["state"].copy()) for o in history]
    turned[-1]["state"][State.BASE_QUAT] = (0.0, 0.0, 0.0, 1.0)

    def plan(h):
        return loaded.predict_action_chunk(h, generator=torch.Generator().manual_seed(3))

    np.testing.assert_array_equal(plan(history), plan(moved))
    assert np.abs(plan(history) - plan(turned)).max() > 1e-4
    with pytest.raises(PolicyConfigError, match="unknown part 'pelvis'.*base_pos"):
        preset("cpu", state_withheld=["pelvis"])
    with pytest.raises(PolicyConfigError, match="'base_quat' lies beyond state_dim = 5"):
        preset("cpu", state_dim=5, state_withheld=["base_quat"])


def test_the_position_is_withheld_only_while_the_goal_is_relative(monkeypatch):
    """``state_withheld_while="relative_goal"``: refused without a flagged goal frame or
    parts to withhold; a sample whose flag says world sees the withheld parts, the others
    do not, in the conditioning and in sampling (which plans withheld first and plans again,
    from the same noise, for the samples whose plan says world); training passes the
    window's current flag."""
    from equivdp3.spec import COMMAND_DIM, STATE_DIM, State

    hide = dict(state_withheld=["base_pos"], state_withheld_while="relative_goal")
    with pytest.raises(PolicyConfigError, match="flagged goal_frame"):
        preset("cpu", **hide)
    with pytest.raises(PolicyConfigError, match="needs state_withheld"):
        preset("cpu", goal_frame="subtask", state_withheld_while="relative_goal")
    with pytest.raises(PolicyConfigError, match="state_withheld_while must be one of"):
        preset("cpu", state_withheld_while="sometimes")
    torch.manual_seed(0)
    small = dict(TINY, action_dim=COMMAND_DIM, state_dim=STATE_DIM, horizon=8, n_action_steps=4)
    planner = DP3Planner(preset("cpu", goal_frame="subtask", **hide, **small), seed=0)
    planner.fit_normalizers(torch.rand(50, COMMAND_DIM + 1), torch.randn(50, STATE_DIM) * 2)
    points, state = torch.randn(2, 2, 32, 3), torch.randn(2, 2, STATE_DIM)
    moved = state.clone()
    moved[..., State.BASE_POS] += 0.5
    world = torch.tensor([0.0, 1.0])
    with torch.no_grad():
        before = planner._condition(points, state, located=False, world=world)[0]
        after = planner._condition(points, moved, located=False, world=world)[0]
    torch.testing.assert_close(before[0], after[0], rtol=0, atol=0)
    assert (before[1] - after[1]).abs().max() > 1e-4

    real = planner.denoise
    calls = []

    def flag_first_row_world(cond, noise, held=None):
        x = real(cond, noise, held)
        if not calls:  # the withheld pass: row 0 plans world, row 1 relative
            x[:, planner.config.action_start, -1] = torch.tensor([1.0, -1.0])
        calls.append((cond.clone(), noise.clone()))
        return x

    monkeypatch.setattr(planner, "denoise", flag_first_row_world)
    planner.sample(points, state, generator=torch.Generator().manual_seed(1))
    (withheld, noise), (full, again) = calls
    assert full.shape[0] == 1
    torch.testing.assert_close(again, noise[:1], rtol=0, atol=0)
    with torch.no_grad():
        want = planner._condition(points, state, located=False, world=torch.ones(2))[0]
        torch.testing.assert_close(full[0], want[0])
        torch.testing.assert_close(withheld, planner.condition(points, state))

    seen = {}
    real_condition = planner._condition

    def record(*args, world=None, **kwargs):
        seen["world"] = world
        return real_condition(*args, world=world, **kwargs)

    monkeypatch.setattr(planner, "_condition", record)
    batch = {
        "point_cloud": points,
        "state": state,
        "action": torch.rand(2, 8, COMMAND_DIM),
        "world_goal": torch.tensor([[0.0] * 8, [0.0] + [1.0] * 7]),
    }
    planner.compute_loss(batch, generator=torch.Generator().manual_seed(0))
    torch.testing.assert_close(seen["world"], batch["world_goal"][:, 1])


def test_the_world_latch_plans_the_rest_of_the_episode_in_the_world(monkeypatch):
    """``world_latch``: refused without a flagged goal frame or with epsilon prediction; a
    held sample's planned flag is 1 and the others are the unheld chain's, bit for bit; in
    closed loop, once the plan that ran flags world, the next chunk plans once, with the
    full state and the flag held, until ``reset`` starts a new episode."""
    from equivdp3.spec import COMMAND_DIM, STATE_DIM

    with pytest.raises(PolicyConfigError, match="flagged goal_frame"):
        preset("cpu", world_latch=True)
    with pytest.raises(PolicyConfigError, match="prediction_type='sample'"):
        preset("cpu", goal_frame="subtask", world_latch=True, prediction_type="epsilon")
    torch.manual_seed(0)
    small = dict(TINY, action_dim=COMMAND_DIM, state_dim=STATE_DIM, horizon=8, n_action_steps=4)
    hide = dict(state_withheld=["base_pos"], state_withheld_while="relative_goal")
    planner = DP3Planner(preset("cpu", goal_frame="subtask", world_latch=True, **hide, **small))
    action = torch.rand(50, COMMAND_DIM + 1)
    action[:, -1] = action[:, -1].round()  # the flag: 0 or 1
    planner.fit_normalizers(action, torch.randn(50, STATE_DIM) * 2)
    c = planner.config

    cond = planner.condition(torch.randn(2, 2, 32, 3), torch.randn(2, 2, STATE_DIM))
    noise = torch.randn(2, c.horizon, c.planned_dim, generator=torch.Generator().manual_seed(3))
    free = planner.action_normalizer.unnormalize(planner.denoise(cond, noise))
    held = planner.action_normalizer.unnormalize(
        planner.denoise(cond, noise, held=torch.tensor([True, False]))
    )
    torch.testing.assert_close(held[0, :, -1], torch.ones(c.horizon))
    assert (held[0] - free[0]).abs().max() > 1e-4  # the rest is planned given the flag
    torch.testing.assert_close(held[1], free[1], rtol=0, atol=0)

    real = planner.denoise
    calls = []
    say_world = [True]

    def record(cond, noise, held=None):
        x = real(cond, noise, held)
        if say_world[0]:
            x[:, c.action_start, -1] = 1.0  # normalised: the flag's top, world
        calls.append((cond.clone(), None if held is None else held.clone()))
        return x

    monkeypatch.setattr(planner, "denoise", record)
    history = [obs(np.random.default_rng(0), s=STATE_DIM)] * 2
    points, state = planner._stack_history(history)
    full = planner._condition(points[None], state[None], located=False, world=torch.ones(1))[0]
    planner.reset(seed=0)
    planner.predict_action_chunk(history)  # withheld, flagged world, planned again with state
    assert [None if h is None else h.tolist() for _, h in calls] == [[False], None]
    say_world[0] = False
    calls.clear()
    planner.predict_action_chunk(history)  # latched: one pass, full state, the flag held
    assert len(calls) == 1 and calls[0][1].tolist() == [True]
    torch.testing.assert_close(calls[0][0], full)
    planner.predict_action_chunk(history)  # the held flag keeps the latch
    assert calls[-1][1].tolist() == [True]
    planner.reset()
    calls.clear()
    planner.predict_action_chunk(history)
    assert calls[0][1].tolist() == [False]
    say_world[0] = True
    calls.clear()
    planner.plan_window(points[None], state[None], world=torch.zeros(1))
    assert len(calls) == 1  # a caller that says who sees the state gets one pass


def test_a_closed_loop_chunk_is_the_sampled_one():
    """``predict_action_chunk`` reads the same window as ``sample`` from the same noise."""
    planner = tiny()
    history = [obs(np.random.default_rng(0))] * 2
    chunk = planner.predict_action_chunk(history, generator=torch.Generator().manual_seed(4))
    points, state = planner._stack_history(history)
    want = planner.sample(points[None], state[None], generator=torch.Generator().manual_seed(4))
    np.testing.assert_array_equal(chunk, want[0].numpy())
