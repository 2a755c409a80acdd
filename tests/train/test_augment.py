"""Scene-shift augmentation: a moved walk window is the window of a box that stood elsewhere."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
from synthetic import TINY_PLANNER, make_shapes_dataset, policy_weights, walking_states
from synthetic import tiny_config as config

from equivdp3 import geometry as tf
from equivdp3.policy.goal_frame import pelvis_planar
from equivdp3.spec import COMMAND_DIM, STATE_DIM, Command, State
from equivdp3.train import TrainConfigError, train
from equivdp3.train.augment import SceneShift

T_OBS, H, N = 2, 6, 40


def _batch(rng, rows: int = 3) -> dict[str, torch.Tensor]:
    """Walk windows: a box of points ahead of a turning pelvis, each hand's points just ahead
    of its wrist, world stance goals, and the grasp point; row 0 leaves the walk on its last
    step."""
    state = np.stack([walking_states(rng, T_OBS) for _ in range(rows)])
    state[..., State.LEFT_WRIST_POS] = (0.12, 0.30, 0.12)
    state[..., State.RIGHT_WRIST_POS] = (0.12, -0.30, 0.12)
    box = rng.uniform((0.5, -0.2, 0.0), (0.8, 0.2, 0.2), (rows, T_OBS, N - 8, 3))
    hands = np.concatenate(
        [
            (0.2, 0.3, 0.14) + rng.uniform(-0.02, 0.02, (rows, T_OBS, 4, 3)),
            (0.2, -0.3, 0.14) + rng.uniform(-0.02, 0.02, (rows, T_OBS, 4, 3)),
        ],
        axis=2,
    )
    shiftable = np.ones((rows, H))
    shiftable[0, -1] = 0
    batch = {
        "point_cloud": np.concatenate([box, hands], axis=2),
        "state": state,
        "action": rng.normal(size=(rows, H, COMMAND_DIM)),
        "grasp_point": rng.normal(size=(rows, H, 2)),
        "shiftable": shiftable,
    }
    return {k: torch.as_tensor(v, dtype=torch.float32) for k, v in batch.items()}


def _world(points: np.ndarray, state: np.ndarray) -> np.ndarray:
    """Points (N, 3) seen from the pelvis of ``state`` -> their world x, y (planar pose)."""
    return np.stack(
        [tf.planar_from_frame([x, y, 0.0], pelvis_planar(state))[:2] for x, y, _ in points]
    )


def test_a_moved_window_keeps_the_goal_where_the_box_is_and_the_hands_where_they_were():
    rng = np.random.default_rng(0)
    batch = _batch(rng)
    wide = SceneShift(0.1, torch.full((3,), -5.0), torch.full((3,), 5.0))
    offset = np.array([[0.0, 0.0], [0.08, -0.05], [-0.03, 0.09]])
    out = wide.apply(batch, offset)
    for r in (1, 2):
        state = batch["state"][r].double().numpy()
        goal_before = batch["action"][r, :, Command.BASE_GOAL][:, :2].double().numpy()
        goal_after = out["action"][r, :, Command.BASE_GOAL][:, :2].double().numpy()
        world_offset = goal_after - goal_before  # every step of the window by the same
        np.testing.assert_allclose(
            world_offset, np.broadcast_to(world_offset[0], (H, 2)), atol=1e-6
        )
        assert np.linalg.norm(world_offset[0]) == pytest.approx(np.linalg.norm(offset[r]), abs=1e-6)
        for t in range(T_OBS):  # the box moves by that offset in the world from each pelvis
            before = _world(batch["point_cloud"][r, t, : N - 8].double().numpy(), state[t])
            after = _world(out["point_cloud"][r, t, : N - 8].double().numpy(), state[t])
            np.testing.assert_allclose(
                after - before, np.broadcast_to(world_offset[0], before.shape), atol=1e-5
            )
        torch.testing.assert_close(
            out["point_cloud"][r, :, N - 8 :], batch["point_cloud"][r, :, N - 8 :]
        )
        torch.testing.assert_close(
            out["grasp_point"][r] - batch["grasp_point"][r],
            torch.as_tensor(offset[r], dtype=torch.float32).expand(H, 2),
        )
        # the yaw, the wrists and everything but the goal's x, y are as recorded
        changed = (out["action"][r] != batch["action"][r]).any(dim=0)
        assert changed.nonzero().flatten().tolist() == [
            Command.BASE_GOAL.start,
            Command.BASE_GOAL.start + 1,
        ]
    for key in batch:  # an offset of zero moves nothing
        torch.testing.assert_close(out[key][0], batch[key][0])
    torch.testing.assert_close(out["state"], batch["state"])


def test_points_moved_out_of_the_clouds_extent_become_copies_of_kept_points():
    batch = _batch(np.random.default_rng(1))
    cloud = batch["point_cloud"]
    lo = cloud.reshape(-1, 3).min(0).values
    hi = cloud.reshape(-1, 3).max(0).values
    tight = SceneShift(0.1, lo, hi)
    out = tight.apply(
        batch, np.array([[0.0, 0.0], [0.1, 0.1], [0.1, -0.1]]), torch.Generator().manual_seed(0)
    )
    moved = out["point_cloud"][1:]
    assert ((moved >= lo) & (moved <= hi)).all()
    for cloud in moved.reshape(-1, N, 3):  # some points left the extent and were copied
        assert len({tuple(p) for p in cloud.numpy().round(6)}) < N


def test_the_drawn_offsets_stay_within_the_square_skip_windows_leaving_the_walk_and_repeat():
    batch = _batch(np.random.default_rng(2), rows=64)
    batch["shiftable"][::2, 0] = 0
    shift = SceneShift(0.05, torch.full((3,), -5.0), torch.full((3,), 5.0))
    a = shift(batch, torch.Generator().manual_seed(3))
    b = shift(batch, torch.Generator().manual_seed(3))
    c = shift(batch, torch.Generator().manual_seed(4))
    for key in a:
        torch.testing.assert_close(a[key], b[key])
    assert not torch.equal(a["action"], c["action"])
    moved = (a["grasp_point"] - batch["grasp_point"])[:, 0].double()
    assert (moved[::2] == 0).all() and (moved[1::2] != 0).all()
    assert moved.abs().max() <= 0.05 + 1e-6 and moved.abs().max() > 0.03


def test_the_normaliser_sees_the_goals_at_each_corner_of_the_offset_square():
    batch = _batch(np.random.default_rng(5))
    del batch["point_cloud"]
    shift = SceneShift(0.05, torch.full((3,), -5.0), torch.full((3,), 5.0))
    goals = shift.widened(lambda b: b["action"])(batch)
    assert goals.shape[0] == 5 * batch["action"].shape[0]
    rows = batch["action"].shape[0]
    for r in (1, 2):  # the eligible rows move by up to sqrt(2) * 0.05 at the corners
        moves = [
            np.linalg.norm((goals[k * rows + r, 0, 16:18] - batch["action"][r, 0, 16:18]).numpy())
            for k in range(1, 5)
        ]
        np.testing.assert_allclose(moves, 0.05 * np.sqrt(2), atol=1e-6)
    torch.testing.assert_close(goals[rows], batch["action"][0])  # row 0 leaves the walk


def _walk_store(path, task="loco_manip_deep", subtasks=("walk_to_box", "carry")):
    return make_shapes_dataset(
        path,
        n_episodes=8,
        length=40,
        action_dim=COMMAND_DIM,
        state_dim=STATE_DIM,
        task=task,
        subtasks=subtasks,
        states=walking_states,
    )


def test_a_shifted_run_records_its_walk_windows_resumes_exactly_and_differs_from_plain(tmp_path):
    store = _walk_store(tmp_path / "deep.zarr")
    kw = dict(encoder="pointnet", scene_shift=0.05, policy_overrides=TINY_PLANNER)
    full = train(config(store, tmp_path / "full", **kw), progress=False)
    run = json.loads((full / "config.json").read_text())
    assert run["train"]["scene_shift"] == 0.05
    moved = run["scene_shift_windows"]
    assert 0 < moved["moved"] < moved["of"]
    part = tmp_path / "part"
    train(config(store, part, **kw), progress=False, stop_after_epochs=1)
    train(config(store, part, **kw), progress=False, resume=True)
    plain = train(config(store, tmp_path / "plain", **{**kw, "scene_shift": 0.0}), progress=False)
    a, b, c = policy_weights(full), policy_weights(part), policy_weights(plain)
    for k in a:
        np.testing.assert_allclose(b[k].numpy(), a[k].numpy(), rtol=0, atol=1e-6, err_msg=k)
    assert any(not np.allclose(a[k].numpy(), c[k].numpy()) for k in a)


def test_scene_shift_is_refused_where_it_cannot_move_a_walk(tmp_path):
    deep = _walk_store(tmp_path / "deep.zarr")
    standing = _walk_store(tmp_path / "pp.zarr", task="pick_place")
    cases = [
        (standing, "pointnet", "is not one"),
        (deep, "blind", "reads no cloud"),
    ]
    for i, (store, encoder, match) in enumerate(cases):
        with pytest.raises(TrainConfigError, match=match):
            train(
                config(store, tmp_path / f"r{i}", encoder=encoder, scene_shift=0.05), progress=False
            )
        assert not (tmp_path / f"r{i}").exists()
    no_walk = _walk_store(tmp_path / "nw.zarr", subtasks=("grasp", "carry"))
    with pytest.raises(TrainConfigError, match="no training window lies wholly"):
        train(
            config(no_walk, tmp_path / "nw", encoder="pointnet", scene_shift=0.05), progress=False
        )
    assert not (tmp_path / "nw").exists()
    with pytest.raises(TrainConfigError, match="scene_shift"):
        config(deep, tmp_path / "neg", scene_shift=-0.1)
