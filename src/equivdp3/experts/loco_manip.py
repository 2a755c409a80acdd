"""Scripted privileged expert for Task 1 (walk to the shelf, squeeze, lift, turn, carry, place).

Built, like the Task 2 expert, from object-centric segments that MimicGen can re-target
(``T_obj_now @ inv(T_obj_src) @ T_target_src``, docs/reference.md, "MimicGen re-targeting"),
plus navigation segments:

    approach  ready     pelvis       wrists to a walking pose beside the body
              approach  box_upright  pelvis stance 0.45 m behind the box, facing it
              engage    box_upright  pelvis stance 0.30 m behind the box (hands straddle it)
    grasp     pregrasp  box_upright  palms 4 cm outside the squeezed faces
              squeeze   box_upright  palms 3 cm inside the faces (about 25 N per palm)
              lift      box_upright  the squeeze targets raised by 8 cm
    carry     back_off  pelvis       step back 0.25 m from the shelf
              carry     bin          the carried box 10 cm short of the bin centre: the
                                     shins stop at the near wall (stance follows)
    place     lower     box_upright  the squeeze targets lowered by 5 cm and reached 8 cm
                                     forward, over the bin (frame at start)
              release   box_upright  palms 8 cm outside the faces and 6 cm back: it drops in

A navigation segment's goal is a planar pose in an object frame, so re-targeting it to a
transformed pre-grasp stance is the same composition as for wrist targets. Navigation is
closed-loop on the privileged pelvis pose (the policy under-shoots turns by about 10 % and
forward speed by about 20 %, docs/reference.md, "Carrying while walking"): far from the goal it
turns to the bearing (holding the spot where the turn began: turning in place, the gait
drifts) and walks forward, near it it corrects x, y and heading together, and inside the
tolerance it commands zero (the gait clock stops and the pelvis stops swaying) and checks the
pose again once standing. Hands stay open (entries 0-1 = 0), as in the paper's Task 1.

Policy contract (docs/architecture.md) through ``SegmentExpert``; closed-loop, one command per
step by default; reads ``env.privileged()``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from equivdp3 import geometry as tf
from equivdp3.experts.exceptions import ExpertError
from equivdp3.experts.segments import Segment, SegmentExpert, make_command
from equivdp3.spec import Command

HAND_RADIUS = 0.05  # the hand collision capsule
CAPSULE_AHEAD = 0.075  # capsule centre ahead of the wrist link origin along its x axis
OPEN = (0.0, 0.0)  # hands stay open in Task 1: the palms squeeze the box


@dataclass(frozen=True)
class Navigate:
    """Walk until ``moved`` (the pelvis, or the carried box) reaches a planar goal.

    ``world_T_goal = world_T_frame @ frame_T_goal`` with ``frame`` a key ``world_T_<frame>``
    of env.privileged(), read live (``box_upright``, ``bin``) or, for ``pelvis``, frozen at
    the segment's start. For ``moved="box"`` the stance is
    ``world_T_pelvis_goal = world_T_box_goal @ inv(pelvis_T_box)`` with the box's planar pose
    in the pelvis frame read live. The wrists hold their last targets.
    """

    name: str
    subtask: str
    frame: str
    frame_T_goal: np.ndarray
    moved: Literal["pelvis", "box"] = "pelvis"
    max_speed: float = 0.4
    max_steps: int = 700

    def __post_init__(self) -> None:
        if self.moved not in ("pelvis", "box"):
            raise ExpertError(
                f"Navigate {self.name}: moved must be pelvis or box, got {self.moved!r}"
            )
        if np.asarray(self.frame_T_goal).shape != (4, 4):
            raise ExpertError(f"Navigate {self.name}: frame_T_goal must be 4x4")
        if self.max_speed <= 0 or self.max_steps < 1:
            raise ExpertError(f"Navigate {self.name}: max_speed > 0 and max_steps >= 1 expected")


@dataclass(frozen=True)
class LocoManipExpertConfig:
    """Grasp geometry, navigation gains and tolerances (metres, radians, control steps)."""

    pre: float = 0.04  # palms this far outside the box faces before squeezing
    # squeeze targets this far inside the faces (~25 N; docs/reference.md, "Palm friction grasp")
    squeeze: float = 0.03
    stance_far: float = 0.45  # pelvis behind the box centre before engaging
    stance_grasp: float = 0.30
    ready: tuple[float, float, float] = (0.12, 0.30, 0.12)  # left wrist, pelvis frame, walking
    lift: float = 0.08
    back_off: float = 0.25
    carry_short: float = 0.10  # carry the box centre this far short of the bin centre: the
    # robot's shins, 0.15 m ahead of the pelvis, collide with the near wall if it walks closer
    reach: float = 0.08  # then reach forward while lowering: the arms reach ~0.31 m ahead
    lower: float = 0.05  # lower and the arms, reaching down, push the box forward in the hands
    open: float = 0.08
    withdraw: float = 0.06  # the palms also move back on release: an arm at its reach limit
    # cannot open sideways and would drag the box over the rim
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

    def __post_init__(self) -> None:
        for name in ("tolerance", "settled", "gain_xy", "near_speed", "min_speed", "backward_gain"):
            if min(np.atleast_1d(getattr(self, name))) <= 0:
                raise ExpertError(f"LocoManipExpertConfig.{name} must be positive")
        if self.settled[0] < self.tolerance[0] or self.settled[1] < self.tolerance[1]:
            raise ExpertError("LocoManipExpertConfig: settled must be >= tolerance (both axes)")
        if not 0 < self.stance_grasp < self.stance_far:
            raise ExpertError("LocoManipExpertConfig: need 0 < stance_grasp < stance_far")
        if self.settle_steps < 1:
            raise ExpertError("LocoManipExpertConfig.settle_steps must be >= 1")


def _wrists(x: float, half_gap: float, z: float) -> tuple[np.ndarray, np.ndarray]:
    """Left (+y) and right (-y) wrist targets in an object frame, wrist axes = frame axes."""
    return tf.make_T([x, half_gap, z], np.eye(3)), tf.make_T([x, -half_gap, z], np.eye(3))


class LocoManipExpert(SegmentExpert):
    """``experts.make("loco_manip", env)``: wrist segments (``Segment``) and ``Navigate``."""

    def __init__(self, env, config: LocoManipExpertConfig | None = None, n_action_steps: int = 1):
        if getattr(env, "task", None) != "loco_manip":
            raise ExpertError(
                f"LocoManipExpert drives the loco_manip env, got task {getattr(env, 'task', None)!r}"
            )
        self.config = config or LocoManipExpertConfig()
        super().__init__(env, n_action_steps=n_action_steps)

    def plan(self, privileged: dict[str, Any]) -> list:
        c = self.config
        half_y = privileged["box_size"][1] / 2 + HAND_RADIUS
        grip = half_y - c.squeeze
        carry_T = tf.planar_T(0, -c.carry_short, np.pi / 2)  # the box's goal in the bin frame
        x = -CAPSULE_AHEAD
        lx, ly, lz = c.ready

        def wrists(name, subtask, frame, gap, z, steps, hold=0, back=0.0):
            return Segment(name, subtask, frame, *_wrists(x - back, gap, z), OPEN, steps, hold)

        return [
            Segment("ready", "approach", "pelvis", *_wrists(lx, ly, lz), OPEN, 25),
            Navigate(
                "approach",
                "approach",
                "box_upright",
                tf.planar_T(-c.stance_far, 0, 0),
                max_steps=400,
            ),
            Navigate(
                "engage",
                "approach",
                "box_upright",
                tf.planar_T(-c.stance_grasp, 0, 0),
                max_speed=0.25,
                max_steps=300,
            ),
            wrists("pregrasp", "grasp", "box_upright", half_y + c.pre, 0.0, 40),
            wrists("squeeze", "grasp", "box_upright", grip, 0.0, 40, hold=5),
            wrists("lift", "grasp", "box_upright", grip, c.lift, 40, hold=10),
            Navigate("back_off", "carry", "pelvis", tf.planar_T(-c.back_off, 0, 0), max_steps=200),
            Navigate("carry", "carry", "bin", carry_T, moved="box", max_speed=0.35),
            wrists("lower", "place", "box_upright", grip, -c.lower, 40, 10, -c.reach),
            wrists(
                "release", "place", "box_upright", half_y + c.open, -c.lower, 25, 10, c.withdraw
            ),
        ]

    # ---- navigation ---------------------------------------------------------------------
    def reset(self) -> None:
        super().reset()
        self._nav_steps = 0
        self._standing = 0
        self._frozen_T: np.ndarray | None = None
        self._stance_offset: np.ndarray | None = None
        self._turn_anchor: np.ndarray | None = None

    def _next_command(self) -> np.ndarray:
        priv = getattr(self, "_chunk_priv", None) or self.env.privileged()
        if self.segments is None:
            self.segments = self.plan(priv)
        if self.done or not isinstance(self.segments[self._seg], Navigate):
            return super()._next_command()
        seg = self.segments[self._seg]
        if self._nav_steps == 0:
            self._begin_navigation(seg, priv)
        base_vel, finished = self._navigate(seg, priv)
        self._nav_steps += 1
        self._t += 1
        left, right = self._current_targets(priv)
        self._goal = (left, right)  # the wrists hold their targets while walking
        if finished:
            self.segment_log.append((seg.name, seg.subtask, self._t - self._nav_steps + 1, self._t))
            self._seg += 1
            self._nav_steps = self._standing = 0
        cmd = make_command(left, right, OPEN, (0.0, 0.0, 0.0), self.base_height)
        cmd[Command.BASE_VEL] = base_vel
        return cmd

    def _begin_navigation(self, seg: Navigate, priv) -> None:
        self._turn_anchor = None
        if seg.frame == "pelvis":
            self._frozen_T = tf.planar_T(*tf.planar(priv["world_T_pelvis"]))

    def goal_pose(self, seg: Navigate, priv) -> np.ndarray:
        """The pelvis goal (x, y, yaw) in the world for a navigation segment now."""
        if seg.frame == "pelvis":
            world_T_frame = self._frozen_T
        else:
            world_T_frame = priv[f"world_T_{seg.frame}"]
        world_T_goal = world_T_frame @ seg.frame_T_goal
        if seg.moved == "box":  # the box in hand, planar, in the pelvis frame, now
            pelvis_T_box = tf.inv_T(priv["world_T_pelvis"]) @ priv["world_T_box_upright"]
            world_T_goal = world_T_goal @ tf.inv_T(tf.planar_T(*tf.planar(pelvis_T_box)))
        return tf.planar(world_T_goal)

    def _navigate(self, seg: Navigate, priv) -> tuple[np.ndarray, bool]:
        """(vx, vy, wz) towards the goal and whether the segment is finished.

        Far (> far_distance): ``wz = k_b * bearing_error``, ``vx = min(v_max, k_f d) cos^4``
        of the bearing error (turn first, then walk). Near: body-frame P control on x, y and
        heading. Inside ``tolerance``: zero command, and after ``settle_steps`` standing the
        pose is checked against ``settled`` (accept) or walking resumes.
        """
        c = self.config
        goal = self.goal_pose(seg, priv)
        pose = tf.planar(priv["world_T_pelvis"])
        heading = tf.rot_z(pose[2])[:2, :2]
        if self._stance_offset is None:  # pelvis minus feet midpoint (pelvis frame), standing
            self._stance_offset = heading.T @ (pose[:2] - priv["world_p_feet"][:2])
        if not self._standing:  # the pelvis sways while stepping, the feet midpoint does not
            pose[:2] = priv["world_p_feet"][:2] + heading @ self._stance_offset
        delta = goal[:2] - pose[:2]
        dist = float(np.hypot(*delta))
        yaw_err = tf.wrap_angle(goal[2] - pose[2])
        if self._nav_steps + 1 >= seg.max_steps:
            return np.zeros(3), True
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
            vx = min(seg.max_speed, c.gain_far * dist) * np.cos(bearing_err) ** 4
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
