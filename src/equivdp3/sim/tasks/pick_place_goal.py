"""``pick_place_goal`` (beyond the paper): Task 2 whose goal only the cloud shows.

Two things let a planner that does not look solve the other Task 2 variants: the squeeze
grasp centres the box between the palms (``pick_place_wide``), and Arena's success counts a
box that is still held, tilted on a bin wall, as placed, as long as its centre is over the
inner footprint: the scripted expert aimed 13 cm beside the bin centre still succeeds 4/4
(docs/results/goal-task2/arena_leniency.py).
So here, per episode:

- box and bin swap sides with probability 1/2, as in ``pick_place_sides``;
- the bin's centre is drawn uniformly over the part of the table where the far palm,
  holding the box over the bin, stays within reach of its shoulder (about 15 x 19 cm, y
  mirrored with the layout): at fixed bin places the expert places 6/6 inside that region
  and at most 3/6 outside it (docs/results/goal-task2/bin_reach.py);
- success asks for the box *in* the bin: centre over the inner footprint, upright (tilt
  under ``rest_tilt``), its bottom on the bin floor (within ``rest_height``) and at rest.
  A box released over a wall or held against it does not count.

A planner that carries to the average bin place finds the box's footprint inside the walls
only when the bin happens to be near that average, on the side it guessed.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from equivdp3.sim.conditions import EpisodeConditions
from equivdp3.sim.exceptions import InvalidConfig
from equivdp3.sim.tasks.box_bin import make_task_env
from equivdp3.sim.tasks.pick_place import PickPlaceConfig, PickPlaceEnv


@dataclass(frozen=True)
class PickPlaceGoalConfig(PickPlaceConfig):
    """Task 2 with the bin drawn per episode and a box that must rest on its floor."""

    mirror_sides: bool = True
    # the bin centre (paper layout, box on the left): right of ``bin_y_max``, behind
    # ``bin_x_min`` (the bin's front wall on the table), and within ``reach_radius`` of
    # ``reach_centre``. That disc is where the far palm, which holds the box's left face over
    # the bin, stays within reach of its shoulder (module doc: measured at fixed bin places)
    bin_x_min: float = 0.28
    bin_y_max: float = -0.10
    reach_centre: tuple[float, float] = (0.075, 0.03)
    reach_radius: float = 0.38
    rest_tilt: float = 0.087  # rad (5 deg): the box's axis from vertical, when resting
    rest_height: float = 0.01  # m: the box bottom this close to the bin floor

    def __post_init__(self) -> None:
        super().__post_init__()
        (cx, cy), r = self.reach_centre, self.reach_radius
        if np.hypot(max(cx, self.bin_x_min) - cx, min(cy, self.bin_y_max) - cy) >= r:
            raise InvalidConfig("PickPlaceGoalConfig: the reach disc misses the bin region")
        if self.bin_y_max >= 0:
            raise InvalidConfig("PickPlaceGoalConfig.bin_y_max must lie right of the robot (< 0)")
        if self.rest_tilt <= 0 or self.rest_height <= 0:
            raise InvalidConfig("PickPlaceGoalConfig.rest_tilt and rest_height must be > 0")

    def draw_bin(self, rng: np.random.Generator) -> tuple[float, float]:
        """A bin centre uniform over the region (rejection sampling in its bounding box)."""
        (cx, cy), r = self.reach_centre, self.reach_radius
        while True:
            x, y = rng.uniform(self.bin_x_min, cx + r), rng.uniform(cy - r, self.bin_y_max)
            if (x - cx) ** 2 + (y - cy) ** 2 <= r**2:
                return float(x), float(y)


class PickPlaceGoalEnv(PickPlaceEnv):
    """``equivdp3.sim.make("pick_place_goal", condition=...)``."""

    task = "pick_place_goal"
    CONFIG = PickPlaceGoalConfig

    def reset_task(self, rng: np.random.Generator, conditions: EpisodeConditions) -> dict:
        drawn = super().reset_task(rng, conditions)  # box, then the layout: as pick_place_sides
        x, y = self.task_config.draw_bin(rng)
        if drawn["layout"] == "mirrored":
            y = -y
        self.model.body_pos[self._bin][:2] = x, y
        return {**drawn, "bin_start": [float(x), float(y)]}

    def box_placed(self) -> bool:
        """In the bin, not on it: over the inner footprint, upright, on the floor, at rest."""
        c = self.task_config
        d = self.data
        speed = float(np.linalg.norm(d.qvel[self._box_dadr : self._box_dadr + 3]))
        upright = d.xmat[self._box].reshape(3, 3)[2, 2] > np.cos(c.rest_tilt)
        bottom = d.xpos[self._box, 2] - c.box_size[2] / 2
        on_floor = abs(bottom - d.xpos[self._bin, 2]) < c.rest_height  # bin frame: floor top
        return speed < c.success_speed and upright and on_floor and self.box_in_bin_footprint()


def make_pick_place_goal(condition: str = "id", **options) -> PickPlaceGoalEnv:
    """Factory for ``sim.make``: as ``make_pick_place``, the bin drawn per episode."""
    return make_task_env(PickPlaceGoalEnv, PickPlaceGoalConfig, condition, options)
