"""DP3-layout zarr stores: append, resume after a crash, read DP3's format-2 stores, reject
malformed ones with the array named."""

from __future__ import annotations

import numpy as np
import pytest
import zarr

from equivdp3.data import DatasetError, DatasetWriter, NotEnoughEpisodes, ReplayDataset, validate
from equivdp3.data.exceptions import DatasetLocked

ATTRS = {
    "task": "pick_place",
    "condition": "id",
    "generator": "test",
    "seeds": {"base": 0},
    "units": {"length": "m"},
    "frames": {"point_cloud": "pelvis"},
}


def episode(rng, t, n=16, s=5, a=4):
    return (
        rng.normal(size=(t, n, 3)),
        rng.normal(size=(t, s)),
        rng.normal(size=(t, a)),
    )


def test_append_reopen_and_read(tmp_path):
    rng = np.random.default_rng(0)
    path = tmp_path / "d.zarr"
    eps = [episode(rng, t) for t in (7, 3, 11)]
    w = DatasetWriter(path, attrs=ATTRS, extra_keys=("object_pose",), chunk_frames=4)
    for i, (pc, st, ac) in enumerate(eps[:2]):
        w.add_episode(pc, st, ac, {"seed": i}, extras={"object_pose": st[:, :3]})
    # a second live writer is refused: two processes never interleave one store
    with pytest.raises(DatasetLocked, match="another process"):
        DatasetWriter(path, attrs=ATTRS, extra_keys=("object_pose",))
    w.close()
    # resume: a new writer continues appending
    w = DatasetWriter(path, attrs=ATTRS, extra_keys=("object_pose",))
    assert w.n_episodes == 2
    pc, st, ac = eps[2]
    assert w.add_episode(pc, st, ac, {"seed": np.int64(2)}, {"object_pose": st[:, :3]}) == 2

    ds = validate(path)
    assert ds.n_episodes == 3 and ds.n_frames == 21
    assert ds.episode_ends.dtype == np.int64
    np.testing.assert_array_equal(ds.episode_ends, [7, 10, 21])
    assert (ds.num_points, ds.state_dim, ds.action_dim) == (16, 5, 4)
    assert ds.extra_keys == ("object_pose",)
    assert ds.attrs["task"] == "pick_place" and "equivdp3_version" in ds.attrs
    assert ds.episode_meta == [{"seed": 0}, {"seed": 1}, {"seed": 2}]
    ep = ds.episode(1)
    assert ep["point_cloud"].dtype == np.float32
    np.testing.assert_allclose(ep["point_cloud"], eps[1][0].astype(np.float32))
    np.testing.assert_allclose(ep["object_pose"], eps[1][1][:, :3].astype(np.float32))
    data, ends = ds.load([2, 0])
    np.testing.assert_array_equal(ends, [11, 18])
    np.testing.assert_allclose(data["action"][:11], eps[2][2].astype(np.float32))
    assert ds.root["data/point_cloud"].chunks[0] == 4  # chunked by frames


def test_step_subtasks_from_generated_spans_and_from_recorded_indices(tmp_path):
    rng = np.random.default_rng(1)
    pc, st, ac = episode(rng, 6)
    spans = [{"name": "carry", "start": 2, "stop": 5}, {"name": "walk", "start": 0, "stop": 2}]
    with DatasetWriter(tmp_path / "g.zarr", attrs=ATTRS) as w:
        w.add_episode(pc, st, ac, {"subtasks": spans})  # the last step: after the last span
        w.add_episode(pc, st, ac, {"seed": 1})
    ds = validate(tmp_path / "g.zarr")
    assert list(ds.step_subtasks(0)) == ["walk", "walk", "carry", "carry", "carry", "carry"]
    with pytest.raises(DatasetError, match="no subtask labels"):
        ds.step_subtasks(1)
    attrs = {**ATTRS, "subtasks": ["approach", "carry"]}
    with DatasetWriter(tmp_path / "r.zarr", attrs=attrs, extra_keys=("subtask",)) as w:
        w.add_episode(pc, st, ac, {}, extras={"subtask": np.array([-1, 0, 0, 1, 1, 1.0])})
    labels = ReplayDataset.open(tmp_path / "r.zarr").step_subtasks(0)
    assert list(labels) == ["", "approach", "approach", "carry", "carry", "carry"]


@pytest.mark.fault("dataset", "crash mid-append", "resumed")
def test_crash_before_commit_keeps_last_complete_episode(tmp_path):
    rng = np.random.default_rng(1)
    path = tmp_path / "d.zarr"
    w = DatasetWriter(path, attrs=ATTRS)
    w.add_episode(*episode(rng, 5), meta={"seed": 0})
    # simulate a crash after the frames and meta of episode 1, before episode_ends
    root = zarr.open_group(str(path), mode="r+")
    pc, st, ac = episode(rng, 4)
    root["data/point_cloud"].append(pc.astype(np.float32))
    root["data/state"].append(st.astype(np.float32))
    root.attrs["episode_meta"] = [{"seed": 0}, {"seed": 1}]
    w.close()  # the crashed writer's process is gone: the kernel dropped its lock
    ds = ReplayDataset.open(path)
    assert ds.n_episodes == 1 and ds.trailing_frames == 4 and ds.episode_meta == [{"seed": 0}]
    w = DatasetWriter(path, attrs=ATTRS)  # reopen cuts the uncommitted frames and meta
    assert w.n_episodes == 1
    ds = ReplayDataset.open(path)
    assert ds.trailing_frames == 0 and ds.root["data/point_cloud"].shape[0] == 5
    w.add_episode(pc, st, ac, meta={"seed": 1})
    ds = validate(path)
    np.testing.assert_array_equal(ds.episode_ends, [5, 9])
    assert ds.episode_meta == [{"seed": 0}, {"seed": 1}]


