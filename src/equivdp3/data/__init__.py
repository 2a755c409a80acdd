"""Datasets: DP3-layout zarr stores (write, read, validate), windows, splits and budgets."""

from equivdp3.data.exceptions import DatasetError, NotEnoughEpisodes
from equivdp3.data.splits import Split, make_split, train_val_split
from equivdp3.data.store import DatasetWriter, ReplayDataset, validate
from equivdp3.data.windows import WindowDataset, window_indices

__all__ = [
    "DatasetError",
    "NotEnoughEpisodes",
    "DatasetWriter",
    "ReplayDataset",
    "validate",
    "Split",
    "make_split",
    "train_val_split",
    "WindowDataset",
    "window_indices",
]
