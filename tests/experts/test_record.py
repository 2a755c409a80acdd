"""Recording expert episodes into the DP3-layout store, with MimicGen extras."""

import numpy as np
import pytest

pytest.importorskip("mujoco")
from equivdp3 import (
    experts,  # noqa: E402
    sim,  # noqa: E402
)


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


def test_recorded_demos_hold_the_whole_task(tmp_path):
    """Demos run past the first successful step (the box touching the bin floor while still
    squeezed) through the release and the retreat: ended at success, no demo ever showed a
    planner how to let go."""
    from equivdp3.data.store import ReplayDataset

    summary = experts.record("pick_place", tmp_path / "d.zarr", 1, seed=5, max_attempts=3)
    assert summary.kept == 1
    data = ReplayDataset.open(tmp_path / "d.zarr")
    meta, hands = data.episode_meta[0], data.episode(0)["action"][:, :2]
    placed = meta["subgoals"]["place"]
    assert meta["success"] and placed < meta["length"] - 20
    assert (
        hands[placed - 1].min() == 1 and hands[-1].max() == 0
    )  # squeezed when placed, open at the end
    assert [s[0] for s in meta["segment_log"]][-2:] == ["release", "retreat"]
