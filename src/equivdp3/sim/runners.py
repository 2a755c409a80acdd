"""Drive a policy through one episode: synchronously (as the paper's simulation) or with a
planner thread and a real-time 50 Hz control loop (the paper's Algorithm 2).

A policy is anything with ``reset()``, ``n_obs_steps`` (O), ``n_action_steps`` (A) and
``predict_action_chunk(history) -> (A, 23)``, the history holding the last O observations,
oldest first (docs/architecture.md). Each call is timed with ``time.perf_counter``.

Sync: the planner is called at control steps j = 0, A, 2A, ... on observations
j-O+1 .. j (at j < O-1 the oldest observation is repeated, as DP3 pads), and its A commands
are executed one per step. Clouds cost milliseconds, so observation j is captured with a
cloud only if it will feed a planner call: ``(A - j mod A) mod A < O``.

Threaded: the control loop owns the simulator (MuJoCo data is not thread-safe) and runs at
50 Hz against the wall clock. It pops the next command from a ring buffer, or holds the last
one and counts a *stall* when the buffer is empty. When no plan is in flight and at most
``lead_steps`` commands remain, it hands the last O cloud observations to the planner thread,
which appends its chunk to the buffer. With ``lead_steps = 0`` and a planner faster than one
control period this reproduces the sync schedule with no stall; a slower planner stalls for
about ``latency / 20 ms`` steps per chunk while the robot holds its last command.
"""

from __future__ import annotations

import queue
import threading
import time
from collections import deque
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from equivdp3.sim.exceptions import PolicyContractError
from equivdp3.spec import COMMAND_DIM, CONTROL_HZ, OBS_POINT_CLOUD, Policy

RUNNERS = ("sync", "threaded")

OnFrame = Callable[[int, Any, dict], Any]  # (step, env, obs) -> frame or None


@dataclass
class EpisodeResult:
    """What one episode produced; eval turns it into an ``equivdp3.records.EpisodeRecord``.

    ``frames`` holds whatever ``on_frame`` returned other than None (e.g. rendered images).
    """

    success: bool
    failure_reason: str | None
    subgoals: dict[str, int | None]
    length: int
    chunk_latency_ms: list[float]
    stalls: int
    clipped: int
    runner: str
    warnings: list[str] = field(default_factory=list)
    frames: list[Any] | None = None
    overruns: int = 0  # threaded: control periods that ran past their deadline (CPU too slow)
    end_stage: str | None = None  # the task's ``end_stage`` (failure taxonomy), where it has one


@dataclass(frozen=True)
class ThreadedConfig:
    """The threaded runner's clock and hand-over point.

    ``speedup`` runs the 50 Hz clock faster than the wall clock (2.0: one control period every
    10 ms); 1.0 is real time. ``lead_steps``: request the next plan when this many commands are
    still buffered (0: when the buffer runs dry, which never executes a stale command).
    ``join_timeout_s``: how long the end of an episode waits for a planner call in flight.
    """

    control_hz: float = float(CONTROL_HZ)
    speedup: float = 1.0
    lead_steps: int = 0
    join_timeout_s: float = 60.0

    def __post_init__(self) -> None:
        if not self.control_hz > 0:
            raise ValueError(f"ThreadedConfig.control_hz must be > 0, got {self.control_hz}")
        if not self.speedup > 0:
            raise ValueError(f"ThreadedConfig.speedup must be > 0, got {self.speedup}")
        if self.lead_steps < 0:
            raise ValueError(f"ThreadedConfig.lead_steps must be >= 0, got {self.lead_steps}")
        if not self.join_timeout_s > 0:
            raise ValueError(
                f"ThreadedConfig.join_timeout_s must be > 0, got {self.join_timeout_s}"
            )


def check_policy(policy) -> tuple[int, int]:
    """(n_obs_steps, n_action_steps) of a policy that follows the contract, else an error."""
    if not isinstance(policy, Policy):
        missing = [
            name
            for name in ("reset", "predict_action_chunk", "n_obs_steps", "n_action_steps")
            if not hasattr(policy, name)
        ]
        raise PolicyContractError(
            f"{type(policy).__name__} lacks {missing}; a policy needs reset(), n_obs_steps, "
            "n_action_steps and predict_action_chunk(history) (spec.Policy)"
        )
    n_obs, n_act = policy.n_obs_steps, policy.n_action_steps
    for name, value in (("n_obs_steps", n_obs), ("n_action_steps", n_act)):
        if not isinstance(value, int | np.integer) or value < 1:
            raise PolicyContractError(f"policy.{name} must be a positive int, got {value!r}")
    return int(n_obs), int(n_act)


