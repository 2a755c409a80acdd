"""Datasets: DP3-layout zarr stores (write, read, validate), windows, splits and budgets."""

from equivdp3.data.exceptions import DatasetError, NotEnoughEpisodes
from equivdp3.data.store import DatasetWriter, ReplayDataset, validate

__all__ = ["DatasetError", "NotEnoughEpisodes", "DatasetWriter", "ReplayDataset", "validate"]
