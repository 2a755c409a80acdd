"""Damaged dataset stores: every torn, flipped or deleted chunk and every torn metadata file
ends in a named error that says which array (or file) and what to do, never in silently
different data."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from synthetic import ATTRS

from equivdp3.data import DatasetWriter, ReplayDataset, validate
from equivdp3.data.exceptions import DatasetCorrupt


@pytest.fixture(scope="module")
def store(tmp_path_factory) -> Path:
    """Three episodes (7, 3, 11 frames) in chunks of 4 frames (16 for state and action)."""
    path = tmp_path_factory.mktemp("store") / "d.zarr"
    rng = np.random.default_rng(0)
    with DatasetWriter(path, attrs=ATTRS, chunk_frames=4) as w:
        for t in (7, 3, 11):
            w.add_episode(
                rng.normal(size=(t, 16, 3)), rng.normal(size=(t, 5)), rng.normal(size=(t, 4)), {}
            )
    return path


def _chunks(store: Path, array: str) -> list[Path]:
    return sorted(p for p in (store / array / "c").rglob("*") if p.is_file())


def _truncate(path: Path) -> None:
    path.write_bytes(path.read_bytes()[: len(path.read_bytes()) // 2])


def _flip(path: Path) -> None:
    data = bytearray(path.read_bytes())
    for i in range(len(data) // 3, len(data) // 3 + 24):
        data[i] ^= 0xFF
    path.write_bytes(bytes(data))


DAMAGE = {
    "last point-cloud chunk torn": (
        "data/point_cloud",
        lambda s: _truncate(_chunks(s, "data/point_cloud")[-1]),
    ),
    "middle point-cloud chunk flipped": (
        "data/point_cloud",
        lambda s: _flip(_chunks(s, "data/point_cloud")[2]),
    ),
    "first action chunk deleted": ("data/action", lambda s: _chunks(s, "data/action")[0].unlink()),
    "state chunk flipped": ("data/state", lambda s: _flip(_chunks(s, "data/state")[0])),
    "episode_ends chunk torn": (
        "meta/episode_ends",
        lambda s: _truncate(_chunks(s, "meta/episode_ends")[0]),
    ),
    "root metadata torn": ("zarr.json", lambda s: _truncate(s / "zarr.json")),
    "array metadata torn": ("data/state", lambda s: _truncate(s / "data" / "state" / "zarr.json")),
}


@pytest.mark.fault("dataset", "damaged file", "named error")
@pytest.mark.parametrize("case", sorted(DAMAGE))
def test_damage_is_a_named_error_never_other_data(store, tmp_path, case):
    where, damage = DAMAGE[case]
    copy = tmp_path / "d.zarr"
    shutil.copytree(store, copy)
    damage(copy)
    with pytest.raises(DatasetCorrupt, match="regenerate") as err:
        ds = validate(copy, check_values=False)  # what training opens
        ds.load(range(ds.n_episodes))
    assert where in str(err.value)
    with pytest.raises(DatasetCorrupt):
        validate(copy)


def test_an_undamaged_store_reads_back_and_its_record_stays_internal(store):
    ds = validate(store)
    assert ds.episode_meta == [{}, {}, {}]  # the CRC record is the writer's, not the user's
    data, ends = ds.load([2, 0])
    assert data["state"].shape == (18, 5) and list(ends) == [11, 18]


def test_a_store_without_the_record_is_read_unchecked(store, tmp_path):
    """DP3's stores and ours written before the record: no CRC, nothing to check against."""
    import zarr

    copy = tmp_path / "d.zarr"
    shutil.copytree(store, copy)
    root = zarr.open_group(str(copy), mode="r+")
    root.attrs["episode_meta"] = [{} for _ in range(3)]
    _chunks(copy, "data/action")[0].unlink()  # reads as zeros, undetectable without the record
    ds = ReplayDataset.open(copy)
    assert not ds.episode(0)["action"].any()