def _check_chunk(chunk, n_act: int) -> np.ndarray:
    chunk = np.asarray(chunk, dtype=np.float64)
    if chunk.shape != (n_act, COMMAND_DIM):
        raise PolicyContractError(
            f"predict_action_chunk returned shape {chunk.shape}, expected "
            f"(n_action_steps, {COMMAND_DIM}) = ({n_act}, {COMMAND_DIM})"
        )
    return chunk


def _copy_obs(obs: dict) -> dict:
    return {k: (np.array(v) if isinstance(v, np.ndarray) else v) for k, v in obs.items()}


def _padded(history: deque, n_obs: int) -> list[dict]:
    items = list(history)
    if not items:
        raise PolicyContractError("no observation with a point cloud to plan from")
    missing = [i for i, o in enumerate(items) if o.get(OBS_POINT_CLOUD) is None]
    if missing:
        raise PolicyContractError(
            f"observations {missing} of the planner's history carry no point cloud; the env "
            "must return one when step(..., capture_cloud=True) or reset() is called"
        )
    return [items[0]] * (n_obs - len(items)) + items


def needs_cloud(j: int, n_obs: int, n_act: int) -> bool:
    """Observation j feeds the planner call at the next multiple of A if it is among its last
    O observations."""
    return (n_act - j % n_act) % n_act < n_obs


class _Episode:
    """Bookkeeping shared by both runners: step the env, collect info, call on_frame."""

    def __init__(self, env, seed: int, max_steps: int | None, on_frame: OnFrame | None) -> None:
        self.env = env
        self.max_steps = env.max_steps if max_steps is None else int(max_steps)
        if self.max_steps < 1:
            raise ValueError(f"max_steps must be >= 1, got {self.max_steps}")
        self.on_frame = on_frame
        self.frames: list[Any] | None = [] if on_frame is not None else None
        self.clipped = 0
        self.warnings: dict[str, None] = {}
        self.obs, self.info = env.reset(seed=seed)
        self.length = 0
        self.done = False
        self._record(self.info)
        self._frame()

    def _record(self, info: dict) -> None:
        self.clipped += int(info.get("clipped", 0) or 0)
        for w in info.get("warnings", ()) or ():
            self.warnings.setdefault(str(w), None)

    def _frame(self) -> None:
        if self.on_frame is not None:
            frame = self.on_frame(self.length, self.env, self.obs)
            if frame is not None:
                self.frames.append(frame)

    def step(self, command: np.ndarray, capture_cloud: bool) -> None:
        self.obs, _, terminated, truncated, self.info = self.env.step(
            command, capture_cloud=capture_cloud
        )
        self.length += 1
        self._record(self.info)
        self._frame()
        self.done = bool(terminated or truncated) or self.length >= self.max_steps

    def result(
        self, runner: str, latencies: list[float], stalls: int, overruns: int = 0
    ) -> EpisodeResult:
        success = bool(self.info.get("success", False))
        reason = self.info.get("failure_reason")
        if not success and reason is None:
            reason = "timeout"  # stopped at max_steps before the env decided
        return EpisodeResult(
            success=success,
            failure_reason=None if success else reason,
            subgoals=dict(self.info.get("subgoals", {})),
            length=self.length,
            chunk_latency_ms=latencies,
            stalls=stalls,
            clipped=self.clipped,
            runner=runner,
            warnings=list(self.warnings),
            frames=self.frames,
            overruns=overruns,
            end_stage=self.env.end_stage(self.info) if hasattr(self.env, "end_stage") else None,
        )


def _timed_plan(policy, history: list[dict], n_act: int) -> tuple[np.ndarray, float]:
    start = time.perf_counter()
    chunk = policy.predict_action_chunk(history)
    elapsed_ms = (time.perf_counter() - start) * 1e3
    return _check_chunk(chunk, n_act), elapsed_ms


def run_sync(env, policy, seed: int, max_steps: int | None = None, on_frame=None) -> EpisodeResult:
    """One planner call per A control steps, interleaved in one thread (the paper's simulation)."""
    n_obs, n_act = check_policy(policy)
    policy.reset()
    ep = _Episode(env, seed, max_steps, on_frame)
    history: deque = deque([_copy_obs(ep.obs)], maxlen=n_obs)
    latencies: list[float] = []
    while not ep.done:
        chunk, ms = _timed_plan(policy, _padded(history, n_obs), n_act)
        latencies.append(ms)
        for command in chunk:
            ep.step(command, capture_cloud=needs_cloud(ep.length + 1, n_obs, n_act))
            if needs_cloud(ep.length, n_obs, n_act):
                history.append(_copy_obs(ep.obs))
            if ep.done:
                break
    return ep.result("sync", latencies, stalls=0)


