"""``pick_place_goal_oneside`` (beyond the paper): ``pick_place_goal_tight`` without the swap.

On ``pick_place_goal_tight`` the blind control stays near 0 %, but so do the sighted
planners' successes on the side their budget holds fewer demonstrations of: at budget 10
(6 mirrored, 4 paper-layout demos) EquivDP3 and PointNet each placed 7 of 22 mirrored
episodes and 1 of 28 paper-layout ones, EquivDP3 over three training seeds 13 of 66 and 5 of
84 (docs/results/goal-oneside/README.md). A side swap halves the demonstrations per bin
region and asks a guess a cloud answers at once, so it measures data per side more than
perception. Here the layout is always the paper's (box on
the left, bin on the right) and only the snug bin's place is drawn, over the same region:
what a planner must see is where the bin lies, and what a blind one can do is carry the box
to the bin's average place (the scripted expert doing that places 4 of 40,
docs/results/goal-oneside/average_bin.txt). Measured there: the blind control places 14 % and
20 % at budgets 10 and 25, EquivDP3 24 % and 38 %, PointNet 18 % and 30 %; without the swap
the blind control is over the issue's 10 %.
"""

from __future__ import annotations

from dataclasses import dataclass

from equivdp3.sim.tasks.box_bin import make_task_env
from equivdp3.sim.tasks.pick_place_goal_tight import (
    PickPlaceGoalTightConfig,
    PickPlaceGoalTightEnv,
)


@dataclass(frozen=True)
class PickPlaceGoalOneSideConfig(PickPlaceGoalTightConfig):
    mirror_sides: bool = False


class PickPlaceGoalOneSideEnv(PickPlaceGoalTightEnv):
    """``equivdp3.sim.make("pick_place_goal_oneside", condition=...)``."""

    task = "pick_place_goal_oneside"
    CONFIG = PickPlaceGoalOneSideConfig


def make_pick_place_goal_oneside(condition: str = "id", **options) -> PickPlaceGoalOneSideEnv:
    """Factory for ``sim.make``: ``pick_place_goal_tight`` on the paper's layout only."""
    return make_task_env(PickPlaceGoalOneSideEnv, PickPlaceGoalOneSideConfig, condition, options)
