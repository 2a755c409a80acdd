"""Roll a policy out in an env and record its episodes into the planner's zarr store.

One frame per control step t holds what the policy saw and did: the observation before the
command (cloud (1024, 3), state (28,)), the command (23,), and privileged extras that
MimicGen needs to re-target a source demo (docs/reference.md, "MimicGen re-targeting"):

    <frame>_pose  (7,)  world pose (x, y, z, qw, qx, qy, qz) of every ``world_T_<frame>`` in
                        env.privileged(): Task 2 box, box_upright (the gravity-aligned box
                        frame the expert and MimicGen use), bin, pelvis, torso, wrists
    wrist_targets (14,) the commanded left, right wrist poses in the pelvis frame
    subtask       ()    index into ``SUBTASKS`` of the expert segment that produced the step

Episode meta: seed, success, failure reason, subgoals, length, ``subtask_ends`` (for each
subtask the frame index where it ends, exclusive: subtask k covers frames
[ends[k-1], ends[k])), ``subtask_frames`` (the object frame each subtask's targets follow:
``box_upright`` or ``bin`` in Task 2), the expert's ``segment_log`` (name, subtask, first
and last step of each segment) and the task's per-episode draws.

The env and the policy come from the caller (``sim`` never imports ``experts``).
"""

from __future__ import annotations

import time
from collections import Counter
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from equivdp3 import geometry as tf
from equivdp3.spec import Command

SUBTASKS = ("approach", "grasp", "lift", "carry", "place")
COMMAND_EXTRAS = ("wrist_targets", "subtask")


def pose_frames(privileged: dict[str, Any]) -> list[str]:
    """The frames whose world poses are recorded: every ``world_T_<frame>`` key."""
    return sorted(k.removeprefix("world_T_") for k in privileged if k.startswith("world_T_"))


def extra_keys(privileged: dict[str, Any]) -> tuple[str, ...]:
    return (*[f"{f}_pose" for f in pose_frames(privileged)], *COMMAND_EXTRAS)


@dataclass
class Rollout:
    """One episode: per-step arrays (T frames) and its outcome."""

    seed: int
    success: bool
    failure_reason: str | None
    subgoals: dict[str, int | None]
    length: int
    point_cloud: np.ndarray | None  # (T, N, 3) when every step captured a cloud
    state: np.ndarray
    action: np.ndarray
    extras: dict[str, np.ndarray]
    meta: dict[str, Any] = field(default_factory=dict)
    wall_s: float = 0.0
    cpu_s: float = 0.0  # this process's CPU time (the machine may be shared)
    clouds: int = 0


def _pose(world_T: np.ndarray) -> np.ndarray:
    return tf.T_to_pose(world_T)


