"""Object-centric waypoint segments and a scripted policy that follows them.

A segment says where both wrists should be *relative to an object frame* (``frame``: "box",
"bin", "pelvis", ...), which hand entries to command, how many control steps to interpolate
from the previous targets and how long to hold. The object frame is read from the env's
privileged state when the segment starts, so the same segment list re-targets itself to any
object pose. That is the representation MimicGen needs: a source demo's wrist targets per
subtask are ``frame_T_wrist``, re-targeted as ``world_T_frame_now @ frame_T_wrist``
(docs/reference.md, "MimicGen re-targeting").

Interpolation from targets A to B over n steps, at step k = 1..n with s = k / n smoothed by
``s' = 3 s^2 - 2 s^3`` (zero velocity at both ends): position ``(1 - s') p_A + s' p_B``,
orientation ``slerp(q_A, q_B, s')``.
"""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Any

import numpy as np

from equivdp3 import geometry as tf
from equivdp3.experts.exceptions import ExpertError
from equivdp3.spec import COMMAND_DIM, Command

C = Command


@dataclass(frozen=True)
class Segment:
    """Wrist targets ``frame_T_left`` / ``frame_T_right`` (4x4) relative to ``frame``."""

    name: str
    subtask: str  # the MimicGen subtask it belongs to
    frame: str  # a key ``world_T_<frame>`` of env.privileged()
    frame_T_left: np.ndarray
    frame_T_right: np.ndarray
    hands: tuple[float, float]  # (left, right): 0 open, 1 closed
    steps: int  # interpolation steps from the previous targets
    hold: int = 0  # extra steps holding the final targets
    torso_rpy: tuple[float, float, float] = (0.0, 0.0, 0.0)

    def __post_init__(self) -> None:
        if self.steps < 1 or self.hold < 0:
            raise ExpertError(
                f"segment {self.name}: steps >= 1 and hold >= 0, got {self.steps}, {self.hold}"
            )
        for name in ("frame_T_left", "frame_T_right"):
            if np.asarray(getattr(self, name)).shape != (4, 4):
                raise ExpertError(f"segment {self.name}: {name} must be 4x4")

    @property
    def length(self) -> int:
        return self.steps + self.hold


def _slerp(q0: np.ndarray, q1: np.ndarray, s: float) -> np.ndarray:
    dot = float(np.dot(q0, q1))
    if dot < 0:
        q1, dot = -q1, -dot
    if dot > 0.9995:
        q = q0 + s * (q1 - q0)
        return q / np.linalg.norm(q)
    theta = np.arccos(dot)
    return (np.sin((1 - s) * theta) * q0 + np.sin(s * theta) * q1) / np.sin(theta)


def interpolate(pose_a: np.ndarray, pose_b: np.ndarray, s: float) -> np.ndarray:
    """Pose7 between a and b at smoothed fraction s in [0, 1]."""
    s = 3 * s * s - 2 * s * s * s
    return np.concatenate(
        [(1 - s) * pose_a[:3] + s * pose_b[:3], _slerp(pose_a[3:], pose_b[3:], s)]
    )


def make_command(left_pose7, right_pose7, hands, torso_rpy, base_height: float) -> np.ndarray:
    cmd = np.zeros(COMMAND_DIM)
    cmd[C.HANDS] = hands
    cmd[C.LEFT_WRIST] = left_pose7
    cmd[C.RIGHT_WRIST] = right_pose7
    cmd[C.BASE_HEIGHT] = base_height
    cmd[C.TORSO_RPY] = torso_rpy
    return cmd


