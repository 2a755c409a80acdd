"""The env base class through Task 2: API shapes, holding still, seeding, bad commands."""

import numpy as np
import pytest

from equivdp3.sim.exceptions import EpisodeNotStarted, UnknownCondition, UnknownTask
from equivdp3.spec import COMMAND_DIM, STATE_DIM, Command, State

pytest.importorskip("mujoco")
from equivdp3 import sim  # noqa: E402


@pytest.fixture(scope="module")
def env():
    return sim.make("pick_place", condition="id")


def test_reset_shapes(env):
    obs, info = env.reset(seed=3)
    assert obs["state"].shape == (STATE_DIM,) and obs["state"].dtype == np.float32
    assert obs["point_cloud"].shape == (1024, 3) and obs["point_cloud"].dtype == np.float32
    assert np.isfinite(obs["point_cloud"]).all()
    assert info["success"] is False and info["failure_reason"] is None
    assert info["subgoals"] == {"pick": None, "place": None}
    for sl in (State.RIGHT_WRIST_QUAT, State.LEFT_WRIST_QUAT, State.BODY_QUAT, State.BASE_QUAT):
        q = obs["state"][sl]
        assert abs(np.linalg.norm(q) - 1) < 1e-5 and q[0] >= 0
    obs, info = env.reset(seed=3, capture_cloud=False)
    assert obs["point_cloud"] is None


def test_holding_observed_wrists_keeps_arms_still(env):
    obs, _ = env.reset(seed=0, capture_cloud=False)
    state0 = obs["state"].copy()
    cmd = np.zeros(COMMAND_DIM)
    cmd[Command.LEFT_WRIST_POS] = state0[State.LEFT_WRIST_POS]
    cmd[Command.LEFT_WRIST_QUAT] = state0[State.LEFT_WRIST_QUAT]
    cmd[Command.RIGHT_WRIST_POS] = state0[State.RIGHT_WRIST_POS]
    cmd[Command.RIGHT_WRIST_QUAT] = state0[State.RIGHT_WRIST_QUAT]
    cmd[Command.BASE_HEIGHT] = 0.793
    for _ in range(50):
        obs, _, terminated, truncated, info = env.step(cmd, capture_cloud=False)
        assert not terminated and not truncated and info["clipped"] == 0
        cmd[Command.LEFT_WRIST] = obs["state"][
            State.LEFT_WRIST_POS.start : State.LEFT_WRIST_QUAT.stop
        ]
        cmd[Command.RIGHT_WRIST] = obs["state"][
            State.RIGHT_WRIST_POS.start : State.RIGHT_WRIST_QUAT.stop
        ]
    assert np.abs(obs["state"] - state0).max() < 2e-3


def test_same_seed_same_episode(env):
    env.reset(seed=11, capture_cloud=False)
    box_a = env.privileged()["world_T_box"]
    env.reset(seed=12, capture_cloud=False)
    box_b = env.privileged()["world_T_box"]
    env.reset(seed=11, capture_cloud=False)
    np.testing.assert_array_equal(env.privileged()["world_T_box"], box_a)
    assert np.abs(box_a - box_b).max() > 1e-4


@pytest.mark.fault("simulation", "bad command", "named error")
@pytest.mark.parametrize(
    "bad",
    [np.full(COMMAND_DIM, np.nan), np.zeros(5), np.zeros(COMMAND_DIM), "not numbers"],
    ids=["nan", "shape", "zero-quat", "text"],
)
def test_bad_command_ends_episode(env, bad):
    env.reset(seed=0, capture_cloud=False)
    obs, reward, terminated, truncated, info = env.step(bad, capture_cloud=False)
    assert terminated and not truncated and reward == 0.0
    assert info["failure_reason"] == "bad_command" and info["warnings"]
    assert np.isfinite(obs["state"]).all()


def test_out_of_range_entries_are_clipped(env):
    env.reset(seed=0, capture_cloud=False)
    cmd = env.hold_command()
    cmd[Command.RIGHT_HAND] = 3.0
    cmd[Command.LEFT_WRIST_POS] = [5.0, 0.2, 0.0]
    cmd[Command.TORSO_RPY] = [0.0, 2.0, 0.0]
    obs, _, terminated, _, info = env.step(cmd, capture_cloud=False)
    assert info["clipped"] == 3 and not terminated
    assert np.isfinite(obs["state"]).all()


def test_step_before_reset_and_unknown_names():
    with pytest.raises(UnknownTask):
        sim.make("juggling")
    with pytest.raises(UnknownCondition):
        sim.make("pick_place", condition="sideways")


def test_conditions_change_what_they_claim():
    ood = sim.make("pick_place", condition="ood")
    with pytest.raises(EpisodeNotStarted):
        ood.step(np.zeros(COMMAND_DIM))
    cfg = ood.task_config
    for seed in range(5):
        ood.reset(seed=seed, capture_cloud=False)
        yaw = ood.episode_meta["box_start"][3]
        assert cfg.box_yaw_ood[0] <= abs(yaw) <= cfg.box_yaw_ood[1]
        assert not np.allclose(ood.episode_conditions.light_scale, 1.0)
    cam = sim.make("pick_place", condition="camera")
    idd = sim.make("pick_place", condition="id")
    obs_cam, _ = cam.reset(seed=4)
    obs_id, _ = idd.reset(seed=4)
    p = cam.episode_conditions.camera
    assert p is not None
    np.testing.assert_allclose(obs_cam["point_cloud"], p.apply(obs_id["point_cloud"]), atol=1e-4)
    np.testing.assert_array_equal(obs_cam["state"], obs_id["state"])


def test_render_gives_rgb_frame(env):
    env.reset(seed=0, capture_cloud=False)
    frame = env.render()
    assert frame.shape == (*env.config.render_size, 3) and frame.dtype == np.uint8
    assert frame.std() > 5  # not a blank image


def test_waist_follows_torso_command_and_wrists_stay_in_pelvis_frame(env):
    from equivdp3.robot import g1

    obs, _ = env.reset(seed=0, capture_cloud=False)
    state0 = obs["state"].copy()
    cmd = env.hold_command()
    cmd[Command.TORSO_RPY] = [0.05, 0.1, 0.2]
    for _ in range(75):
        obs, _, terminated, _, info = env.step(cmd, capture_cloud=False)
        assert not terminated and info["clipped"] == 0
    q = env.privileged()["q_joints"]
    np.testing.assert_allclose(q[g1.WAIST], [0.2, 0.05, 0.1], atol=0.01)  # yaw, roll, pitch
    wrists = np.r_[State.RIGHT_WRIST_POS.start : State.LEFT_WRIST_QUAT.stop]
    assert np.abs(obs["state"][wrists] - state0[wrists]).max() < 3e-3  # re-expressed targets
    assert np.abs(obs["state"][State.BODY_QUAT] - state0[State.BODY_QUAT]).max() > 0.05