class _PlannerThread(threading.Thread):
    """Algorithm 2's high-level thread: plan on each handed-over history, append the chunk."""

    def __init__(self, policy, n_act: int, ring: deque, lock: threading.Lock) -> None:
        super().__init__(name="equivdp3-planner", daemon=True)
        self.policy, self.n_act, self.ring, self.lock = policy, n_act, ring, lock
        self.requests: queue.Queue = queue.Queue()
        self.latencies: list[float] = []
        self.in_flight = threading.Event()
        self.chunk_ready = threading.Event()
        self.error: BaseException | None = None

    def request(self, history: list[dict]) -> None:
        self.in_flight.set()
        self.chunk_ready.clear()
        self.requests.put(history)

    def stop(self) -> None:
        self.requests.put(None)

    def run(self) -> None:
        while (history := self.requests.get()) is not None:
            try:
                chunk, ms = _timed_plan(self.policy, history, self.n_act)
            except BaseException as exc:  # re-raised in the control thread
                self.error = exc
                self.in_flight.clear()
                self.chunk_ready.set()
                return
            with self.lock:  # the control loop reads ring and in_flight under this lock
                self.ring.extend(chunk)
                self.latencies.append(ms)
                self.in_flight.clear()
            self.chunk_ready.set()


def run_threaded(
    env,
    policy,
    seed: int,
    max_steps: int | None = None,
    on_frame=None,
    config: ThreadedConfig | None = None,
) -> EpisodeResult:
    """Planner thread + wall-clock-paced control loop with a ring buffer (Algorithm 2)."""
    config = config or ThreadedConfig()
    n_obs, n_act = check_policy(policy)
    policy.reset()
    ep = _Episode(env, seed, max_steps, on_frame)
    lock = threading.Lock()
    ring: deque = deque(maxlen=n_act + config.lead_steps)
    planner = _PlannerThread(policy, n_act, ring, lock)
    history: deque = deque([_copy_obs(ep.obs)], maxlen=n_obs)
    period = 1.0 / (config.control_hz * config.speedup)
    stalls = overruns = 0
    planner.start()
    try:
        planner.request(_padded(history, n_obs))
        planner.chunk_ready.wait()  # the robot cannot act before its first command
        _raise_planner_error(planner)
        last_command: np.ndarray | None = None
        next_tick = time.perf_counter()
        while not ep.done:
            _raise_planner_error(planner)
            with lock:
                command = ring.popleft() if ring else None
                remaining = len(ring)
                idle = not planner.in_flight.is_set()
            if command is None:
                stalls += 1
                command = last_command
            last_command = command
            # capture clouds on the last O steps before the hand-over
            capture = idle and remaining <= config.lead_steps + n_obs - 1
            ep.step(command, capture_cloud=capture)
            if capture:
                history.append(_copy_obs(ep.obs))
            if idle and remaining <= config.lead_steps and not ep.done:
                planner.request(_padded(history, n_obs))
            next_tick += period
            delay = next_tick - time.perf_counter()
            if delay > 0:
                time.sleep(delay)
            else:  # behind: do not catch up in a burst; let the planner thread take the GIL
                overruns += 1
                next_tick = time.perf_counter()
                time.sleep(0)
    finally:
        planner.stop()
        planner.join(config.join_timeout_s)
    _raise_planner_error(planner)
    if planner.is_alive():
        ep.warnings.setdefault(
            f"runner: the planner thread was still busy {config.join_timeout_s} s after the "
            "episode ended (daemon thread left running)",
            None,
        )
    with lock:
        latencies = list(planner.latencies)
    return ep.result("threaded", latencies, stalls, overruns)


def _raise_planner_error(planner: _PlannerThread) -> None:
    if planner.error is not None:
        raise planner.error


def run_episode(
    env,
    policy,
    seed: int,
    runner: str = "sync",
    max_steps: int | None = None,
    on_frame: OnFrame | None = None,
    threaded: ThreadedConfig | None = None,
) -> EpisodeResult:
    """Run one seeded episode of ``env`` under ``policy`` with the named runner."""
    if runner == "sync":
        return run_sync(env, policy, seed, max_steps, on_frame)
    if runner == "threaded":
        return run_threaded(env, policy, seed, max_steps, on_frame, threaded)
    raise ValueError(f"runner must be one of {RUNNERS}, got {runner!r}")
