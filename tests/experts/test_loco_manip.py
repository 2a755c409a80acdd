"""Task 1 expert: object-centric navigation goals, and one full closed-loop episode."""

from __future__ import annotations

import numpy as np
import pytest

from equivdp3.experts.exceptions import ExpertError
from equivdp3.experts.loco_manip import LocoManipExpert, LocoManipExpertConfig, Navigate
from equivdp3.geometry import planar, planar_T
from equivdp3.spec import Command


class _FakeEnv:
    task = "loco_manip"

    def __init__(self, priv):
        self.priv = priv

    def privileged(self):
        return self.priv


def _priv(world_T_box, world_T_pelvis=None):
    return {
        "step": 0,
        "world_T_pelvis": planar_T(0.0, 0.18, 0.0) if world_T_pelvis is None else world_T_pelvis,
        "world_T_box_upright": world_T_box,
        "world_T_bin": planar_T(-0.25, -1.63, np.pi),
        "box_size": np.array([0.2, 0.25, 0.2]),
    }


def test_navigation_goals_retarget_with_their_frame():
    box = planar_T(0.58, 0.18, 0.1)
    expert = LocoManipExpert(_FakeEnv(_priv(box)))
    approach = Navigate("approach", "approach", "box_upright", planar_T(-0.45, 0.0, 0.0))
    goal = expert.goal_pose(approach, _priv(box))
    np.testing.assert_allclose(goal, planar(box @ planar_T(-0.45, 0, 0)), atol=1e-12)
    # re-targeting: moving the box by T moves the stance by the same T
    T = planar_T(0.1, -0.3, 0.4)
    moved = expert.goal_pose(approach, _priv(T @ box))
    np.testing.assert_allclose(moved, planar(T @ box @ planar_T(-0.45, 0, 0)), atol=1e-12)


def test_carry_stance_puts_the_held_box_on_its_goal():
    world_T_pelvis = planar_T(0.1, 0.2, -1.0)
    pelvis_T_box = planar_T(0.33, 0.02, 0.05)
    priv = _priv(world_T_pelvis @ pelvis_T_box, world_T_pelvis)
    expert = LocoManipExpert(_FakeEnv(priv))
    carry = Navigate("carry", "carry", "bin", planar_T(0, 0, np.pi / 2), moved="box")
    expert._begin_navigation(carry, priv)
    goal = planar_T(*expert.goal_pose(carry, priv))
    box_at_goal = goal @ pelvis_T_box
    np.testing.assert_allclose(
        planar(box_at_goal), planar(priv["world_T_bin"] @ carry.frame_T_goal), atol=1e-9
    )


def test_bad_configs_and_env_are_named():
    with pytest.raises(ExpertError):
        LocoManipExpertConfig(stance_grasp=0.5, stance_far=0.45)
    with pytest.raises(ExpertError):
        Navigate("x", "approach", "bin", planar_T(0, 0, 0), moved="hands")
    env = _FakeEnv({})
    env.task = "pick_place"
    with pytest.raises(ExpertError):
        LocoManipExpert(env)


def _expert_episode(task: str, seed: int = 0, **options):
    """One expert episode; returns the expert and the last info."""
    pytest.importorskip("mujoco")
    import equivdp3.sim as sim
    from equivdp3 import experts

    env = sim.make(task, condition="id", **options)
    expert = experts.make(task, env)
    obs, info = env.reset(seed=seed, capture_cloud=False)
    expert.reset()
    for _ in range(env.max_steps):
        command = expert.select_action(obs)
        assert np.all(command[Command.HANDS] == 0.0)  # hands open, as the paper's Task 1
        obs, _, terminated, truncated, info = env.step(command, capture_cloud=False)
        if terminated or truncated:
            break
    env.close()
    return expert, info


@pytest.mark.slow
@pytest.mark.parametrize("task", ["loco_manip", "loco_manip_stance"])
def test_expert_completes_an_episode(task):
    expert, info = _expert_episode(task)
    assert info["success"], info
    sg = info["subgoals"]
    assert sg["sg1"] < sg["sg2"] < sg["sg3"] <= sg["sg4"] == info["step"]
    names = [name for name, *_ in expert.segment_log]
    assert names[:6] == ["ready", "approach", "engage", "pregrasp", "squeeze", "lift"]
    assert names[6:8] == ["back_off", "carry"]
    ends = expert.subtask_ends
    assert ends["approach"] < ends["grasp"] < ends["carry"] < ends["place"]


@pytest.mark.slow
@pytest.mark.parametrize("box_y", [-0.06, 0.42])
def test_expert_solves_the_wide_variant_at_either_end_of_the_shelf(box_y):
    """``loco_manip_wide``: the box at the ends of its range along the shelf."""
    _, info = _expert_episode("loco_manip_wide", box_y=(box_y, box_y))
    assert info["success"], info


@pytest.mark.slow
@pytest.mark.parametrize("box_y", [-0.27, 0.63])
def test_expert_solves_most_episodes_at_either_end_of_the_long_shelf(box_y):
    """``loco_manip_long``: the box at the ends of its range, seeds 0-4. Measured: 5 of 5 at
    the left end, 3 of 5 at the right (two boxes dropped near the bin), 98 of 100 over the
    whole range (README)."""
    wins = [_expert_episode("loco_manip_long", seed, box_y=(box_y, box_y))[1] for seed in range(5)]
    assert sum(info["success"] for info in wins) >= 3, wins


@pytest.mark.slow
@pytest.mark.parametrize("box_x", [0.50, 1.00])
def test_expert_solves_the_deep_variant_at_the_near_and_far_shelf(box_x):
    """``loco_manip_deep``: the shelf at either end of its distances, the box at the far end
    of the shelf from the robot's line, seeds 0-2."""
    wins = [
        _expert_episode("loco_manip_deep", seed, box_x=(box_x, box_x), box_y=(0.63, 0.63))[1]
        for seed in range(3)
    ]
    assert sum(info["success"] for info in wins) >= 2, wins
