import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))  # the synthetic dataset helper

from synthetic import make_shapes_dataset  # noqa: E402

from equivdp3.train import make_config, train  # noqa: E402

SHAPES_POINTS = 32


@pytest.fixture(autouse=True)
def _one_thread(one_thread):
    """Every training test runs on one torch thread (see tests/conftest.py)."""


@pytest.fixture(scope="session")
def shapes_runs(tmp_path_factory):
    """Blind and EquivDP3 planners trained on the shapes task (where the right chunk depends
    only on the shape in view), EquivDP3 again with the autograd graph on every point
    ("equivdp3_plain", the encoder's ``winners_backward=False``), under bf16 autocast
    ("equivdp3_bf16") and over two data-parallel processes ("equivdp3_two_processes"), and
    an unseen test store."""
    import torch

    threads = torch.get_num_threads()
    torch.set_num_threads(1)
    root = tmp_path_factory.mktemp("shapes")
    train_set = make_shapes_dataset(root / "train.zarr", n_episodes=24, n_points=SHAPES_POINTS)
    out = {
        "test": make_shapes_dataset(
            root / "test.zarr", n_episodes=16, n_points=SHAPES_POINTS, seed=1
        )
    }
    runs = {"blind": ("blind", {}, {}), "equivdp3": ("equivdp3", {}, {})}
    runs["equivdp3_plain"] = ("equivdp3", {"encoder_kwargs": {"winners_backward": False}}, {})
    runs["equivdp3_bf16"] = ("equivdp3", {}, {"precision": "bf16"})
    runs["equivdp3_two_processes"] = ("equivdp3", {}, {"processes": 2, "num_threads": 1})
    for name, (encoder, overrides, train_overrides) in runs.items():
        cfg = make_config(
            train_set,
            root / name,
            encoder=encoder,
            preset="cpu",
            epochs=12,
            batch_size=16,
            lr=1e-3,
            warmup_steps=10,
            policy_overrides={"down_dims": (32, 64, 128), "step_embed_dim": 32, **overrides},
            **train_overrides,
        )
        out[name] = train(cfg, progress=False)
    torch.set_num_threads(threads)
    return out
