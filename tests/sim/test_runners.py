"""The sync and threaded runners on the real pick-and-place env with a small real policy."""

from __future__ import annotations

import threading
import time

import numpy as np
import pytest

pytest.importorskip("mujoco")

from equivdp3.sim import make  # noqa: E402
from equivdp3.sim.exceptions import PolicyContractError  # noqa: E402
from equivdp3.sim.runners import ThreadedConfig, run_episode  # noqa: E402
from equivdp3.spec import COMMAND_DIM, Command, State  # noqa: E402


class HoldStill:
    """Commands the observed wrist poses back (hands open, no base motion): "hold still".
    Records every history it planned from."""

    def __init__(self, n_obs_steps: int = 2, n_action_steps: int = 8, delay_s: float = 0.0):
        self.n_obs_steps, self.n_action_steps, self.delay_s = n_obs_steps, n_action_steps, delay_s
        self.histories: list[list[dict]] = []

    def reset(self) -> None:
        self.histories = []

    def _command(self, obs: dict) -> np.ndarray:
        state = obs["state"]
        cmd = np.zeros(COMMAND_DIM)
        cmd[Command.LEFT_WRIST_POS] = state[State.LEFT_WRIST_POS]
        cmd[Command.LEFT_WRIST_QUAT] = state[State.LEFT_WRIST_QUAT]
        cmd[Command.RIGHT_WRIST_POS] = state[State.RIGHT_WRIST_POS]
        cmd[Command.RIGHT_WRIST_QUAT] = state[State.RIGHT_WRIST_QUAT]
        cmd[Command.BASE_HEIGHT] = state[State.BASE_POS][2]
        return cmd

    def predict_action_chunk(self, history: list[dict]) -> np.ndarray:
        self.histories.append(history)
        if self.delay_s:
            time.sleep(self.delay_s)
        return np.tile(self._command(history[-1]), (self.n_action_steps, 1))

    def select_action(self, obs: dict) -> np.ndarray:
        return self._command(obs)


class WrongShape(HoldStill):
    def predict_action_chunk(self, history):
        return np.zeros((3, COMMAND_DIM))


class Recorder:
    """The real env, recording what the runner asked of it."""

    def __init__(self, env):
        self.env = env
        self.max_steps = env.max_steps
        self.capture_flags: list[bool] = []
        self.commands: list[np.ndarray] = []
        self.observations: list[dict] = []

    def reset(self, seed):
        self.capture_flags, self.commands = [], []
        obs, info = self.env.reset(seed=seed)
        self.observations = [obs]
        return obs, info

    def step(self, command, capture_cloud=True):
        self.capture_flags.append(capture_cloud)
        self.commands.append(np.array(command))
        out = self.env.step(command, capture_cloud=capture_cloud)
        self.observations.append(out[0])
        return out


@pytest.fixture(scope="module")
def env():
    return Recorder(make("pick_place"))


def test_sync_plans_every_8_steps_on_the_last_two_observations(env):
    policy = HoldStill()
    result = run_episode(env, policy, seed=3, runner="sync", max_steps=20)
    assert result.length == 20 and len(env.commands) == 20
    assert len(result.chunk_latency_ms) == 3 == len(policy.histories)
    assert not result.success and result.failure_reason == "timeout"
    assert result.stalls == 0 and result.runner == "sync"
    assert set(result.subgoals) == {"pick", "place"}
    # clouds only for observations that feed a planner call: j = 7, 8, 15, 16 (j = step index + 1)
    captured = [j + 1 for j, flag in enumerate(env.capture_flags) if flag]
    assert captured == [7, 8, 15, 16]
    first, second, third = policy.histories
    np.testing.assert_array_equal(first[0]["state"], first[1]["state"])  # padded with obs 0
    for history, (a, b) in ((second, (7, 8)), (third, (15, 16))):
        for obs, j in zip(history, (a, b), strict=True):
            assert obs["point_cloud"].shape == (1024, 3)
            np.testing.assert_array_equal(obs["state"], env.observations[j]["state"])
            np.testing.assert_array_equal(obs["point_cloud"], env.observations[j]["point_cloud"])


def test_sync_is_deterministic_for_a_seed(env):
    a, b = HoldStill(), HoldStill()
    run_episode(env, a, seed=5, max_steps=9)
    commands_a = np.array(env.commands)
    run_episode(env, b, seed=5, max_steps=9)
    np.testing.assert_array_equal(commands_a, np.array(env.commands))
    for ha, hb in zip(a.histories, b.histories, strict=True):
        for oa, ob in zip(ha, hb, strict=True):
            np.testing.assert_array_equal(oa["point_cloud"], ob["point_cloud"])


def test_on_frame_collects_non_none_returns(env):
    result = run_episode(
        env,
        HoldStill(),
        seed=0,
        max_steps=10,
        on_frame=lambda step, e, obs: step if step % 4 == 0 else None,
    )
    assert result.frames == [0, 4, 8]


def test_threaded_fast_planner_keeps_the_sync_schedule(env):
    policy = HoldStill()
    start = time.perf_counter()
    result = run_episode(
        env, policy, seed=3, runner="threaded", max_steps=24, threaded=ThreadedConfig(speedup=1.0)
    )
    wall = time.perf_counter() - start
    assert result.length == 24 and result.runner == "threaded"
    # a sub-millisecond planner only stalls the loop when the CPU is too busy to keep 50 Hz
    assert result.stalls <= result.overruns + 1
    assert len(result.chunk_latency_ms) == len(policy.histories) >= 3
    assert wall >= 24 * 0.02 * 0.9  # paced by the 50 Hz clock
    captured = [j + 1 for j, flag in enumerate(env.capture_flags) if flag]
    assert captured[:2] == [7, 8]  # the first chunk runs out at step 8, as in the sync runner
    if result.stalls == 0:
        assert captured == [7, 8, 15, 16, 23, 24]
    assert not [t for t in threading.enumerate() if t.name == "equivdp3-planner"]


def test_threaded_slow_planner_stalls_and_holds_the_last_command(env):
    policy = HoldStill(delay_s=0.15)  # 7.5 control periods
    result = run_episode(env, policy, seed=3, runner="threaded", max_steps=30)
    assert result.length == 30
    assert result.stalls >= 3
    assert all(ms >= 145 for ms in result.chunk_latency_ms)
    commands = np.array(env.commands)
    # the first chunk is 8 identical commands, the stalls after it repeat the 8th
    np.testing.assert_array_equal(commands[8], commands[7])
    assert not [t for t in threading.enumerate() if t.name == "equivdp3-planner"]


def test_contract_violations_are_named_errors(env):
    with pytest.raises(PolicyContractError, match="predict_action_chunk"):
        run_episode(env, object(), seed=0, max_steps=2)
    with pytest.raises(PolicyContractError, match=r"\(8, 23\)"):
        run_episode(env, WrongShape(), seed=0, max_steps=2)
    with pytest.raises(PolicyContractError, match=r"\(8, 23\)"):
        run_episode(env, WrongShape(), seed=0, runner="threaded", max_steps=2)
    assert not [t for t in threading.enumerate() if t.name == "equivdp3-planner"]
    with pytest.raises(ValueError, match="runner"):
        run_episode(env, HoldStill(), seed=0, runner="async")