class SegmentExpert:
    """Follows a list of segments with the policy contract (docs/architecture.md).

    ``plan(privileged)`` (subclasses) returns the segments for an episode. Each segment's
    frame is read from ``env.privileged()`` when its first command is produced.
    ``subtask_ends`` maps each subtask to the last control step (1-based, the step count
    after which it is complete) of its final segment: the boundaries recorded with a demo.
    """

    n_obs_steps = 1

    def __init__(self, env, n_action_steps: int = 1, base_height: float = 0.793) -> None:
        if n_action_steps < 1:
            raise ExpertError(f"n_action_steps must be >= 1, got {n_action_steps}")
        self.env = env
        self.n_action_steps = n_action_steps
        self.base_height = base_height
        self.reset()

    def plan(self, privileged: dict[str, Any]) -> list[Segment]:
        raise NotImplementedError

    def reset(self) -> None:
        self.segments: list[Segment] | None = None
        self._chunk_priv: dict[str, Any] | None = None
        self._queue: deque[np.ndarray] = deque()
        self._t = 0  # commands produced so far
        self._seg = 0
        self._k = 0  # step inside the current segment
        self._start: tuple[np.ndarray, np.ndarray] | None = None
        self._goal: tuple[np.ndarray, np.ndarray] | None = None
        self.segment_log: list[tuple[str, str, int, int]] = []  # (name, subtask, first, last)

    @property
    def done(self) -> bool:
        return self.segments is not None and self._seg >= len(self.segments)

    @property
    def subtask_ends(self) -> dict[str, int]:
        ends: dict[str, int] = {}
        for _, subtask, _, last in self.segment_log:
            ends[subtask] = last
        return ends

    @property
    def subtask_frames(self) -> dict[str, str]:
        """The object frame each subtask's targets are relative to (its last segment's):
        what MimicGen re-targets that subtask's source wrist targets with."""
        return {seg.subtask: seg.frame for seg in self.segments or []}

    def _current_targets(self, priv) -> tuple[np.ndarray, np.ndarray]:
        if self._goal is not None:
            return self._goal
        pelvis_T_world = tf.inv_T(priv["world_T_pelvis"])
        return (
            tf.T_to_pose(pelvis_T_world @ priv["world_T_left_wrist"]),
            tf.T_to_pose(pelvis_T_world @ priv["world_T_right_wrist"]),
        )

    def _next_command(self) -> np.ndarray:
        """The next command; reads ``self._chunk_priv`` (set per chunk) or env.privileged()."""
        priv = self._chunk_priv if self._chunk_priv is not None else self.env.privileged()
        if self.segments is None:
            self.segments = self.plan(priv)
        if self.done:  # after the plan: hold the last targets
            seg = self.segments[-1]
            return make_command(*self._goal, seg.hands, seg.torso_rpy, self.base_height)
        seg = self.segments[self._seg]
        if self._k == 0:
            self._start = self._current_targets(priv)
            pelvis_T_frame = tf.inv_T(priv["world_T_pelvis"]) @ priv[f"world_T_{seg.frame}"]
            self._goal = (
                tf.T_to_pose(pelvis_T_frame @ seg.frame_T_left),
                tf.T_to_pose(pelvis_T_frame @ seg.frame_T_right),
            )
            self.segment_log.append((seg.name, seg.subtask, self._t + 1, self._t + seg.length))
        s = min(1.0, (self._k + 1) / seg.steps)
        left = interpolate(self._start[0], self._goal[0], s)
        right = interpolate(self._start[1], self._goal[1], s)
        self._k += 1
        if self._k >= seg.length:
            self._seg, self._k = self._seg + 1, 0
        self._t += 1
        return make_command(left, right, seg.hands, seg.torso_rpy, self.base_height)

    def predict_action_chunk(self, obs_history: list[dict]) -> np.ndarray:
        """The next ``n_action_steps`` commands (n, 23); reads env.privileged(), not obs."""
        self._chunk_priv = self.env.privileged()  # once per chunk, as a planner sees one obs
        try:
            return np.stack([self._next_command() for _ in range(self.n_action_steps)])
        finally:
            self._chunk_priv = None

    def select_action(self, obs: dict) -> np.ndarray:
        if not self._queue:
            self._queue.extend(self.predict_action_chunk([obs]))
        return self._queue.popleft()
