"""The Task 2 expert: a real rollout succeeds; its segments are object-centric."""

import numpy as np
import pytest

from equivdp3 import geometry as tf
from equivdp3.spec import COMMAND_DIM

pytest.importorskip("mujoco")
from equivdp3 import (
    experts,  # noqa: E402
    sim,  # noqa: E402
)


@pytest.fixture(scope="module")
def env():
    return sim.make("pick_place", condition="id")


def test_expert_episode_succeeds_with_ordered_subgoals(env):
    from equivdp3.sim.record import SUBTASKS, rollout

    result = rollout(env, experts.make("pick_place", env), seed=7, cloud_every=8)
    assert result.success, result.meta
    pick, place = result.subgoals["pick"], result.subgoals["place"]
    assert pick is not None and place is not None and pick < place
    ends = [result.meta["subtask_ends"][s] for s in SUBTASKS]
    assert ends == sorted(ends) and ends[-1] == result.length
    assert np.isfinite(result.action).all() and result.action.shape == (result.length, COMMAND_DIM)
    again = rollout(env, experts.make("pick_place", env), seed=7, cloud_every=8)
    np.testing.assert_array_equal(again.action, result.action)  # the same seed, the same episode
    np.testing.assert_array_equal(again.state, result.state)


def test_segments_are_relative_to_the_object(env):
    env.reset(seed=0, capture_cloud=False)
    priv = env.privileged()
    moved = dict(priv)
    shift = tf.make_T([0.02, -0.01, 0.0], tf.rot_z(0.1))
    moved["world_T_box_upright"] = shift @ priv["world_T_box_upright"]
    expert = experts.make("pick_place", env)
    plan_a, plan_b = expert.plan(priv), expert.plan(moved)
    assert [s.name for s in plan_a] == [s.name for s in plan_b]
    for a, b in zip(plan_a, plan_b, strict=True):
        np.testing.assert_allclose(a.frame_T_left, b.frame_T_left)
        np.testing.assert_allclose(a.frame_T_right, b.frame_T_right)
    assert {s.frame for s in plan_a} == {"box_upright", "bin"}
    assert [s.subtask for s in plan_a][0] == "approach" and plan_a[-1].subtask == "place"


def test_policy_contract_chunks(env):
    obs, _ = env.reset(seed=0, capture_cloud=False)
    expert = experts.make("pick_place", env, n_action_steps=8)
    assert expert.n_obs_steps == 1 and expert.n_action_steps == 8
    chunk = expert.predict_action_chunk([obs])
    assert chunk.shape == (8, COMMAND_DIM) and np.isfinite(chunk).all()
    expert.reset()
    first = expert.select_action(obs)
    np.testing.assert_allclose(first, chunk[0])


@pytest.mark.parametrize("corner", [(0.22, 0.08, -0.70), (0.28, 0.08, 0.70)])
def test_expert_solves_the_wide_variant_at_its_range_corners(corner):
    """The wide range is only as wide as the expert can still solve: its corners."""
    from equivdp3.sim.record import rollout

    x, y, yaw = corner
    env = sim.make(
        "pick_place_wide", box_x=(x, x), box_y=(y, y), box_yaw=(yaw, yaw), box_yaw_ood=(0.8, 0.9)
    )
    result = rollout(env, experts.make("pick_place_wide", env), seed=3, cloud_every=8)
    assert result.success, result.meta


def test_expert_solves_both_layouts_of_the_sides_variant():
    """Mirrored, the right palm passes over the box and the carry goes left."""
    from equivdp3.sim.record import rollout

    env = sim.make("pick_place_sides")
    seeds = {"paper": 0, "mirrored": 3}  # seed 3 draws the mirrored layout
    for layout, seed in seeds.items():
        result = rollout(env, experts.make("pick_place_sides", env), seed=seed, cloud_every=8)
        assert env.episode_meta["layout"] == layout
        assert result.success, (layout, result.meta)
