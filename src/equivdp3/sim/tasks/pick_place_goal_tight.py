"""``pick_place_goal_tight`` (beyond the paper): ``pick_place_goal`` with a snugger bin.

On ``pick_place_goal`` a planner that never sees the bin can still carry the box to the
bin's average place on one side and place it whenever the drawn bin lies near there: the
scripted expert doing that, told the side, places 9 of 40 episodes, so a blind planner that
guesses the side is bounded near 11 %, above the issue's 10 %. What it gets is the clearance
the bin leaves around the box (3 cm in x, 5 cm in y). Here the bin's inner footprint is
0.21 x 0.26 m (2.5 and 3 cm of clearance): the expert still places 60 of 60, and told the
side but aiming at the average place 4 of 40 (docs/results/goal-tight/README.md). Region,
layouts and the resting test are ``pick_place_goal``'s.
"""

from __future__ import annotations

from dataclasses import dataclass

from equivdp3.sim.tasks.box_bin import make_task_env
from equivdp3.sim.tasks.pick_place_goal import PickPlaceGoalConfig, PickPlaceGoalEnv


@dataclass(frozen=True)
class PickPlaceGoalTightConfig(PickPlaceGoalConfig):
    bin_inner_xy: tuple[float, float] = (0.21, 0.26)


class PickPlaceGoalTightEnv(PickPlaceGoalEnv):
    """``equivdp3.sim.make("pick_place_goal_tight", condition=...)``."""

    task = "pick_place_goal_tight"
    CONFIG = PickPlaceGoalTightConfig


def make_pick_place_goal_tight(condition: str = "id", **options) -> PickPlaceGoalTightEnv:
    """Factory for ``sim.make``: ``pick_place_goal`` with the snugger bin."""
    return make_task_env(PickPlaceGoalTightEnv, PickPlaceGoalTightConfig, condition, options)
