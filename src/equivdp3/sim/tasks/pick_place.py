"""Task 2: fixed-base bimanual pick-and-place (re-creating the paper's G1 pick-and-place).

The pelvis is fixed at standing height; a light box (0.3-0.5 kg) stands on a table in front,
an open bin stands on the table to the robot's right. The robot squeezes the box between its
palm capsules (a friction grasp, no weld), lifts it, carries it over the bin and lowers it in.

Success (as IsaacLab Arena defines it): the box centre inside the bin's inner footprint, in
contact with the bin (normal force > 0.5 N) and slower than 0.1 m/s. Failures: the box
dropped (below the table top), timeout. Subgoals: ``pick`` (box more than 0.05 m above its
start height), ``place`` (success).

Geometry (world frame = pelvis frame at reset, the pelvis at z = 0.793) was chosen from IK
reachability with level wrists: at x about 0.2 m the hands reach y in [-0.39, 0.39] for
z in [0.13, 0.25] above the pelvis. The box is tall (0.24 m) so the palms grasp it 0.13 m
above the pelvis, the bin's walls are low (0.035 m) so the right palm, beside the box, clears
them, and the box is lowered into the bin at the height it was picked from. The arms start
raised above the table (``ready_left_wrist``); the waist is stiffened (``waist_gains``).

``pick_place_wide`` (beyond the paper) is the same scene with box poses drawn from a range
2.4x wider in x, 3.7x in y and 2.7x in yaw (6 x 11 cm and +-40 deg, against 2.5 x 3 cm and
+-15 deg), as wide as the scripted expert still solves. It was meant to defeat a planner
that does not look, and does not: the squeeze grasp centres and turns the box between the
palms, and the wrists' own positions tell when they meet it, so the blind control places
86 % of ID episodes at budget 10 (docs/results/wide-task2). Measured at fixed poses, 3 seeds each: 3/3
at every corner but (x 0.28, y 0.20, yaw -40 deg), 0/3, where the left arm runs out of
reach (hence y up to 0.19); at x 0.30 and yaw +-40 deg 0-3/3.

``pick_place_sides`` (beyond the paper) mirrors the whole layout in half the episodes, drawn
per episode: the box on the right, the bin on the left. The robot's start pose is the same
either way, so only the cloud tells which arm reaches over the box and where to carry it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from equivdp3 import geometry as tf
from equivdp3.robot import g1
from equivdp3.sim import scene
from equivdp3.sim.conditions import EpisodeConditions
from equivdp3.sim.env import EnvConfig, TaskStatus
from equivdp3.sim.exceptions import InvalidConfig
from equivdp3.sim.tasks.box_bin import BoxInBinEnv, check_box_ranges, make_task_env
from equivdp3.spec import TASK_SPECS


@dataclass(frozen=True)
class PickPlaceConfig:
    """Scene and randomisation ranges (metres, radians, kilograms)."""

    env: EnvConfig = field(
        default_factory=lambda: EnvConfig(max_steps=500, fixed_base=True, waist_gains=(400.0, 15.0))
    )
    table_height: float = 0.80
    table_center_xy: tuple[float, float] = (0.45, 0.0)  # front edge at x 0.15
    table_size_xy: tuple[float, float] = (0.6, 1.2)
    box_size: tuple[float, float, float] = (0.16, 0.20, 0.24)  # y is the squeezed side
    box_mass: tuple[float, float] = (0.3, 0.5)
    box_x: tuple[float, float] = (0.265, 0.29)
    box_y: tuple[float, float] = (0.14, 0.17)
    box_yaw: tuple[float, float] = (-0.26, 0.26)  # training range (about +-15 deg)
    box_yaw_ood: tuple[float, float] = (0.30, 0.50)  # |yaw| beyond training (17-29 deg)
    bin_xy: tuple[float, float] = (0.28, -0.18)  # back wall just on the table
    bin_inner_xy: tuple[float, float] = (0.22, 0.30)
    bin_wall_height: float = 0.035
    bin_wall_thickness: float = 0.015
    success_force: float = 0.5  # N
    success_speed: float = 0.1  # m/s
    pick_height: float = 0.05  # m above the start height
    # the episode starts with both wrists level at this pelvis-frame point (left; right
    # mirrored), above the table: the default pose's hands would sit in the table's edge
    ready_left_wrist: tuple[float, float, float] = (0.08, 0.28, 0.34)  # above the box top
    # draw per episode (probability 1/2) the mirrored layout: box and bin swap sides
    mirror_sides: bool = False

    def __post_init__(self) -> None:
        check_box_ranges(self)
        if not self.env.fixed_base:
            raise InvalidConfig("Task 2 is fixed-base: env.fixed_base must be True")


@dataclass(frozen=True)
class PickPlaceWideConfig(PickPlaceConfig):
    """Task 2 with box poses from a range 2.4-3.7x wider than the paper's (module doc)."""

    box_x: tuple[float, float] = (0.22, 0.28)
    box_y: tuple[float, float] = (0.08, 0.19)
    box_yaw: tuple[float, float] = (-0.70, 0.70)  # about +-40 deg
    box_yaw_ood: tuple[float, float] = (0.72, 0.85)  # 41-49 deg


