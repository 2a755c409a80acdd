import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parents[1] / "train"))  # the synthetic dataset helper

from safetensors.torch import load_file  # noqa: E402
from synthetic import make_shapes_dataset  # noqa: E402
from training_setup import FIELDS, TINY  # noqa: E402

from equivdp3.train import make_config, train  # noqa: E402


@pytest.fixture(autouse=True)
def _one_thread(one_thread):
    """Every fault test trains on one torch thread (see tests/conftest.py)."""


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return make_shapes_dataset(tmp_path_factory.mktemp("d") / "shapes.zarr", n_episodes=10)


@pytest.fixture(scope="module")
def uninterrupted(dataset, tmp_path_factory):
    """The weights of the fault suite's training run without a fault."""
    out = tmp_path_factory.mktemp("full") / "run"
    train(make_config(dataset, out, policy_overrides=TINY, **FIELDS), progress=False)
    return load_file(str(out / "policy" / "model.safetensors"))