def rollout(
    env,
    policy,
    seed: int,
    *,
    cloud_every: int = 1,
    max_steps: int | None = None,
    record_extras: bool = True,
    settle_steps: int | None = None,
) -> Rollout:
    """Run ``policy`` (policy contract) for one seeded episode.

    ``cloud_every`` = 1 captures a cloud at every step (recording); 8 captures one per planner
    call (the planner's rate), which is what a real-time-factor measurement should include.
    ``record_extras`` = False skips the privileged per-step extras (rate measurements).
    ``settle_steps``: for an env that does not end at success (``end_on_success=False``,
    recording), stop once the policy is ``done`` and the success check passes, or
    ``settle_steps`` steps after it is done; its outcome is the status at that step.
    """
    if cloud_every < 1:
        raise ValueError(f"cloud_every must be >= 1, got {cloud_every}")
    t0, c0 = time.perf_counter(), time.process_time()
    policy.reset()
    obs, info = env.reset(seed=seed, capture_cloud=True)
    clouds = [obs["point_cloud"]]
    states, actions = [], []
    frames = pose_frames(env.privileged())
    extras: dict[str, list] = {k: [] for k in extra_keys(env.privileged())}
    limit = env.max_steps if max_steps is None else max_steps
    subtask_of = {name: i for i, name in enumerate(SUBTASKS)}
    steps = 0
    n_clouds = 1
    since_done = 0
    while steps < limit:
        priv = env.privileged() if record_extras else None
        action = np.asarray(policy.select_action(obs), dtype=np.float64)
        states.append(obs["state"])
        actions.append(action)
        if record_extras:
            for frame in frames:
                extras[f"{frame}_pose"].append(_pose(priv[f"world_T_{frame}"]))
            extras["wrist_targets"].append(
                np.concatenate([action[Command.LEFT_WRIST], action[Command.RIGHT_WRIST]])
            )
            log = getattr(policy, "segment_log", None)
            extras["subtask"].append(float(subtask_of.get(log[-1][1], -1)) if log else -1.0)
        capture = (steps + 1) % cloud_every == 0
        obs, _, terminated, truncated, info = env.step(action, capture_cloud=capture)
        steps += 1
        if capture:
            n_clouds += 1
        if terminated or truncated:
            break
        if settle_steps is not None and getattr(policy, "done", False):
            if info["success"] or since_done >= settle_steps:
                break
            since_done += 1
        clouds.append(obs["point_cloud"])
    point_cloud = None
    if cloud_every == 1:
        point_cloud = np.stack(clouds[:steps]).astype(np.float32)
    ends = {}
    if hasattr(policy, "subtask_ends"):
        ends = {k: min(int(v), steps) for k, v in policy.subtask_ends.items()}
    meta = {
        "seed": int(seed),
        "success": bool(info["success"]),
        "failure_reason": info["failure_reason"],
        "subgoals": info["subgoals"],
        "length": steps,
        "subtask_ends": ends,
        "subtask_frames": dict(getattr(policy, "subtask_frames", {})),
        "segment_log": [list(s) for s in getattr(policy, "segment_log", [])],
        "episode": env.episode_meta,
    }
    return Rollout(
        seed=int(seed),
        success=bool(info["success"]),
        failure_reason=info["failure_reason"],
        subgoals=dict(info["subgoals"]),
        length=steps,
        point_cloud=point_cloud,
        state=np.stack(states).astype(np.float32),
        action=np.stack(actions).astype(np.float32),
        extras={k: np.asarray(v, dtype=np.float32) for k, v in extras.items()},
        meta=meta,
        wall_s=time.perf_counter() - t0,
        cpu_s=time.process_time() - c0,
        clouds=n_clouds,
    )


@dataclass
class RecordSummary:
    path: str
    attempts: int
    kept: int  # recorded by this call
    total: int  # episodes in the store now
    failure_reasons: dict[str, int]
    wall_s: float

    def lines(self) -> list[str]:
        rate = self.kept / self.attempts if self.attempts else 0.0
        return [
            f"recorded {self.kept} episodes into {self.path} from {self.attempts} attempts "
            f"({100 * rate:.1f}% kept) in {self.wall_s:.1f} s; the store holds {self.total}",
            f"failure reasons: {self.failure_reasons or 'none'}",
        ]


def record_episodes(
    path: str | Path,
    env,
    make_policy: Callable[[Any], Any],
    seeds: Iterable[int],
    n_episodes: int,
    *,
    generator: str,
    keep_failures: bool = False,
    progress: Callable[[Rollout], None] | None = None,
    settle_steps: int | None = None,
) -> RecordSummary:
    """Record up to ``n_episodes`` successful episodes (all, with ``keep_failures``) from the
    given seeds into a DP3-layout store; reopening a store resumes (seeds already in it are
    skipped)."""
    from equivdp3.data.schema import root_attrs
    from equivdp3.data.store import DatasetWriter, ReplayDataset

    path = Path(path)
    done_seeds: set[int] = set()
    if path.exists():
        done_seeds = {int(m["seed"]) for m in ReplayDataset.open(path).episode_meta}
    seeds_list = [int(s) for s in seeds]
    attrs = root_attrs(env.task, env.condition, generator, seeds_list, subtasks=list(SUBTASKS))
    env.reset(seed=seeds_list[0] if seeds_list else 0, capture_cloud=False)
    keys = extra_keys(env.privileged())
    writer = DatasetWriter(path, attrs=attrs, extra_keys=keys)
    start = writer.n_episodes
    t0 = time.perf_counter()
    attempts, reasons = 0, Counter()
    for seed in seeds_list:
        if writer.n_episodes >= n_episodes:
            break
        if seed in done_seeds:
            continue
        policy = make_policy(env)
        result = rollout(env, policy, seed, cloud_every=1, settle_steps=settle_steps)
        attempts += 1
        if progress is not None:
            progress(result)
        if not result.success:
            reasons[result.failure_reason or "unknown"] += 1
            if not keep_failures:
                continue
        writer.add_episode(
            result.point_cloud, result.state, result.action, result.meta, result.extras
        )
    writer.close()
    kept = writer.n_episodes - start
    return RecordSummary(
        str(path), attempts, kept, writer.n_episodes, dict(reasons), time.perf_counter() - t0
    )