@dataclass(frozen=True)
class PickPlaceSidesConfig(PickPlaceConfig):
    """Task 2 whose box and bin swap sides in half the episodes (module doc)."""

    mirror_sides: bool = True


class PickPlaceEnv(BoxInBinEnv):
    """``equivdp3.sim.make("pick_place", condition=...)``."""

    task = "pick_place"
    CONFIG = PickPlaceConfig
    SUBGOALS = TASK_SPECS["pick_place"].subgoals

    def __init__(self, config: PickPlaceConfig | None = None, condition: str = "id") -> None:
        self.task_config = config or self.CONFIG()
        super().__init__(self.task_config.env, condition)
        self._bind_box_and_bin()
        self._bin_pos = self.model.body_pos[self._bin].copy()

    def initial_pose(self) -> np.ndarray:
        """The default pose with the arms at the ready wrist targets (100 IK iterations)."""
        left = tf.make_T(self.task_config.ready_left_wrist, np.eye(3))
        right = tf.make_T(np.multiply(self.task_config.ready_left_wrist, (1, -1, 1)), np.eye(3))
        self.ik.reset(g1.DEFAULT_POSE[g1.ARMS])
        for _ in range(100):
            q_arm = self.ik.solve(left, right)
        q = g1.DEFAULT_POSE.copy()
        q[g1.ARMS] = q_arm
        return q

    def build_scene(self, spec) -> None:
        c = self.task_config
        scene.add_table(
            spec, center_xy=c.table_center_xy, size_xy=c.table_size_xy, height=c.table_height
        )
        scene.add_box(spec, size=c.box_size, mass=float(np.mean(c.box_mass)), contact=c.env.contact)
        scene.add_bin(
            spec,
            pos=(*c.bin_xy, c.table_height + c.bin_wall_thickness),
            yaw=0.0,
            inner_size_xy=c.bin_inner_xy,
            wall_height=c.bin_wall_height,
            wall=c.bin_wall_thickness,
        )
        scene.add_overview_camera(spec, pos=(1.45, -0.95, 1.55), target=(0.3, 0.0, 0.85))

    def reset_task(self, rng: np.random.Generator, conditions: EpisodeConditions) -> dict:
        c = self.task_config
        self._box_start_z = c.table_height + c.box_size[2] / 2
        drawn = self._place_box(rng, conditions, self._box_start_z)
        mirrored = c.mirror_sides and bool(rng.random() < 0.5)  # drawn last: seeds keep boxes
        self.model.body_pos[self._bin] = self._bin_pos * (1, -1 if mirrored else 1, 1)
        if mirrored:  # reflect the box in the robot's sagittal plane: y and yaw change sign
            q = self.data.qpos[self._box_qadr : self._box_qadr + 7]
            q[[1, 6]] *= -1
            x, y, z, yaw = drawn["box_start"]
            drawn["box_start"] = [x, -y, z, -yaw]
        return {**drawn, "layout": "mirrored" if mirrored else "paper"}

    def evaluate(self) -> TaskStatus:
        c = self.task_config
        box_z = self.data.xpos[self._box, 2]
        reached = ["pick"] if box_z > self._box_start_z + c.pick_height else []
        if self.box_placed():
            return TaskStatus(success=True, reached=(*reached, "place"))
        if box_z < c.table_height - 0.02 and not self.box_in_bin_footprint():
            return TaskStatus(failure_reason="box_dropped", reached=tuple(reached))
        return TaskStatus(reached=tuple(reached))

    def task_privileged(self) -> dict:
        return {**self._box_bin_privileged(0.0), "table_height": self.task_config.table_height}


def make_pick_place(condition: str = "id", **options) -> PickPlaceEnv:
    """Factory for ``sim.make``: ``options`` override PickPlaceConfig fields; EnvConfig fields
    (``max_steps``, ``contact`` or a preset name, ``ik`` or a backend name, ...) go to its
    EnvConfig."""
    return make_task_env(PickPlaceEnv, PickPlaceConfig, condition, options)


class PickPlaceWideEnv(PickPlaceEnv):
    """``equivdp3.sim.make("pick_place_wide", condition=...)``."""

    task = "pick_place_wide"
    CONFIG = PickPlaceWideConfig


def make_pick_place_wide(condition: str = "id", **options) -> PickPlaceWideEnv:
    """Factory for ``sim.make``: as ``make_pick_place``, with the wide box-pose ranges."""
    return make_task_env(PickPlaceWideEnv, PickPlaceWideConfig, condition, options)


class PickPlaceSidesEnv(PickPlaceEnv):
    """``equivdp3.sim.make("pick_place_sides", condition=...)``."""

    task = "pick_place_sides"
    CONFIG = PickPlaceSidesConfig


def make_pick_place_sides(condition: str = "id", **options) -> PickPlaceSidesEnv:
    """Factory for ``sim.make``: as ``make_pick_place``, box and bin on either side."""
    return make_task_env(PickPlaceSidesEnv, PickPlaceSidesConfig, condition, options)
