"""Windows padded at episode edges, the validation split and the demonstration budgets."""

from __future__ import annotations

import numpy as np
import pytest

from equivdp3.data import NotEnoughEpisodes, episode_values, make_split, strata_values
from equivdp3.train.windows import WindowDataset, window_indices


def test_windows_pad_by_repeating_edge_frames():
    ends = np.array([10, 13])  # episodes of 10 and 3 frames
    idx = window_indices(ends, horizon=16, pad_before=1, pad_after=7)
    # episode 0: starts -1 .. 10 - 16 + 7 = 1 -> 3 windows; episode 1: -1 .. -6 -> none
    assert idx.shape == (3, 16)
    np.testing.assert_array_equal(idx[0], [0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 9, 9, 9])
    np.testing.assert_array_equal(idx[2], [1, 2, 3, 4, 5, 6, 7, 8, 9, 9, 9, 9, 9, 9, 9, 9])
    idx = window_indices(np.array([20, 40]), horizon=16, pad_before=1, pad_after=7)
    assert len(idx) == 2 * (20 - 16 + 1 + 7 + 1)
    assert idx.min() == 0 and idx.max() == 39
    assert ((idx < 20).all(axis=1) | (idx >= 20).all(axis=1)).all()  # never span episodes
    # each step up to L - T_act is the current observation (window step 1) of one window
    assert sorted(idx[:, 1].tolist()) == list(range(0, 13)) + list(range(20, 33))


def test_window_dataset_batches():
    t = 20
    arrays = {
        "point_cloud": np.arange(t, dtype=np.float32)[:, None, None] * np.ones((1, 8, 3)),
        "state": np.arange(t, dtype=np.float32)[:, None] * np.ones((1, 5)),
        "action": np.arange(t, dtype=np.float32)[:, None] * np.ones((1, 4)),
    }
    ds = WindowDataset(arrays, np.array([t]), horizon=16, n_obs_steps=2, n_action_steps=8)
    batch = ds.batch(np.array([0, 3]))
    assert batch["point_cloud"].shape == (2, 2, 8, 3)
    assert batch["state"].shape == (2, 2, 5) and batch["action"].shape == (2, 16, 4)
    assert batch["state"][0, :, 0].tolist() == [0.0, 0.0]  # padded with the first frame
    assert batch["action"][1, :, 0].tolist() == list(range(2, 18))


def test_split_and_budgets():
    s5 = make_split(200, 5, seed=42)
    s10 = make_split(200, 10, seed=42)
    assert len(s5.val) == 20 and len(s5.train) == 180
    assert not set(s5.val) & set(s5.train)
    assert set(s5.budget) <= set(s5.train) and len(s5.budget) == 5
    assert s5.train == s10.train  # the same split for every budget
    assert not set(s5.budget) <= set(s10.budget)  # drawn separately, not nested
    assert make_split(200, 5, seed=42) == s5  # deterministic, independent of anything else
    assert make_split(200, 5, seed=1).budget != s5.budget
    assert make_split(200, None).budget == s5.train
    with pytest.raises(NotEnoughEpisodes, match="n_demo=19"):
        make_split(20, 19)


def test_a_stratified_budget_takes_one_episode_from_each_equal_count_group():
    values = np.random.default_rng(0).uniform(0.5, 1.0, size=200)  # e.g. the box's start x
    s = make_split(200, 10, seed=42, strata=values, strata_name="scene.box_start.0")
    plain = make_split(200, 10, seed=42)
    assert s.train == plain.train and s.val == plain.val  # only the budget is drawn otherwise
    assert s.strata == "scene.box_start.0" and plain.strata is None
    ordered = np.asarray(s.train)[np.argsort(values[s.train])]
    groups = np.array_split(ordered, 10)
    assert [len(set(g.tolist()) & set(s.budget)) for g in groups] == [1] * 10
    assert make_split(200, 10, seed=42, strata=values).budget == s.budget  # deterministic
    assert make_split(200, 10, seed=1, strata=values).budget != s.budget
    assert make_split(200, None, strata=values).budget == s.train
    assert make_split(200, 10, seed=42, strata=values[:, None]).budget == s.budget
    with pytest.raises(ValueError, match="one row per episode"):
        make_split(200, 10, strata=values[:-1])
    values[7] = np.nan
    with pytest.raises(ValueError, match="finite values"):
        make_split(200, 10, strata=values)


def test_a_budget_stratified_over_two_values_covers_both():
    """x and y of a box's start: the 10 demos fall 5 on each side of the training episodes'
    median along the wider value, and every quadrant of the range holds one or more."""
    low, high = np.array([0.5, -0.25]), np.array([1.0, 0.6])
    for seed in range(20):
        values = np.random.default_rng(seed).uniform(low, high, size=(200, 2))
        s = make_split(200, 10, seed=seed, strata=values)
        assert len(set(s.budget)) == 10 and set(s.budget) <= set(s.train)
        scaled = (values[s.train] - values[s.train].min(0)) / np.ptp(values[s.train], 0)
        wide = int(np.argmax(np.ptp(scaled, 0)))
        ordered = np.sort(values[s.train, wide])
        cut = ordered[len(ordered) // 2 - 1]
        assert (values[s.budget, wide] <= cut).sum() == 5
        quadrant = 2 * (values[s.budget, 0] > 0.75) + (values[s.budget, 1] > 0.175)
        assert np.bincount(quadrant, minlength=4).min() >= 1
        assert make_split(200, 10, seed=seed, strata=values).budget == s.budget


def test_episode_values_read_a_dotted_path_and_say_what_is_missing():
    meta = [{"scene": {"box_start": [0.6, 0.1]}}, {"scene": {"box_start": [0.9, -0.2]}}]
    assert episode_values(meta, "scene.box_start.0") == [0.6, 0.9]
    assert episode_values(meta, "scene.box_start.1") == [0.1, -0.2]
    both = strata_values(meta, "scene.box_start.0, scene.box_start.1")
    np.testing.assert_array_equal(both, [[0.6, 0.1], [0.9, -0.2]])
    assert strata_values(meta, "scene.box_start.0").shape == (2, 1)
    with pytest.raises(KeyError, match="empty path"):
        strata_values(meta, "scene.box_start.0,")
    with pytest.raises(KeyError, match="episode 0's metadata has no 'scene.box.0'.*'box'"):
        episode_values(meta, "scene.box.0")
    with pytest.raises(KeyError, match="stuck at '2'"):
        episode_values(meta, "scene.box_start.2")
    with pytest.raises(KeyError, match="not a number"):
        episode_values(meta, "scene.box_start")
