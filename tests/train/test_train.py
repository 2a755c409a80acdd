"""Training runs: exact resume, seeding, the run directory, refusals and bad datasets."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch
import zarr
from safetensors.torch import load_file
from synthetic import TINY_PLANNER, make_shapes_dataset, walking_states
from synthetic import policy_weights as weights
from synthetic import tiny_config as config

from equivdp3.data import DatasetError, NotEnoughEpisodes
from equivdp3.io import read_jsonl
from equivdp3.policy import DP3Planner, PolicyConfigError
from equivdp3.spec import COMMAND_DIM, STATE_DIM, Command
from equivdp3.train import ResumeMismatch, RunExists, TrainConfigError, train
from equivdp3.train.windows import window_indices

TINY = TINY_PLANNER


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return make_shapes_dataset(tmp_path_factory.mktemp("d") / "shapes.zarr", n_episodes=10)


def test_interrupted_and_resumed_run_equals_uninterrupted(dataset, tmp_path):
    full = train(config(dataset, tmp_path / "full"), progress=False)
    part = tmp_path / "part"
    train(config(dataset, part), progress=False, stop_after_epochs=1)
    assert not (part / "policy").exists()
    with pytest.raises(RunExists, match="unfinished"):
        train(config(dataset, part), progress=False)
    train(config(dataset, part), progress=False, resume=True)
    a, b = weights(full), weights(part)
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_allclose(b[k].numpy(), a[k].numpy(), rtol=0, atol=1e-6, err_msg=k)
    log_a, log_b = read_jsonl(full / "train_log.jsonl"), read_jsonl(part / "train_log.jsonl")
    assert [r["epoch"] for r in log_b] == [1, 2, 3]
    for ra, rb in zip(log_a, log_b, strict=True):
        assert ra["train_loss"] == pytest.approx(rb["train_loss"], abs=1e-6)
    # another seed gives other weights
    other = train(config(dataset, tmp_path / "other", seed=1, epochs=1), progress=False)
    assert not np.allclose(weights(other)["unet.head.1.bias"], a["unet.head.1.bias"])


def test_a_run_stopped_inside_an_epoch_resumes_to_the_uninterrupted_weights(dataset, tmp_path):
    full = train(config(dataset, tmp_path / "full"), progress=False)
    per_epoch = read_jsonl(full / "train_log.jsonl")[0]["step"]
    assert per_epoch >= 3, "the tiny run needs epochs of several steps"
    part = tmp_path / "part"
    stop = per_epoch + per_epoch // 2  # inside the second epoch
    train(config(dataset, part, checkpoint_every_steps=2), progress=False, stop_after_steps=stop)
    latest = json.loads((part / "checkpoints" / "latest.json").read_text())
    assert latest["epoch"] == 1 and latest["stem"] == f"epoch_0001_step_{stop:08d}"
    assert [r["epoch"] for r in read_jsonl(part / "train_log.jsonl")] == [1]
    train(config(dataset, part), progress=False, resume=True)  # checkpointing may change
    a, b = weights(full), weights(part)
    for k in a:
        np.testing.assert_allclose(b[k].numpy(), a[k].numpy(), rtol=0, atol=1e-6, err_msg=k)
    log_a, log_b = read_jsonl(full / "train_log.jsonl"), read_jsonl(part / "train_log.jsonl")
    assert [r["step"] for r in log_b] == [r["step"] for r in log_a]
    for ra, rb in zip(log_a, log_b, strict=True):  # the split epoch's loss is the whole epoch's
        assert ra["train_loss"] == pytest.approx(rb["train_loss"], abs=1e-6)


def test_run_directory_contract(dataset, tmp_path):
    run = train(config(dataset, tmp_path / "run", epochs=2, encoder="pointnet"), progress=False)
    cfg = json.loads((run / "config.json").read_text())
    assert cfg["task"] == "synthetic_shapes" and cfg["encoder"] == "pointnet"
    assert cfg["n_demo"] == 6 and cfg["seed"] == 42 and cfg["preset"] == "cpu"
    assert isinstance(cfg["encoder_parameters"], int) and cfg["encoder_parameters"] > 0
    assert cfg["policy"]["state_dim"] == 6 and cfg["policy"]["action_dim"] == 4  # from data
    assert cfg["policy"]["num_points"] == 64 and cfg["train"]["lr"] == 1e-4
    split = json.loads((run / "split.json").read_text())
    assert len(split["budget"]) == 6 and len(split["val"]) == 1
    assert set(split["budget"]) <= set(split["train"])
    log = read_jsonl(run / "train_log.jsonl")
    assert [r["epoch"] for r in log] == [1, 2] and all(r["val_loss"] > 0 for r in log)
    assert (run / "loss_curve.png").read_bytes()[:4] == b"\x89PNG"
    policy = DP3Planner.from_pretrained(run / "policy", expect={"encoder": "pointnet"})
    assert policy.state_normalizer.fitted
    # a finished run is neither overwritten nor silently re-used with another config
    with pytest.raises(RunExists, match="finished"):
        train(config(dataset, run, epochs=2, encoder="pointnet"), progress=False)
    with pytest.raises(ResumeMismatch, match="lr"):
        train(config(dataset, run, epochs=2, encoder="pointnet", lr=1e-3), resume=True)
    assert train(config(dataset, run, epochs=2, encoder="pointnet"), resume=True) == run
    train(config(dataset, run, epochs=1, encoder="blind"), progress=False, force=True)
    assert json.loads((run / "config.json").read_text())["encoder"] == "blind"
    assert len(read_jsonl(run / "train_log.jsonl")) == 1


def test_a_stratified_budget_is_recorded_and_a_bad_path_fails_first(dataset, tmp_path):
    run = train(config(dataset, tmp_path / "run", epochs=1, budget_strata="seed"), progress=False)
    split = json.loads((run / "split.json").read_text())
    assert split["strata"] == "seed"
    # the shapes store's episode seeds are the episode indices: six groups of the train split
    groups = np.array_split(np.asarray(sorted(split["train"])), 6)
    assert [len(set(g.tolist()) & set(split["budget"])) for g in groups] == [1] * 6
    with pytest.raises(TrainConfigError, match="budget_strata.*'subtasks.0.name'.*not a number"):
        train(config(dataset, tmp_path / "bad", budget_strata="subtasks.0.name"), progress=False)
    with pytest.raises(TrainConfigError, match="budget_strata.*no 'scene.nowhere'"):
        train(config(dataset, tmp_path / "bad", budget_strata="seed,scene.nowhere"), progress=False)
    assert not (tmp_path / "bad").exists()


def test_a_run_from_before_a_field_existed_resumes_at_its_default(dataset, tmp_path):
    def drop_budget_strata(run):
        cfg = json.loads((run / "config.json").read_text())
        del cfg["train"]["budget_strata"]
        (run / "config.json").write_text(json.dumps(cfg))

    run = tmp_path / "run"
    train(config(dataset, run), progress=False, stop_after_epochs=1)
    drop_budget_strata(run)
    train(config(dataset, run), progress=False, resume=True)
    drop_budget_strata(run)
    with pytest.raises(ResumeMismatch, match="budget_strata: run has '<absent>', given 'seed'"):
        train(config(dataset, run, budget_strata="seed"), progress=False, resume=True)


def test_bad_datasets_fail_before_training(dataset, tmp_path):
    with pytest.raises(NotEnoughEpisodes, match="n_demo=12"):
        train(config(dataset, tmp_path / "a", n_demo=12), progress=False)
    assert not (tmp_path / "a").exists()
    root = zarr.open_group(str(dataset), mode="r")
    bad = tmp_path / "bad.zarr"
    copy = zarr.open_group(str(bad), mode="w")
    for name in ("data/point_cloud", "data/state", "data/action", "meta/episode_ends"):
        copy.create_array(name, data=root[name][:])
    copy.attrs.update(root.attrs.asdict())
    # as a store without the writer's CRC record (DP3's) would: the NaN itself is the error
    copy.attrs["episode_meta"] = [{} for _ in copy.attrs["episode_meta"]]
    copy["data/state"][5, 2] = np.nan
    with pytest.raises(DatasetError, match="data/state.*NaN"):
        train(config(bad, tmp_path / "b", n_demo=None, val_fraction=0.0), progress=False)
    del copy["data/action"]
    with pytest.raises(DatasetError, match="data/action: missing"):
        train(config(bad, tmp_path / "c"), progress=False)
    assert not (tmp_path / "b").exists() and not (tmp_path / "c").exists()


def test_the_stand_deadband_is_saved_with_the_planner_on_command_datasets(dataset, tmp_path):
    with pytest.raises(TrainConfigError, match="23-d command"):
        train(config(dataset, tmp_path / "a", stand_deadband=True), progress=False)
    assert not (tmp_path / "a").exists()
    commands = make_shapes_dataset(tmp_path / "c.zarr", n_episodes=8, action_dim=COMMAND_DIM)
    run = tmp_path / "b"
    train(config(commands, run, epochs=1, stand_deadband=True), progress=False)
    band = DP3Planner.from_pretrained(run / "policy").config.action_deadband
    assert band == Command.deadband() and band[Command.BASE_VEL] == Command.STAND_DEADBAND
    # a task whose base entries are a stance goal has no velocities to stand still
    goals = make_shapes_dataset(
        tmp_path / "g.zarr", n_episodes=8, action_dim=COMMAND_DIM, task="loco_manip_stance"
    )
    with pytest.raises(TrainConfigError, match="stance goal"):
        train(config(goals, tmp_path / "d", stand_deadband=True), progress=False)
    assert not (tmp_path / "d").exists()


def _stance_store(path):
    return make_shapes_dataset(
        path, n_episodes=8, action_dim=COMMAND_DIM, state_dim=STATE_DIM, task="loco_manip_stance"
    )


def test_a_pelvis_frame_goal_is_fitted_on_relative_goals_and_refused_without_one(tmp_path):
    """The action normaliser of a pelvis-frame planner spans the windows' goals seen from
    their current pelvis (not the recorded world goals); a world-frame one spans the frames
    exactly as recorded; a task without a stance goal refuses the option."""
    commands = make_shapes_dataset(tmp_path / "c.zarr", n_episodes=8, action_dim=COMMAND_DIM)
    with pytest.raises(TrainConfigError, match="goal_frame"):
        train(config(commands, tmp_path / "a", policy_overrides={**TINY, "goal_frame": "pelvis"}))
    assert not (tmp_path / "a").exists()
    goals = _stance_store(tmp_path / "g.zarr")
    root = zarr.open_group(str(goals), mode="r")
    action, state = np.asarray(root["data/action"]), np.asarray(root["data/state"])
    ends = np.asarray(root["meta/episode_ends"])
    spans = {}
    for frame in ("world", "pelvis"):
        run = tmp_path / frame
        overrides = {**TINY, "goal_frame": frame}
        train(config(goals, run, epochs=1, policy_overrides=overrides), progress=False)
        planner = DP3Planner.from_pretrained(run / "policy")
        assert planner.config.goal_frame == frame
        norm = planner.action_normalizer
        spans[frame] = 2 / norm.scale[Command.BASE_GOAL]
        budget = json.loads((run / "split.json").read_text())["budget"]
        starts = np.concatenate([[0], ends[:-1]])
        rows = np.concatenate([np.arange(starts[e], ends[e]) for e in budget])
        c = planner.config
        index = rows[  # the budget's windows, in the frames of the whole store
            window_indices(
                np.cumsum(ends[budget] - starts[budget]),
                c.horizon,
                c.n_obs_steps - 1,
                c.n_action_steps - 1,
            )
        ]
        a = torch.from_numpy(action[index])
        s = torch.from_numpy(state[index[:, : c.n_obs_steps]])
        seen = planner.planner_actions({"action": a, "state": s}).reshape(-1, COMMAND_DIM)
        lo, hi = seen.min(0).values, seen.max(0).values
        torch.testing.assert_close(norm.center, (lo + hi) / 2)
        if frame == "world":
            frames = torch.from_numpy(action[rows])
            assert torch.equal(lo, frames.min(0).values) and torch.equal(hi, frames.max(0).values)
    assert not torch.allclose(spans["world"], spans["pelvis"])


def test_a_subtask_frame_planner_learns_the_world_flag_and_samples_commands(tmp_path):
    """goal_frame="subtask": one more planned entry, the per-step flag from the store's
    subtask spans (1 in the carry), fitted over exactly {0, 1}; sampling returns the command."""
    goals = _stance_store(tmp_path / "g.zarr")
    overrides = {**TINY, "goal_frame": "subtask"}
    run = train(config(goals, tmp_path / "run", epochs=1, policy_overrides=overrides))
    planner = DP3Planner.from_pretrained(run / "policy")
    assert planner.config.planned_dim == COMMAND_DIM + 1
    norm = planner.action_normalizer
    assert norm.center[-1] == pytest.approx(0.5) and 2 / norm.scale[-1] == pytest.approx(1.0)
    rng = np.random.default_rng(0)
    obs = {"point_cloud": rng.normal(size=(64, 3)), "state": rng.normal(size=STATE_DIM)}
    chunk = planner.predict_action_chunk([obs] * planner.n_obs_steps)
    assert chunk.shape == (planner.n_action_steps, COMMAND_DIM) and np.isfinite(chunk).all()
    with pytest.raises(PolicyConfigError, match="world_goal"):
        planner.planner_actions(
            {"action": torch.zeros(1, 4, COMMAND_DIM), "state": torch.zeros(1, 2, STATE_DIM)}
        )


def test_snapshots_are_the_ema_policy_at_their_steps(dataset, tmp_path):
    """A snapshot at the last step equals the final policy; an earlier one differs."""
    from equivdp3.layout import snapshot_dir

    kw = dict(encoder="pointnet", epochs=2, max_steps=4, snapshot_steps=[2, 4])
    run = train(config(dataset, tmp_path / "run", **kw), progress=False)
    last = load_file(str(snapshot_dir(run, 4) / "model.safetensors"))
    for k, v in weights(run).items():
        np.testing.assert_array_equal(last[k].numpy(), v.numpy(), err_msg=k)
    early = DP3Planner.from_pretrained(snapshot_dir(run, 2))
    meta = json.loads((snapshot_dir(run, 2) / "config.json").read_text())
    assert meta["step"] == 2 and meta["train_s"] > 0
    assert not np.allclose(
        early.state_dict()["unet.head.1.bias"].numpy(), last["unet.head.1.bias"].numpy()
    )


def test_auto_precision_is_resolved_recorded_and_kept_on_resume(dataset, tmp_path, monkeypatch):
    """``precision="auto"`` resolves from the CPU's flags (faked both ways) and the run keeps
    the resolved one: resuming it where auto means something else is refused."""
    from equivdp3 import machine

    with pytest.raises(TrainConfigError, match="precision"):
        config(dataset, tmp_path / "bad", precision="fp16")
    run = tmp_path / "run"
    monkeypatch.setattr(machine, "has_cpu_flag", lambda flag: flag == "avx512_bf16")
    train(config(dataset, run, epochs=1, precision="auto"), progress=False, stop_after_steps=1)
    saved = json.loads((run / "config.json").read_text())
    assert saved["train"]["precision"] == saved["stamp"]["precision"] == "bf16"
    monkeypatch.setattr(machine, "has_cpu_flag", lambda flag: False)
    with pytest.raises(ResumeMismatch, match="precision: run has 'bf16', given 'fp32'"):
        train(config(dataset, run, epochs=1, precision="auto"), resume=True, progress=False)
    monkeypatch.setattr(machine, "has_cpu_flag", lambda flag: flag == "amx_bf16")
    assert train(config(dataset, run, epochs=1, precision="auto"), resume=True) == run


def test_the_keypoint_goal_loss_trains_on_a_standing_tasks_place_goal(tmp_path, monkeypatch):
    """On a Task 2 store every window's ``place_goal`` is the mean of the two wrist commands
    at the last step of its episode's carry (spec.PLACE_GOAL_SUBTASK); a store without
    the 23-d command refuses the option before anything is written."""
    kw = dict(encoder="equivdp3_attention", policy_overrides={**TINY, "keypoint_goal_weight": 1.0})
    short = make_shapes_dataset(tmp_path / "s.zarr", n_episodes=8, task="pick_place")
    with pytest.raises(TrainConfigError, match="23-d command"):
        train(config(short, tmp_path / "a", **kw))
    assert not (tmp_path / "a").exists()
    store = make_shapes_dataset(
        tmp_path / "p.zarr", n_episodes=8, length=40, action_dim=COMMAND_DIM, task="pick_place"
    )
    root = zarr.open_group(str(store), mode="r")
    actions, ends = root["data/action"][:], root["meta/episode_ends"][:]
    last = ends - 1  # the synthetic carry runs to the episode's end
    wrists = actions[last][:, Command.LEFT_WRIST_POS] + actions[last][:, Command.RIGHT_WRIST_POS]
    goals = {tuple(np.round(g, 5)) for g in wrists[:, :2] / 2}
    seen = []
    original = DP3Planner.keypoint_goal_loss

    def spy(self, batch, rows, keypoint):
        seen.append(batch["place_goal"][:, self.config.n_obs_steps - 1].clone())
        return original(self, batch, rows, keypoint)

    monkeypatch.setattr(DP3Planner, "keypoint_goal_loss", spy)
    train(config(store, tmp_path / "run", epochs=1, **kw))
    got = {tuple(np.round(g, 5)) for g in torch.cat(seen).numpy()}
    assert got <= goals and len(got) > 1  # one goal per episode, each episode's own
    meta = root.attrs.asdict()["episode_meta"]
    for m in meta:
        m["subtasks"] = [dict(span, name="lift") for span in m["subtasks"]]
    zarr.open_group(str(store), mode="r+").attrs["episode_meta"] = meta
    with pytest.raises(DatasetError, match="no 'carry' step"):
        train(config(store, tmp_path / "b", **kw))
    assert not (tmp_path / "b").exists()


def _grasp_store(path):
    """A Task 1 deep store of walking episodes whose first half is the grasp, and per step
    (keyed by its action) the grasp point seen from its pelvis and whether it is before the
    lift, computed here from the recorded commands and states."""
    from equivdp3 import geometry as tf
    from equivdp3.policy.goal_frame import pelvis_planar

    store = make_shapes_dataset(
        path,
        n_episodes=8,
        length=40,
        action_dim=COMMAND_DIM,
        state_dim=STATE_DIM,
        task="loco_manip_deep",
        subtasks=("grasp", "carry"),
        states=walking_states,
    )
    root = zarr.open_group(str(store), mode="r")
    actions, states = root["data/action"][:], root["data/state"][:]
    want = {}
    for end in root["meta/episode_ends"][:]:
        last = end - 21  # the synthetic grasp: each episode's first half
        wrists = (
            actions[last, Command.LEFT_WRIST_POS] + actions[last, Command.RIGHT_WRIST_POS]
        ) / 2
        world = tf.planar_from_frame([wrists[0], wrists[1], 0.0], pelvis_planar(states[last]))
        for t in range(end - 40, end):
            seen = tf.planar_in_frame(world, pelvis_planar(states[t]))[:2]
            want[tuple(np.round(actions[t], 6))] = (seen, t <= last)
    return store, want


def test_the_grasp_target_trains_on_the_grasp_point_seen_from_each_pelvis(tmp_path, monkeypatch):
    """``keypoint_target="grasp"``: each window's current step brings the grasp point (the
    mean of the wrist commands at its episode's last grasp step, fixed in the world) seen
    from that step's pelvis, flagged 1 exactly up to the grasp; a standing task and a store
    without a grasp refuse the option before anything is written."""
    over = {**TINY, "keypoint_goal_weight": 1.0, "keypoint_target": "grasp"}
    kw = dict(encoder="equivdp3_attention", policy_overrides=over)
    shapes = dict(n_episodes=8, length=40, action_dim=COMMAND_DIM, state_dim=STATE_DIM)
    standing = make_shapes_dataset(tmp_path / "p.zarr", task="pick_place", **shapes)
    with pytest.raises(TrainConfigError, match="grasp"):
        train(config(standing, tmp_path / "a", **kw))
    no_grasp = make_shapes_dataset(
        tmp_path / "n.zarr", task="loco_manip_deep", states=walking_states, **shapes
    )
    with pytest.raises(DatasetError, match="no 'grasp' step"):
        train(config(no_grasp, tmp_path / "b", **kw))
    assert not (tmp_path / "a").exists() and not (tmp_path / "b").exists()
    store, want = _grasp_store(tmp_path / "g.zarr")
    got = []
    original = DP3Planner.keypoint_goal_loss

    def spy(self, batch, rows, keypoint):
        now = self.config.n_obs_steps - 1
        for a, p, f in zip(
            batch["action"][:, now],
            batch["grasp_point"][:, now],
            batch["before_lift"][:, now],
            strict=True,
        ):
            got.append((tuple(np.round(a.numpy(), 6)), p.numpy(), bool(f > 0.5)))
        return original(self, batch, rows, keypoint)

    monkeypatch.setattr(DP3Planner, "keypoint_goal_loss", spy)
    run = train(config(store, tmp_path / "run", epochs=1, **kw))
    assert DP3Planner.from_pretrained(run / "policy").config.keypoint_target == "grasp"
    assert got and {held for *_, held in got} == {True, False}
    for action, point, held in got:
        seen, before = want[action]
        np.testing.assert_allclose(point, seen, atol=1e-5)
        assert held == before


@pytest.mark.parametrize("frame", ["keypoint", "keypoint_world"])
def test_the_keypoint_frames_plan_the_walk_from_the_grasp_point(tmp_path, monkeypatch, frame):
    """``goal_frame="keypoint"``: in the grasp (not a world-goal subtask) a window's current
    step is planned as its stance goal seen from the pelvis less the grasp point seen from
    there, with its yaw as recorded; in the carry as recorded. "keypoint_world": the command
    as recorded, that x, y beside it (0 in the carry), the flag. The trained policy samples
    finite commands."""
    from equivdp3 import geometry as tf
    from equivdp3.policy.goal_frame import GOAL_XY, GOAL_YAW, pelvis_planar

    store, want = _grasp_store(tmp_path / "g.zarr")
    over = {**TINY, "keypoint_goal_weight": 1.0, "keypoint_target": "grasp", "goal_frame": frame}
    beside = frame == "keypoint_world"
    got = []
    original = DP3Planner.planner_actions

    def spy(self, batch):
        planned = original(self, batch)
        if "point_cloud" in batch:  # a training batch, not the normaliser's pass
            now = self.config.action_start
            rows = (batch["action"][:, now], batch["state"][:, -1], planned[:, now])
            got.extend(zip(*rows, strict=True))
        return planned

    monkeypatch.setattr(DP3Planner, "planner_actions", spy)
    run = train(
        config(
            store, tmp_path / "run", epochs=1, encoder="equivdp3_attention", policy_overrides=over
        )
    )
    flags = {float(p[-1]) for *_, p in got}
    assert flags == {0.0, 1.0}
    for action, state, planned in got:
        seen, before = want[tuple(np.round(action.numpy(), 6))]
        assert float(planned[-1]) == (0.0 if before else 1.0)
        walk = planned[COMMAND_DIM:-1] if beside else planned[GOAL_XY]
        if beside:
            torch.testing.assert_close(planned[:COMMAND_DIM], action)
        if before:
            goal = tf.planar_in_frame(
                action[Command.BASE_GOAL].double().numpy(), pelvis_planar(state.double().numpy())
            )
            np.testing.assert_allclose(walk.numpy(), goal[:2] - seen, atol=1e-5)
            assert float(planned[GOAL_YAW]) == float(action[Command.BASE_GOAL][2])
        elif beside:
            assert not walk.any()
        else:
            torch.testing.assert_close(planned[:-1], action)
    planner = DP3Planner.from_pretrained(run / "policy")
    assert planner.config.goal_frame == frame
    rng = np.random.default_rng(0)
    obs = {"point_cloud": rng.normal(size=(64, 3)), "state": rng.normal(size=STATE_DIM)}
    chunk = planner.predict_action_chunk([obs] * planner.n_obs_steps)
    assert chunk.shape == (planner.n_action_steps, COMMAND_DIM) and np.isfinite(chunk).all()


def test_the_place_frame_trains_on_flags_from_the_carry_on(tmp_path, monkeypatch):
    """``wrist_frame="place"``: every window reaches the planner with ``place_frame`` flags
    that are 1 exactly from its episode's carry on, and the goals beside them; a stance task
    refuses the option before anything is written."""
    over = {**TINY, "keypoint_goal_weight": 1.0, "wrist_frame": "place"}
    kw = dict(encoder="equivdp3_attention", policy_overrides=over)
    stance = make_shapes_dataset(
        tmp_path / "g.zarr",
        n_episodes=8,
        length=40,
        action_dim=COMMAND_DIM,
        state_dim=STATE_DIM,
        task="loco_manip_stance",
    )
    with pytest.raises(TrainConfigError, match="wrist_frame"):
        train(config(stance, tmp_path / "a", **kw))
    assert not (tmp_path / "a").exists()
    store = make_shapes_dataset(
        tmp_path / "p.zarr", n_episodes=8, length=40, action_dim=COMMAND_DIM, task="pick_place"
    )
    seen = []
    original = DP3Planner.planner_actions

    def spy(self, batch):
        seen.append((batch["action"].clone(), batch["place_frame"].clone()))
        return original(self, batch)

    monkeypatch.setattr(DP3Planner, "planner_actions", spy)
    run = train(config(store, tmp_path / "run", epochs=1, **kw))
    assert DP3Planner.from_pretrained(run / "policy").config.wrist_frame == "place"
    root = zarr.open_group(str(store), mode="r")
    actions = root["data/action"][:]
    carry = np.zeros(len(actions), dtype=bool)  # the synthetic carry: each episode's 2nd half
    for end in root["meta/episode_ends"][:]:
        carry[end - 20 : end] = True
    rows = {tuple(np.round(a, 6)): c for a, c in zip(actions, carry, strict=True)}
    flags = [
        (rows[tuple(np.round(a, 6))], bool(f > 0.5))
        for actions_b, flags_b in seen
        for a, f in zip(
            actions_b.reshape(-1, COMMAND_DIM).numpy(), flags_b.reshape(-1), strict=True
        )
    ]
    assert flags and all(want == got for want, got in flags)
    assert {got for _, got in flags} == {True, False}


def test_the_keypoint_goal_loss_trains_on_stance_goals_with_the_world_flags(tmp_path, monkeypatch):
    """keypoint_goal_weight: the batches reach the auxiliary loss with each window's
    world-goal flags (so the carry's steps can be left out); a task without a stance goal
    refuses the option before anything is written."""
    commands = make_shapes_dataset(tmp_path / "c.zarr", n_episodes=8, action_dim=COMMAND_DIM)
    kw = dict(encoder="equivdp3_keypoints", policy_overrides={**TINY, "keypoint_goal_weight": 1.0})
    with pytest.raises(TrainConfigError, match="keypoint_goal_weight"):
        train(config(commands, tmp_path / "a", **kw))
    assert not (tmp_path / "a").exists()
    seen = []
    original = DP3Planner.keypoint_goal_loss

    def spy(self, batch, rows, keypoint):
        seen.append(batch["world_goal"][:, self.config.n_obs_steps - 1].clone())
        return original(self, batch, rows, keypoint)

    monkeypatch.setattr(DP3Planner, "keypoint_goal_loss", spy)
    goals = make_shapes_dataset(  # long enough for windows whose current step is the carry
        tmp_path / "g.zarr",
        n_episodes=8,
        length=40,
        action_dim=COMMAND_DIM,
        state_dim=STATE_DIM,
        task="loco_manip_stance",
    )
    run = train(config(goals, tmp_path / "run", epochs=1, **kw))
    assert DP3Planner.from_pretrained(run / "policy").config.keypoint_goal_weight == 1.0
    flags = torch.cat(seen)
    assert 0.0 < float(flags.mean()) < 1.0  # walks and carries both among the windows
