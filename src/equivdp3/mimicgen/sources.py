"""Source demonstrations: recorded expert episodes with the privileged poses re-targeting needs.

A source holds, per control step ``t`` (the observation before command ``t``): the command
(23, pelvis-frame wrist targets), the pelvis world pose (from the state's ``BASE_POS`` /
``BASE_QUAT``) and the world poses of the reference objects (``world_T_box_upright``,
``world_T_bin``), plus its subtask spans (annotation.py). Only the object poses at subtask
starts and the pelvis poses are used; the clouds of the source store are not read.

Source stores are written by ``equivdp3 record`` (sim/record.py): per-step object poses as
extra arrays ``data/world_T_<frame>`` (T, 4, 4) or ``data/<frame>_pose`` (T, 7: xyz + wxyz),
and each episode's expert ``segment_log`` in ``episode_meta``.
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from equivdp3.geometry import pose_to_T
from equivdp3.mimicgen import retarget as rt
from equivdp3.mimicgen.annotation import SubtaskSpan, SubtaskSpec, annotate, subtasks_for
from equivdp3.mimicgen.exceptions import SourceError
from equivdp3.spec import COMMAND_DIM, STATE_DIM


@dataclass(frozen=True)
class SourceDemo:
    """One annotated source episode (arrays indexed by control step)."""

    name: str
    commands: np.ndarray  # (T, 23)
    world_T_pelvis: np.ndarray  # (T, 4, 4)
    world_T_objects: dict[str, np.ndarray]  # frame -> (T, 4, 4)
    spans: tuple[SubtaskSpan, ...]
    meta: dict = field(default_factory=dict)

    def __post_init__(self) -> None:
        t = len(self.commands)
        if self.commands.shape != (t, COMMAND_DIM) or t == 0:
            raise SourceError(
                f"source {self.name}: commands must be (T, 23), got {self.commands.shape}"
            )
        if self.world_T_pelvis.shape != (t, 4, 4):
            raise SourceError(f"source {self.name}: world_T_pelvis must be ({t}, 4, 4)")
        for frame, poses in self.world_T_objects.items():
            if poses.shape != (t, 4, 4):
                raise SourceError(f"source {self.name}: world_T_{frame} must be ({t}, 4, 4)")

    @property
    def n_steps(self) -> int:
        return len(self.commands)

    def span(self, subtask: str) -> SubtaskSpan:
        for span in self.spans:
            if span.spec.name == subtask:
                return span
        raise SourceError(f"source {self.name} has no subtask {subtask!r}")

    def frame_pose(self, frame: str, step: int) -> np.ndarray:
        """``world_T_<frame>`` at ``step`` (``pelvis``: the pelvis pose)."""
        if frame == "pelvis":
            return self.world_T_pelvis[step]
        if frame not in self.world_T_objects:
            raise SourceError(
                f"source {self.name} lacks the poses of {frame!r} (has "
                f"{sorted(self.world_T_objects)}); record sources with the privileged poses"
            )
        return self.world_T_objects[frame][step]


def source_from_arrays(
    name: str,
    commands: np.ndarray,
    states: np.ndarray,
    world_T_objects: dict[str, np.ndarray],
    segment_log: list,
    specs: tuple[SubtaskSpec, ...],
    meta: dict | None = None,
) -> SourceDemo:
    """Build and annotate a source from per-step arrays (what a recorder holds)."""
    commands = np.asarray(commands, dtype=np.float64)
    states = np.asarray(states, dtype=np.float64)
    if states.shape != (len(commands), STATE_DIM):
        raise SourceError(
            f"source {name}: states must be ({len(commands)}, 28), got {states.shape}"
        )
    objects = {k: np.asarray(v, dtype=np.float64) for k, v in world_T_objects.items()}
    return SourceDemo(
        name=name,
        commands=commands,
        world_T_pelvis=rt.world_T_pelvis_from_state(states),
        world_T_objects=objects,
        spans=annotate(segment_log, len(commands), specs),
        meta=dict(meta or {}),
    )


def source_from_rollout(name: str, rollout, task: str) -> SourceDemo:
    """A source from an in-memory ``sim.record.rollout`` (no store; clouds not needed)."""
    specs = subtasks_for(task)
    frames = {spec.frame for spec in specs} - {"pelvis"}
    missing = sorted(f for f in frames if f"{f}_pose" not in rollout.extras)
    if missing or not rollout.success:
        raise SourceError(
            f"source {name}: needs a successful rollout with the privileged extras "
            f"(success {rollout.success}, missing poses {missing})"
        )
    objects = {f: pose_to_T(rollout.extras[f"{f}_pose"]) for f in frames}
    return source_from_arrays(
        name,
        rollout.action,
        rollout.state,
        objects,
        rollout.meta["segment_log"],
        specs,
        meta={"seed": rollout.seed},
    )


def _object_arrays(ds, frames: set[str], start: int, stop: int) -> dict[str, np.ndarray]:
    out = {}
    for frame in sorted(frames):
        if f"world_T_{frame}" in ds.extra_keys:
            out[frame] = ds.array(f"world_T_{frame}", start, stop).astype(np.float64)
        elif f"{frame}_pose" in ds.extra_keys:
            out[frame] = pose_to_T(ds.array(f"{frame}_pose", start, stop))
        else:
            raise SourceError(
                f"{ds.path} holds no poses of {frame!r} (extra arrays: {list(ds.extra_keys)}); "
                f"expected data/world_T_{frame} (T, 4, 4) or data/{frame}_pose (T, 7): record "
                "the sources with `equivdp3 record` (privileged extras)"
            )
    return out


def load_sources(path: str | os.PathLike, task: str) -> list[SourceDemo]:
    """Every successful episode of a source store, annotated for ``task``."""
    from equivdp3.data import DatasetError, ReplayDataset

    specs = subtasks_for(task)
    try:
        ds = ReplayDataset.open(path)
    except DatasetError as err:
        raise SourceError(f"cannot read the sources at {path}: {err}") from err
    if ds.task != task:
        raise SourceError(f"{path} holds {ds.task!r} episodes, but the task is {task!r}")
    frames = {spec.frame for spec in specs} - {"pelvis"}
    metas = ds.episode_meta
    sources = []
    for i in range(ds.n_episodes):
        meta = metas[i] if i < len(metas) else {}
        if meta.get("success") is False:
            continue
        log = meta.get("segment_log")
        if log is None:
            raise SourceError(
                f"{path} episode {i} has no segment_log in its episode_meta; the subtask end "
                "signals come from it: record the sources with `equivdp3 record`"
            )
        start, stop = ds.episode_bounds(i)
        sources.append(
            source_from_arrays(
                f"{Path(path).name}#{i}",
                ds.array("action", start, stop),
                ds.array("state", start, stop),
                _object_arrays(ds, frames, start, stop),
                log,
                specs,
                meta={"episode": i, **{k: meta[k] for k in ("seed",) if k in meta}},
            )
        )
    if not sources:
        raise SourceError(f"{path} holds no successful source episodes")
    return sources


def fingerprint(sources: list[SourceDemo]) -> str:
    """A short hash of the sources' arrays: a resumed run must use the same sources."""
    h = hashlib.sha256()
    for src in sources:
        h.update(np.ascontiguousarray(src.commands, dtype=np.float32).tobytes())
        h.update(np.ascontiguousarray(src.world_T_pelvis, dtype=np.float32).tobytes())
        for frame in sorted(src.world_T_objects):
            h.update(np.ascontiguousarray(src.world_T_objects[frame], dtype=np.float32).tobytes())
    return h.hexdigest()[:16]


def make_sources(
    task: str,
    path: str | os.PathLike,
    k: int,
    *,
    condition: str = "id",
    seed: int = 0,
    max_attempts: int = 200,
) -> int:
    """Record ``k`` successful expert episodes of ``task`` into ``path`` (``experts.record``,
    the same as ``equivdp3 record``); a store that already holds ``k`` is left as it is. Returns
    the number of episodes the store holds."""
    from equivdp3 import experts

    if k < 1:
        raise SourceError(f"make_sources needs k >= 1 source episodes, got {k}")
    summary = experts.record(
        task, path, k, condition=condition, seed=seed, max_attempts=max_attempts
    )
    if summary.total < k:
        raise SourceError(
            f"the {task} expert succeeded {summary.total} times in {max_attempts} seeds, "
            f"{k} sources were asked for (failures: {summary.failure_reasons})"
        )
    return summary.total
