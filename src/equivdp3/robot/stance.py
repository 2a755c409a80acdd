"""Walking to a planar pelvis goal: the closed-loop law on top of the locomotion policy.

The locomotion policy takes (vx, vy, wz), and it under-shoots turns and forward speed
(docs/results/benchmarks/locomotion.json; docs/reference.md, "Carrying while walking"), so a stance is reached
only by closing the loop on the pelvis pose. The law: far from the goal (> ``far_distance``)
turn to the bearing and walk forward, holding the spot where a turn on the spot began
(turning in place, the gait drifts); near it, body-frame P control on x, y and heading with
a speed floor (smaller commands step in place); inside ``tolerance`` a zero command (the gait
clock stops and the pelvis stops swaying), and after ``settle_steps`` standing the pose is
checked against ``settled`` (accepted) or walking resumes. While stepping the pelvis sways
and the feet midpoint does not, so the pose is read from the feet midpoint plus the pelvis
offset measured standing.

Two users: the Task 1 expert, which aims it at one goal per navigation segment and commands
its velocities, and ``StanceTracker``, the low level of the tasks whose command carries the
goal itself (``spec.TaskSpec.base_command == "stance"``).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from equivdp3 import geometry as tf
from equivdp3.robot.exceptions import RobotConfigError


@dataclass(frozen=True)
class StanceConfig:
    """Gains, speed limits and tolerances (metres, radians, m/s, control steps)."""

    far_distance: float = 0.35  # beyond this, turn to the bearing and walk forward
    gain_far: float = 0.6  # vx = min(v_max, gain_far * distance): slow before the near zone
    gain_xy: tuple[float, float] = (1.0, 1.0)
    gain_yaw: float = 1.2
    gain_bearing: float = 1.5
    max_turn_rate: float = 0.8
    near_speed: tuple[float, float, float] = (0.18, 0.2, 0.5)
    min_speed: tuple[float, float, float] = (0.06, 0.06, 0.12)  # smaller commands barely move
    backward_gain: float = 2.0  # backwards the policy tracks about 25 % of vx: push harder
    tolerance: tuple[float, float] = (0.07, 0.06)  # stop walking inside (m, rad): the gait
    # runs on for about 0.5 s after a stop command, so it stops short and re-checks standing
    settled: tuple[float, float] = (0.07, 0.08)  # accept once standing inside (m, rad)
    settle_steps: int = 12
    # the far-zone speed of ``StanceTracker`` (a goal command carries no speed): the Task 1
    # expert's carry, its one walk that starts in the far zone
    max_speed: float = 0.35

    def __post_init__(self) -> None:
        for name in ("tolerance", "settled", "gain_xy", "near_speed", "min_speed", "backward_gain"):
            if min(np.atleast_1d(getattr(self, name))) <= 0:
                raise RobotConfigError(f"StanceConfig.{name} must be positive")
        if self.settled[0] < self.tolerance[0] or self.settled[1] < self.tolerance[1]:
            raise RobotConfigError("StanceConfig: settled must be >= tolerance (both axes)")
        if self.settle_steps < 1:
            raise RobotConfigError("StanceConfig.settle_steps must be >= 1")


def far_apart(a: np.ndarray, b: np.ndarray, config: StanceConfig) -> bool:
    """Whether two planar goals (x, y, yaw) are ``tolerance`` or more apart: other goals."""
    tol = config.tolerance
    return bool(np.hypot(*(a[:2] - b[:2])) >= tol[0] or abs(tf.wrap_angle(a[2] - b[2])) >= tol[1])


class StanceController:
    """The law for one goal at a time: ``velocity`` once per control step, ``new_goal``
    when the goal is another one, ``reset`` per episode."""

    def __init__(self, config: StanceConfig | None = None) -> None:
        self.config = config or StanceConfig()
        self.reset()

    def reset(self) -> None:
        self._stance_offset: np.ndarray | None = None  # pelvis minus feet midpoint, standing
        self.new_goal()

    def new_goal(self) -> None:
        self._standing = 0
        self._turn_anchor: np.ndarray | None = None

    @property
    def standing(self) -> bool:
        """Inside the tolerance and standing (zero command) until the settle check."""
        return self._standing > 0

    def velocity(
        self, goal: np.ndarray, world_T_pelvis: np.ndarray, world_p_feet: np.ndarray, max_speed
    ) -> tuple[np.ndarray, bool]:
        """(vx, vy, wz) towards ``goal`` (x, y, yaw in the world) and whether it is reached
        (then the command is zero)."""
        c = self.config
        pose = tf.planar(world_T_pelvis)
        heading = tf.rot_z(pose[2])[:2, :2]
        if self._stance_offset is None:  # pelvis frame, standing
            self._stance_offset = heading.T @ (pose[:2] - world_p_feet[:2])
        if not self._standing:  # the pelvis sways while stepping, the feet midpoint does not
            pose[:2] = world_p_feet[:2] + heading @ self._stance_offset
        delta = goal[:2] - pose[:2]
        dist = float(np.hypot(*delta))
        yaw_err = tf.wrap_angle(goal[2] - pose[2])
        tolerance, settled = c.tolerance, c.settled
        if self._standing or (dist < tolerance[0] and abs(yaw_err) < tolerance[1]):
            self._standing += 1
            if self._standing >= c.settle_steps:
                if dist < settled[0] and abs(yaw_err) < settled[1]:
                    return np.zeros(3), True
                self._standing = 0
            return np.zeros(3), False
        if dist > c.far_distance:
            bearing_err = tf.wrap_angle(np.arctan2(delta[1], delta[0]) - pose[2])
            wz = np.clip(c.gain_bearing * bearing_err, -c.max_turn_rate, c.max_turn_rate)
            if np.cos(bearing_err) < 0.5:  # turning on the spot: the gait drifts (0.4 m over a
                # 2 rad turn, into the shelf), so hold the spot where the turn began
                if self._turn_anchor is None:
                    self._turn_anchor = pose[:2].copy()
                vx, vy, _ = self._p_control(
                    np.append(heading.T @ (self._turn_anchor - pose[:2]), 0)
                )
                return np.array([vx, vy, wz]), False
            self._turn_anchor = None
            vx = min(max_speed, c.gain_far * dist) * np.cos(bearing_err) ** 4
            return np.array([vx, 0.0, wz]), False
        self._turn_anchor = None
        err = np.append(heading.T @ delta, yaw_err)  # body frame x, y and heading
        vel = self._p_control(err)
        # below about min_speed the gait steps in place: lift the axes still off target
        off = np.abs(err) > 0.5 * np.array([tolerance[0], tolerance[0], tolerance[1]])
        floor = np.array(c.min_speed) * [c.backward_gain if err[0] < 0 else 1.0, 1, 1]
        vel = np.where(off, np.sign(vel) * np.maximum(np.abs(vel), floor), vel)
        return vel, False

    def _p_control(self, err: np.ndarray) -> np.ndarray:
        """Body-frame (x, y, heading) error to a velocity command, clipped to ``near_speed``."""
        c = self.config
        back = c.backward_gain if err[0] < 0 else 1.0  # the policy walks backwards at ~25 %
        vel = np.array([back * c.gain_xy[0], c.gain_xy[1], c.gain_yaw]) * err
        lim = np.array(c.near_speed) * [back, 1, 1]
        return np.clip(vel, -lim, lim)


class StanceTracker:
    """The low level of a stance command: the commanded goal (x, y, yaw in the world) to the
    locomotion policy's (vx, vy, wz), every control step.

    A goal further than ``tolerance`` from the last step's is a new one (standing and turn
    state cleared). Once reached, the robot stands (zero command, so the gait clock stops)
    until the commanded goal moves ``tolerance`` away from the one it reached: a planner's
    goal wobbles by millimetres from chunk to chunk, and the expert's stays put while the
    hands work."""

    def __init__(self, config: StanceConfig | None = None) -> None:
        self.law = StanceController(config)
        self.reset()

    def reset(self) -> None:
        self.law.reset()
        self._last_goal: np.ndarray | None = None
        self.reached: np.ndarray | None = None  # the goal it stands at, once reached

    @property
    def arrived(self) -> np.ndarray | None:
        """The goal it has stopped walking at (inside ``tolerance``, settling or settled)."""
        if self.reached is not None:
            return self.reached
        return self._last_goal if self.law.standing else None

    def velocity(
        self, goal: np.ndarray, world_T_pelvis: np.ndarray, world_p_feet: np.ndarray
    ) -> np.ndarray:
        goal = np.asarray(goal, dtype=np.float64)
        if self.reached is not None:
            if not far_apart(goal, self.reached, self.law.config):
                return np.zeros(3)
            self.reached = None
            self.law.new_goal()
        elif self._last_goal is not None and far_apart(goal, self._last_goal, self.law.config):
            self.law.new_goal()
        self._last_goal = goal.copy()
        vel, done = self.law.velocity(goal, world_T_pelvis, world_p_feet, self.law.config.max_speed)
        if done:
            self.reached = goal.copy()
        return vel
