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
transformed pre-grasp stance is the same composition as for wrist targets. The walk to it is
closed-loop on the privileged pelvis pose (``robot.stance``). On ``loco_manip`` the expert
commands that law's (vx, vy, wz), zero while the hands work; on ``loco_manip_stance`` it
commands the goal itself, held while the hands work, and the env's ``StanceTracker`` walks
it. Hands stay open (entries 0-1 = 0), as in the paper's Task 1.

Policy contract (docs/architecture.md) through ``SegmentExpert``; closed-loop, one command per
step by default; reads ``env.privileged()``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np

from equivdp3 import geometry as tf
from equivdp3.experts.exceptions import ExpertError
from equivdp3.experts.segments import Segment, SegmentExpert, make_command
from equivdp3.robot.stance import StanceConfig, StanceController, far_apart
from equivdp3.spec import TASK_SPECS, Command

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
    # with stance commands: end the segment when the walk stops, not once the pose is
    # settled (the hands start while the gait settles; ``_navigate``)
    on_arrival: bool = False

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
    """Grasp geometry (metres) and the walking law (``robot.stance``)."""

    pre: float = 0.04  # palms this far outside the box faces before squeezing
    # squeeze targets this far inside the faces (a firm grip; docs/reference.md, "Palm friction grasp")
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
    stance: StanceConfig = field(default_factory=StanceConfig)

    def __post_init__(self) -> None:
        if not 0 < self.stance_grasp < self.stance_far:
            raise ExpertError("LocoManipExpertConfig: need 0 < stance_grasp < stance_far")


def _wrists(x: float, half_gap: float, z: float) -> tuple[np.ndarray, np.ndarray]:
    """Left (+y) and right (-y) wrist targets in an object frame, wrist axes = frame axes."""
    return tf.make_T([x, half_gap, z], np.eye(3)), tf.make_T([x, -half_gap, z], np.eye(3))


class LocoManipExpert(SegmentExpert):
    """``experts.make("loco_manip", env)``: wrist segments (``Segment``) and ``Navigate``."""

    def __init__(self, env, config: LocoManipExpertConfig | None = None, n_action_steps: int = 1):
        task = getattr(env, "task", None)
        if task not in TASK_SPECS or TASK_SPECS[task].family != "loco_manip":
            raise ExpertError(f"LocoManipExpert drives the loco_manip envs, got task {task!r}")
        self.config = config or LocoManipExpertConfig()
        # the command's base entries: (vx, vy, wz), or the pelvis goal (``robot.stance``)
        self.stance_commands = TASK_SPECS[env.task].base_command == "stance"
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
            Navigate(
                "carry", "carry", "bin", carry_T, moved="box", max_speed=0.35, on_arrival=True
            ),
            wrists("lower", "place", "box_upright", grip, -c.lower, 40, 10, -c.reach),
            wrists(
                "release", "place", "box_upright", half_y + c.open, -c.lower, 25, 10, c.withdraw
            ),
        ]

    # ---- navigation ---------------------------------------------------------------------
    def reset(self) -> None:
        super().reset()
        self._nav_steps = 0
        self._frozen_T: np.ndarray | None = None
        self._walk = StanceController(self.config.stance)
        self._base_goal: np.ndarray | None = None  # stance commands: the goal held now

    def _next_command(self) -> np.ndarray:
        priv = getattr(self, "_chunk_priv", None) or self.env.privileged()
        if self.segments is None:
            self.segments = self.plan(priv)
            self._base_goal = tf.planar(priv["world_T_pelvis"])  # stand where it starts
        if self.done or not isinstance(self.segments[self._seg], Navigate):
            cmd = super()._next_command()
            if self.stance_commands:
                cmd[Command.BASE_VEL] = self._base_goal
            return cmd
        seg = self.segments[self._seg]
        if self._nav_steps == 0:
            self._begin_navigation(seg, priv)
        base, finished = self._navigate(seg, priv)
        self._nav_steps += 1
        self._t += 1
        left, right = self._current_targets(priv)
        self._goal = (left, right)  # the wrists hold their targets while walking
        if finished:
            self.segment_log.append((seg.name, seg.subtask, self._t - self._nav_steps + 1, self._t))
            self._seg += 1
            self._nav_steps = 0
        cmd = make_command(left, right, OPEN, (0.0, 0.0, 0.0), self.base_height)
        cmd[Command.BASE_VEL] = base
        return cmd

    def _begin_navigation(self, seg: Navigate, priv) -> None:
        self._walk.new_goal()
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
        """The base command and whether the segment is finished: (vx, vy, wz) from the
        walking law, finished once the pose is settled; or, with stance commands, the goal
        itself, finished once the env's ``StanceTracker`` has settled at it, or for an
        ``on_arrival`` segment (the carry) as soon as it stops walking there. Then the
        lowering starts while the robot settles: a planner standing still cannot tell how
        long it has stood, so a wait at a standstill before the hands move is a timer it
        cannot see, and at the bin it waited forever (docs/learning.md)."""
        goal = self.goal_pose(seg, priv)
        out_of_steps = self._nav_steps + 1 >= seg.max_steps
        if self.stance_commands:
            self._base_goal = goal
            at = priv["base_goal_arrived" if seg.on_arrival else "base_goal_reached"]
            done = at is not None and not far_apart(goal, at, self.config.stance)
            return goal, out_of_steps or done
        if out_of_steps:
            return np.zeros(3), True
        return self._walk.velocity(
            goal, priv["world_T_pelvis"], priv["world_p_feet"], seg.max_speed
        )
