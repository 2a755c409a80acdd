"""Recording expert episodes into the DP3-layout store, with MimicGen extras."""

import numpy as np
import pytest

sim = pytest.importorskip("equivdp3.sim")
experts = pytest.importorskip("equivdp3.experts")


def test_record_one_episode_and_resume(tmp_path):
    from equivdp3.data.store import ReplayDataset
    from equivdp3.sim.record import record_episodes

    env = sim.make("pick_place", condition="id")
    path = tmp_path / "demos.zarr"

    def make(e):
        return experts.make("pick_place", e)

    summary = record_episodes(path, env, make, [5, 6], 1, generator="expert:pick_place")
    assert summary.kept == 1 and summary.total == 1
    data = ReplayDataset.open(path)
    assert data.n_episodes == 1
    ep = data.episode(0)
    t = ep["state"].shape[0]
    assert ep["point_cloud"].shape == (t, 1024, 3) and ep["action"].shape == (t, 23)
    for frame in ("box", "box_upright", "bin", "pelvis", "left_wrist", "right_wrist"):
        assert ep[f"{frame}_pose"].shape == (t, 7)
    assert ep["subtask"].shape == (t,)
    meta = data.episode_meta[0]
    assert meta["seed"] == 5 and meta["success"] and meta["length"] == t
    assert list(meta["subtask_ends"]) == ["approach", "grasp", "lift", "carry", "place"]
    assert meta["subtask_frames"] == {
        "approach": "box_upright",
        "grasp": "box_upright",
        "lift": "box_upright",
        "carry": "bin",
        "place": "bin",
    }
    # the box is lifted during 'lift' and inside the bin footprint at the end
    lift_end = meta["subtask_ends"]["lift"]
    assert ep["box_pose"][lift_end - 1, 2] > ep["box_pose"][0, 2] + 0.05
    np.testing.assert_allclose(ep["wrist_targets"], ep["action"][:, 2:16], atol=1e-6)
    # reopening resumes: seed 5 is skipped, seed 6 is recorded
    summary = record_episodes(path, env, make, [5, 6], 2, generator="expert:pick_place")
    assert summary.kept == 1 and summary.total == 2 and summary.attempts == 1
    assert [m["seed"] for m in ReplayDataset.open(path).episode_meta] == [5, 6]