def test_reads_dp3_format2_store_with_colour(tmp_path):
    import numcodecs

    path = tmp_path / "dp3.zarr"
    root = zarr.open_group(str(path), mode="w", zarr_format=2)
    rng = np.random.default_rng(2)
    pc = rng.normal(size=(10, 512, 6)).astype(np.float32)
    blosc = numcodecs.Blosc(cname="zstd")
    root.create_array("data/point_cloud", data=pc, chunks=(5, 512, 6), compressors=blosc)
    root.create_array("data/state", data=rng.normal(size=(10, 9)).astype(np.float32))
    root.create_array("data/action", data=rng.normal(size=(10, 4)).astype(np.float32))
    root.create_array("meta/episode_ends", data=np.array([4, 10], dtype=np.int64))
    ds = validate(path)
    assert ds.zarr_format == 2 and ds.task == "unknown"
    assert (ds.num_points, ds.state_dim, ds.action_dim) == (512, 9, 4)
    np.testing.assert_array_equal(ds.episode(1)["point_cloud"], pc[4:, :, :3])


def _write_store(path, **override):
    rng = np.random.default_rng(3)
    arrays = {
        "data/point_cloud": rng.normal(size=(10, 8, 3)).astype(np.float32),
        "data/state": rng.normal(size=(10, 5)).astype(np.float32),
        "data/action": rng.normal(size=(10, 4)).astype(np.float32),
        "meta/episode_ends": np.array([4, 10], dtype=np.int64),
    }
    arrays.update(override)
    root = zarr.open_group(str(path), mode="w")
    for name, value in arrays.items():
        if value is not None:
            root.create_array(name, data=value)
    return path


@pytest.mark.fault("dataset", "malformed store", "named error")
@pytest.mark.parametrize(
    "override, array, words",
    [
        ({"data/state": None}, "data/state", "missing"),
        ({"meta/episode_ends": np.array([4, 12])}, "data/", "truncated"),
        ({"meta/episode_ends": np.array([6, 4])}, "meta/episode_ends", "increasing"),
        ({"data/action": np.full((10, 4), np.nan, np.float32)}, "data/action", "NaN"),
        ({"data/point_cloud": np.zeros((10, 8, 2), np.float32)}, "data/point_cloud", "shape"),
        ({"data/state": np.zeros((10,), np.float32)}, "data/state", "shape"),
    ],
)
def test_malformed_stores_name_the_array(tmp_path, override, array, words):
    path = _write_store(tmp_path / "bad.zarr", **override)
    with pytest.raises(DatasetError, match=words) as err:
        validate(path)
    assert array in str(err.value)


@pytest.mark.fault("dataset", "bad values", "named error")
def test_inf_in_cloud_and_too_few_episodes(tmp_path):
    pc = np.zeros((10, 8, 3), np.float32)
    pc[7, 2, 1] = np.inf
    path = _write_store(tmp_path / "inf.zarr", **{"data/point_cloud": pc})
    with pytest.raises(DatasetError, match="frame 7"):
        validate(path)
    path = _write_store(tmp_path / "ok.zarr")
    with pytest.raises(NotEnoughEpisodes, match="2 episodes, 5 needed"):
        validate(path, min_episodes=5)
    with pytest.raises(DatasetError, match="does not exist"):
        ReplayDataset.open(tmp_path / "nothing.zarr")


@pytest.mark.fault("dataset", "bad input", "named error")
def test_writer_rejects_bad_input(tmp_path):
    rng = np.random.default_rng(4)
    with pytest.raises(DatasetError, match="missing"):
        DatasetWriter(tmp_path / "a.zarr", attrs={"task": "x"})
    w = DatasetWriter(tmp_path / "b.zarr", attrs=ATTRS)
    pc, st, ac = episode(rng, 5)
    with pytest.raises(DatasetError, match="data/action"):
        w.add_episode(pc, st, ac[:4], meta={})
    bad = pc.copy()
    bad[0, 0, 0] = np.nan
    with pytest.raises(DatasetError, match="non-finite"):
        w.add_episode(bad, st, ac, meta={})
    w.add_episode(pc, st, ac, meta={})
    with pytest.raises(DatasetError, match="shape"):
        w.add_episode(*episode(rng, 5, n=9), meta={})
    w.close()
    with pytest.raises(DatasetError, match="condition"):
        DatasetWriter(tmp_path / "b.zarr", attrs={**ATTRS, "condition": "ood"})
    with pytest.raises(DatasetError, match="extra"):
        DatasetWriter(tmp_path / "b.zarr", extra_keys=("object_pose",))
    assert validate(tmp_path / "b.zarr").n_episodes == 1
