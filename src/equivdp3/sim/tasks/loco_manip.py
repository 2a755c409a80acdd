"""Task 1: walking loco-manipulation, after IsaacLab Arena's Galileo G1 task.

The scene follows Arena's (docs/reference.md, "Arena Task 1 scene"). The G1 stands free on
the floor at (0, 0.18), facing +x. A light box (about 0.5 kg, 0.20 x 0.25 x 0.20 m, the
0.25 m side is squeezed) lies on a shelf about 0.58 m ahead, its centre about 0.87 m above
the floor. An open sorting bin stands on the floor about 1.8 m away, behind and to the right,
at (-0.25, -1.63) with yaw 180 deg. The robot walks to the shelf, squeezes the box between
its palm capsules (a friction grasp, no weld), lifts it, turns, carries it and lowers it into
the bin. The legs follow the frozen RL locomotion policy (``robot.locomotion``) driven by the
command's (vx, vy, wz); the arms follow PINK IK.

Success (as Arena): the box centre inside the bin's inner footprint, touching the bin (normal
force > 0.5 N) and slower than 0.1 m/s. Failures: ``fell`` (pelvis below 0.5 m or tilted
beyond 60 deg), ``box_dropped`` (box centre below ``drop_height`` above the floor outside the
bin), ``timeout`` (1800 control steps = 36 s).

Subgoals (the paper's Table): ``sg1`` any wrist within 0.45 m of the box centre; ``sg2`` box
more than 0.05 m above its start height; ``sg3`` box centre within 0.60 m of the bin centre
in the horizontal plane, counted only after ``sg2`` (the bin stands on the floor, a carried box
is 0.9 m above it, so a 3-D distance could only fire after release); ``sg4`` task success, not
gated on ``sg2``. ``info["subgoals"]`` holds the step each was first reached.

``loco_manip_stance`` (beyond the paper) is Task 1 with pelvis-goal commands
(``LocoManipStanceEnv``). ``loco_manip_wide`` (beyond the paper) is that variant with the box
anywhere along the shelf: its centre's y drawn from +-24 cm around the robot's line instead of
+-2.5 cm (as far as the box stays on the shelf), x from +-4 cm instead of +-2.5 cm. Where to
stand, and where to put the hands, is then visible only in the cloud. The grasp and an
averaged stance tolerate the middle 27 cm of that (where the blind control placed,
docs/results/task1-wide-b10/box_positions.txt), so
``loco_manip_long`` stretches the shelf to 1.30 m and draws the box's y from +-45 cm: at its
ends the box centre is 0.45 m to the side of the start pose and still wholly in the head
camera's view (more than 100 of the 1024 points, tests/sim). A blind planner committed to
one place still gets the boxes within about 17.5 cm of it along the shelf, and with five
demonstrations it placed 16-28 % there (docs/results/task1-long-baselines), so
``loco_manip_deep`` also draws how far ahead the shelf stands: the box's x (and the shelf
with it) from 0.50 to 1.00 m instead of 0.54-0.62 m. The grasp tolerates the expert
believing the box 10 cm nearer or 5 cm farther than it is (docs/results/task1-deep).

The bin is 0.30 m deep: the G1's wrists cannot reach below about the pelvis height in front of
the body, and the locomotion policy has no base-height input (the base-height command is
recorded, not acted on), so the box is released with its bottom about 0.5 m above the rim.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from equivdp3 import geometry as tf
from equivdp3.robot.stance import StanceTracker
from equivdp3.sim import scene
from equivdp3.sim.conditions import EpisodeConditions
from equivdp3.sim.env import EnvConfig, TaskStatus
from equivdp3.sim.exceptions import InvalidConfig
from equivdp3.sim.tasks.box_bin import BoxInBinEnv, check_box_ranges, make_task_env
from equivdp3.spec import TASK_SPECS, Command

# The floor is in the cloud's crop only just above it: the bin's walls stay in view.
_CAMERA = {"crop_min": (0.1, -0.6, -0.68), "crop_max": (1.2, 0.6, 0.8)}


def _default_env() -> EnvConfig:
    return EnvConfig(max_steps=1800, fixed_base=False, camera_options=dict(_CAMERA))


@dataclass(frozen=True)
class LocoManipConfig:
    """Scene, randomisation ranges and judging thresholds (metres, radians, kilograms)."""

    env: EnvConfig = field(default_factory=_default_env)
    policy: str = "ppo"  # the locomotion policy (robot.assets loco_policies key)
    torso_limits: tuple[float, float, float] = (0.2, 0.3, 0.5)  # waist roll/pitch/yaw offsets
    robot_xy: tuple[float, float] = (0.0, 0.18)
    robot_yaw: float = 0.0
    shelf_height: float = 0.77  # top face; the box centre starts at 0.87
    shelf_center_xy: tuple[float, float] = (0.68, 0.18)
    shelf_size_xy: tuple[float, float] = (0.45, 0.80)
    box_size: tuple[float, float, float] = (0.20, 0.25, 0.20)  # y is the squeezed side
    box_mass: tuple[float, float] = (0.45, 0.55)
    box_x: tuple[float, float] = (0.555, 0.605)
    box_y: tuple[float, float] = (0.155, 0.205)
    box_yaw: tuple[float, float] = (-0.26, 0.26)  # training range (about +-15 deg)
    box_yaw_ood: tuple[float, float] = (0.30, 0.50)  # |yaw| beyond training (17-29 deg)
    # loco_manip_deep: the shelf's centre this far beyond the box's in x, drawn with it per
    # episode; None: the shelf stands at shelf_center_xy
    shelf_behind_box: float | None = None
    bin_xy: tuple[float, float] = (-0.25, -1.63)
    bin_yaw: float = np.pi
    bin_inner_xy: tuple[float, float] = (0.42, 0.42)
    bin_wall_height: float = 0.30
    drop_height: float = 0.40  # box centre below this (floor-relative) outside the bin: dropped
    success_force: float = 0.5  # N
    success_speed: float = 0.1  # m/s
    sg1_distance: float = 0.45
    sg2_lift: float = 0.05
    sg3_distance: float = 0.60

    def __post_init__(self) -> None:
        check_box_ranges(self)
        if self.env.fixed_base:
            raise InvalidConfig("Task 1 walks: env.fixed_base must be False")
        if not 0 < self.drop_height < self.shelf_height:
            raise InvalidConfig(
                f"drop_height must lie between the floor and the shelf top "
                f"({self.shelf_height}), got {self.drop_height}"
            )
        for name in ("sg1_distance", "sg2_lift", "sg3_distance"):
            if getattr(self, name) <= 0:
                raise InvalidConfig(
                    f"LocoManipConfig.{name} must be > 0, got {getattr(self, name)}"
                )
        if self.shelf_behind_box is not None:
            front = self.shelf_size_xy[0] / 2 - self.shelf_behind_box
            if self.box_size[0] / 2 > front:
                raise InvalidConfig(
                    f"LocoManipConfig: the box overhangs the shelf's front edge "
                    f"(shelf_behind_box {self.shelf_behind_box})"
                )


@dataclass(frozen=True)
class LocoManipWideConfig(LocoManipConfig):
    """Task 1 with the box anywhere along the shelf (module doc): the shelf spans y in
    [-0.22, 0.58] and the box is 0.25 m wide in y, so its centre stays within [-0.06, 0.42]."""

    box_x: tuple[float, float] = (0.54, 0.62)
    box_y: tuple[float, float] = (-0.06, 0.42)


@dataclass(frozen=True)
class LocoManipLongConfig(LocoManipWideConfig):
    """Task 1 on a 1.3 m shelf (module doc): the box centre's y within +-45 cm of the robot's
    line, as far as the head camera still sees the whole box from the start pose."""

    shelf_size_xy: tuple[float, float] = (0.45, 1.30)
    box_y: tuple[float, float] = (-0.27, 0.63)


@dataclass(frozen=True)
class LocoManipDeepConfig(LocoManipLongConfig):
    """Task 1 on the long shelf, the shelf itself drawn per episode between 0.50 and 1.00 m
    ahead (module doc): the box keeps its place on the shelf (``shelf_behind_box``) and the
    shelf's distance is the box's x."""

    box_x: tuple[float, float] = (0.50, 1.00)
    shelf_behind_box: float | None = 0.10


class LocoManipEnv(BoxInBinEnv):
    """``equivdp3.sim.make("loco_manip", condition=...)``."""

    task = "loco_manip"
    CONFIG = LocoManipConfig
    SUBGOALS = TASK_SPECS["loco_manip"].subgoals
    LIFT_SUBGOAL = "sg2"

    def __init__(self, config: LocoManipConfig | None = None, condition: str = "id") -> None:
        from equivdp3.robot.locomotion import LocomotionConfig, LocomotionController

        self.task_config = c = config or self.CONFIG()
        legs = LocomotionController(LocomotionConfig(policy=c.policy, torso_limits=c.torso_limits))
        super().__init__(c.env, condition, leg_controller=legs)
        m = self.model
        self._bind_box_and_bin()
        self._box_start_z = c.shelf_height + c.box_size[2] / 2
        self._lifted = False
        self._feet = np.array([m.body(f"{side}_ankle_roll_link").id for side in ("left", "right")])
        self._stance = StanceTracker() if self.base_command == "stance" else None

    def _apply(self, cmd: np.ndarray) -> None:
        if self._stance is not None:  # the low level walks to the commanded pelvis goal
            d = self.data
            world_T_pelvis = tf.make_T(d.xpos[self._pelvis], d.xmat[self._pelvis].reshape(3, 3))
            feet = d.xpos[self._feet].mean(axis=0)
            cmd = cmd.copy()
            cmd[Command.BASE_VEL] = self._stance.velocity(
                cmd[Command.BASE_GOAL], world_T_pelvis, feet
            )
        super()._apply(cmd)

    # ---- scene ----------------------------------------------------------------------------
    def build_scene(self, spec) -> None:
        c = self.task_config
        scene.add_table(
            spec,
            center_xy=c.shelf_center_xy,
            size_xy=c.shelf_size_xy,
            height=c.shelf_height,
            movable=c.shelf_behind_box is not None,
        )
        scene.add_box(spec, size=c.box_size, mass=float(np.mean(c.box_mass)), contact=c.env.contact)
        scene.add_bin(
            spec,
            pos=(*c.bin_xy, 0.02),
            yaw=c.bin_yaw,
            inner_size_xy=c.bin_inner_xy,
            wall_height=c.bin_wall_height,
        )
        scene.add_overview_camera(spec, pos=(1.7, -2.5, 2.1), target=(0.1, -0.6, 0.5))

    def reset_task(self, rng: np.random.Generator, conditions: EpisodeConditions) -> dict:
        from equivdp3.robot.locomotion import stand_on_floor

        c = self.task_config
        info = self._place_box(rng, conditions, self._box_start_z)
        if c.shelf_behind_box is not None:
            shelf = self.model.body(scene.TABLE_BODY).id
            self.model.body_pos[shelf][0] = info["box_start"][0] + c.shelf_behind_box
        stand_on_floor(self.model, self.data, self._base_qadr, c.robot_xy, c.robot_yaw)
        self._lifted = False
        if self._stance is not None:
            self._stance.reset()
        return info

    def evaluate(self) -> TaskStatus:
        c = self.task_config
        d = self.data
        box_pos = d.xpos[self._box]
        reached = []
        wrists = d.xpos[[self._lwrist, self._rwrist]]
        if np.min(np.linalg.norm(wrists - box_pos, axis=1)) < c.sg1_distance:
            reached.append("sg1")
        if box_pos[2] > self._box_start_z + c.sg2_lift:
            reached.append("sg2")
            self._lifted = True
        bin_xy = d.xpos[self._bin, :2]
        if self._lifted and np.linalg.norm(box_pos[:2] - bin_xy) < c.sg3_distance:
            reached.append("sg3")
        in_bin = self.box_in_bin_footprint()
        if self.box_placed():
            reached.append("sg4")
            return TaskStatus(success=True, reached=tuple(reached))
        if self.leg_controller.fallen(d):
            return TaskStatus(failure_reason="fell", reached=tuple(reached))
        if box_pos[2] < c.drop_height and not in_bin:
            return TaskStatus(failure_reason="box_dropped", reached=tuple(reached))
        return TaskStatus(reached=tuple(reached))

    def task_privileged(self) -> dict:
        d = self.data
        # the box heading is taken within a quarter turn of the pelvis heading, wherever the
        # robot walks (a world-based heading sent both hands to the wrong side after a turn)
        pelvis_yaw = tf.yaw_of(d.xmat[self._pelvis].reshape(3, 3))
        return {
            **self._box_bin_privileged(pelvis_yaw),
            "shelf_height": self.task_config.shelf_height,
            "base_height_command": self.leg_controller.base_height,
            # where the robot stands: the feet midpoint does not sway with the pelvis
            "world_p_feet": d.xpos[self._feet].mean(axis=0),
            # stance commands: the goal the low level has stopped walking at, and the one
            # it has settled at
            "base_goal_arrived": None if self._stance is None else self._stance.arrived,
            "base_goal_reached": None if self._stance is None else self._stance.reached,
        }


class LocoManipStanceEnv(LocoManipEnv):
    """``equivdp3.sim.make("loco_manip_stance", condition=...)``: Task 1 whose command
    entries 16-18 are a pelvis goal (x, y, yaw in the world), walked to by
    ``robot.stance.StanceTracker`` every control step, instead of the locomotion policy's
    velocities (beyond the paper: the planner states where to stand, as it states where the
    wrists go, instead of integrating a walk open-loop)."""

    task = "loco_manip_stance"


class LocoManipWideEnv(LocoManipStanceEnv):
    """``equivdp3.sim.make("loco_manip_wide", condition=...)``: the stance variant with the
    box anywhere along the shelf (module doc)."""

    task = "loco_manip_wide"
    CONFIG = LocoManipWideConfig


class LocoManipLongEnv(LocoManipStanceEnv):
    """``equivdp3.sim.make("loco_manip_long", condition=...)``: the stance variant with the
    box along a 1.3 m shelf (module doc)."""

    task = "loco_manip_long"
    CONFIG = LocoManipLongConfig


class LocoManipDeepEnv(LocoManipStanceEnv):
    """``equivdp3.sim.make("loco_manip_deep", condition=...)``: the long shelf at a distance
    drawn per episode (module doc)."""

    task = "loco_manip_deep"
    CONFIG = LocoManipDeepConfig


def make_loco_manip_stance(condition: str = "id", **options) -> LocoManipStanceEnv:
    """Factory for ``sim.make``: as ``make_loco_manip``, with stance commands."""
    return make_task_env(LocoManipStanceEnv, LocoManipConfig, condition, options)


def make_loco_manip_wide(condition: str = "id", **options) -> LocoManipWideEnv:
    """Factory for ``sim.make``: as ``make_loco_manip_stance``, with the box along the shelf."""
    return make_task_env(LocoManipWideEnv, LocoManipWideConfig, condition, options)


def make_loco_manip_long(condition: str = "id", **options) -> LocoManipLongEnv:
    """Factory for ``sim.make``: as ``make_loco_manip_wide``, on the longer shelf."""
    return make_task_env(LocoManipLongEnv, LocoManipLongConfig, condition, options)


def make_loco_manip(condition: str = "id", **options) -> LocoManipEnv:
    """Factory for ``sim.make``: ``options`` override LocoManipConfig fields; ``max_steps``,
    ``contact`` (a ContactConfig or a preset name) and the other EnvConfig fields go to its
    EnvConfig."""
    return make_task_env(LocoManipEnv, LocoManipConfig, condition, options)


def make_loco_manip_deep(condition: str = "id", **options) -> LocoManipDeepEnv:
    """Factory for ``sim.make``: as ``make_loco_manip_long``, the shelf's distance drawn too."""
    return make_task_env(LocoManipDeepEnv, LocoManipDeepConfig, condition, options)
