"""Task 1 (walking): stance re-targeting reproduces the source's stances in its own scene, and
generated attempts (new scenes) walk, grasp, carry and place, with velocity commands and with
stance commands (``loco_manip_stance``)."""

from __future__ import annotations

import numpy as np
import pytest

from equivdp3.geometry import planar
from equivdp3.mimicgen import retarget as rt
from equivdp3.mimicgen.annotation import subtasks_for
from equivdp3.mimicgen.config import EpisodeConfig
from equivdp3.mimicgen.episode import AttemptRunner
from equivdp3.mimicgen.navigation import StanceWalker
from equivdp3.mimicgen.sources import source_from_rollout
from equivdp3.spec import Command, State


@pytest.fixture(scope="module", params=["loco_manip", "loco_manip_stance"])
def task(request):
    return request.param


@pytest.fixture(scope="module")
def env(task):
    from equivdp3 import sim

    return sim.make(task)


@pytest.fixture(scope="module")
def source(env, task):
    """One expert episode recorded in memory (clouds are not needed for re-targeting)."""
    from equivdp3 import experts
    from equivdp3.sim.record import rollout

    result = rollout(env, experts.make(task, env), seed=0, cloud_every=10**9)
    return source_from_rollout("expert#0", result, task)


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


def test_stance_goals_in_the_source_scene_are_the_source_stances(source, env):
    env.reset(seed=source.meta["seed"], capture_cloud=False)
    priv = env.privileged()
    walker = StanceWalker(env)
    span = source.span("walk_to_box")
    world_T_box_src = source.frame_pose("box_upright", span.start)
    for name, _start, stop in span.segments:
        nav = walker.retargeted(name, "box_upright", source, world_T_box_src, stop)
        goal = planar(priv["world_T_box_upright"] @ nav.frame_T_goal)
        np.testing.assert_allclose(goal, planar(source.world_T_pelvis[stop - 1]), atol=1e-5)
    carry = source.span("carry")
    name, _start, stop = carry.segments[0]
    nav = walker.retargeted(name, "bin", source, source.frame_pose("bin", carry.start), stop)
    assert nav.moved == "box"  # the carried box is aimed over the bin, as the source's was
    box_goal = planar(priv["world_T_bin"] @ nav.frame_T_goal)
    np.testing.assert_allclose(
        box_goal, planar(source.frame_pose("box_upright", stop - 1)), atol=1e-5
    )


def test_attempts_in_the_source_scene_and_a_new_scene_succeed(source, env, task):
    config = EpisodeConfig(noise=0.0, interpolation_steps=0, tail_steps=60)
    runner = AttemptRunner(env, [source], subtasks_for(task), config)
    same = runner.execute(source.meta["seed"], np.random.default_rng(0))
    assert same.success, same.failure_reason
    ready = source.span("ready")
    np.testing.assert_allclose(  # before any walking, the source commands come back exactly
        same.commands[ready.start : ready.stop],
        source.commands[ready.start : ready.stop],
        atol=1e-6,
    )
    walk = next(s for s in same.subtasks if s["name"] == "walk_to_box")
    reached = same.states[walk["stop"]]
    src_stance = planar(source.world_T_pelvis[source.span("walk_to_box").stop - 1])
    pose = planar(rt.world_T_pelvis_from_state(reached[None]))[0]
    # the walk reaches the source's stance up to the walking controller's precision (its
    # engage step can run to the step limit a few cm off; the arms absorb that)
    assert np.hypot(*(pose[:2] - src_stance[:2])) < 0.15
    assert abs(_wrap(pose[2] - src_stance[2])) < 0.2
    assert reached[State.BASE_POS][2] > 0.6  # standing

    new = AttemptRunner(env, [source], subtasks_for(task), seed=0).run(0)
    assert new.env_meta["box_start"] != same.env_meta["box_start"]
    assert new.success, new.failure_reason
    assert [s["name"] for s in new.subtasks] == [s.name for s in subtasks_for(task)]
    assert set(new.env_subgoals) == {"sg1", "sg2", "sg3", "sg4"}
    assert all(v is not None for v in new.env_subgoals.values())
    if task == "loco_manip_stance":  # the base entries are goals of the new scene, held
        # while the hands work: the grasp's goal is the walk's last one
        grasp = next(s for s in new.subtasks if s["name"] == "grasp")
        goals = new.commands[grasp["start"] : grasp["stop"], Command.BASE_GOAL]
        walked = new.commands[grasp["start"] - 1, Command.BASE_GOAL]
        np.testing.assert_array_equal(goals, np.broadcast_to(walked, goals.shape))
        pose = planar(rt.world_T_pelvis_from_state(new.states[grasp["start"]][None]))[0]
        assert np.hypot(*(pose[:2] - walked[:2])) < 0.1
