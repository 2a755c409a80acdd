"""Datasets: DP3-layout zarr stores (write, read, validate), splits and budgets (no torch:
recording and generation import this; training windows live in ``train.windows``)."""

from equivdp3.data.exceptions import DatasetError, NotEnoughEpisodes
from equivdp3.data.splits import (
    Split,
    episode_values,
    make_split,
    strata_values,
    train_val_split,
)
from equivdp3.data.store import DatasetWriter, ReplayDataset, validate

__all__ = [
    "DatasetError",
    "NotEnoughEpisodes",
    "DatasetWriter",
    "ReplayDataset",
    "validate",
    "Split",
    "episode_values",
    "strata_values",
    "make_split",
    "train_val_split",
]
