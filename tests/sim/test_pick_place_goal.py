"""Task 2 goal: the bin drawn per episode, and success only for a box resting in it."""

import numpy as np
import pytest

pytest.importorskip("mujoco")
from equivdp3 import experts, sim  # noqa: E402
from equivdp3.sim.exceptions import InvalidConfig  # noqa: E402
from equivdp3.sim.record import rollout  # noqa: E402


@pytest.fixture(scope="module")
def env():
    return sim.make("pick_place_goal", condition="id")


def test_bin_is_drawn_in_the_reach_region_opposite_the_box(env):
    sides = sim.make("pick_place_sides", condition="id", max_steps=30)
    c = env.task_config
    places = []
    for seed in range(30):
        env.reset(seed=seed, capture_cloud=False)
        sides.reset(seed=seed, capture_cloud=False)
        meta = env.episode_meta
        # the same seed draws pick_place_sides' box and layout; the bin is drawn after them
        assert meta["layout"] == sides.episode_meta["layout"]
        np.testing.assert_allclose(meta["box_start"], sides.episode_meta["box_start"])
        x, y = meta["bin_start"]
        np.testing.assert_allclose(env.data.xpos[env._bin][:2], (x, y), atol=1e-12)
        assert np.sign(y) == -np.sign(meta["box_start"][1])
        assert x >= c.bin_x_min and abs(y) >= -c.bin_y_max
        assert np.hypot(x - c.reach_centre[0], -abs(y) - c.reach_centre[1]) <= c.reach_radius
        places.append((x, abs(y)))
    spread = np.ptp(places, axis=0)
    assert spread[0] > 0.10 and spread[1] > 0.12  # wider than the box's clearance in the bin
    env.reset(seed=4, capture_cloud=False)
    first = env.episode_meta["bin_start"]
    env.reset(seed=4, capture_cloud=False)
    assert env.episode_meta["bin_start"] == first


def _set_box(env, offset, tilt=0.0):
    """The box at ``offset`` from the bin's floor-top centre, tilted about its x axis."""
    adr = env._box_qadr
    pos = env.data.xpos[env._bin] + offset
    env.data.qpos[adr : adr + 7] = [*pos, np.cos(tilt / 2), np.sin(tilt / 2), 0, 0]
    env.data.qvel[env._box_dadr : env._box_dadr + 6] = 0
    env._mj.mj_forward(env.model, env.data)


def test_success_needs_the_box_upright_on_the_bin_floor(env):
    env.reset(seed=0, capture_cloud=False)
    h = env.task_config.box_size[2]
    _set_box(env, (0.0, 0.0, h / 2))
    assert env.box_placed()
    _set_box(env, (0.0, 0.0, h / 2 + 0.03))  # held above the floor
    assert not env.box_placed()
    _set_box(env, (0.0, 0.0, h / 2), tilt=np.radians(14))  # leaning, as on a wall
    assert not env.box_placed()
    _set_box(env, (0.14, 0.0, h / 2))  # centre outside the inner footprint
    assert not env.box_placed()


def test_config_rejects_a_region_out_of_reach():
    with pytest.raises(InvalidConfig, match="reach disc"):
        sim.make("pick_place_goal", reach_radius=0.1)


def test_expert_succeeds_and_aiming_at_the_average_bin_place_does_not(env):
    """The expert solves both layouts; carrying to where the bin lies on average on its
    side, it fails the same episode: the goal has to be seen."""
    for seed, layout in ((0, "paper"), (3, "mirrored")):
        result = rollout(env, experts.make("pick_place_goal", env), seed=seed, cloud_every=8)
        assert env.episode_meta["layout"] == layout
        assert result.success, (layout, result.meta)

    rng = np.random.default_rng(0)
    average = np.mean([env.task_config.draw_bin(rng) for _ in range(4000)], axis=0)
    truth = env.task_privileged

    def average_bin():
        out = truth()
        world_T_bin = out["world_T_bin"].copy()
        world_T_bin[:2, 3] = average[0], np.sign(world_T_bin[1, 3]) * abs(average[1])
        return {**out, "world_T_bin": world_T_bin}

    env.task_privileged = average_bin
    try:
        result = rollout(env, experts.make("pick_place_goal", env), seed=0, cloud_every=8)
    finally:
        del env.task_privileged
    assert not result.success
    bin_place = np.array(env.episode_meta["bin_start"])
    assert np.linalg.norm(bin_place - average) < 0.03  # a near miss, not a far one


def test_tight_variant_draws_the_same_episode_with_a_snugger_bin(env):
    tight = sim.make("pick_place_goal_tight", condition="id")
    inner = np.array(tight.task_config.bin_inner_xy)
    assert np.all(inner < env.task_config.bin_inner_xy)
    assert np.all(inner > env.task_config.box_size[:2])  # still room for the box
    for seed in (0, 3):
        env.reset(seed=seed, capture_cloud=False)
        tight.reset(seed=seed, capture_cloud=False)
        assert tight.episode_meta["bin_start"] == env.episode_meta["bin_start"]
        assert tight.episode_meta["layout"] == env.episode_meta["layout"]
    # a box dropped 2.75 cm off the bin centre in x (its bottom just over the walls) lands on
    # the loose bin's floor and on the snug bin's wall
    h = env.task_config.box_size[2]
    for e, placed in ((env, True), (tight, False)):
        e.reset(seed=0, capture_cloud=False)
        _set_box(e, (0.0275, 0.0, h / 2 + 0.04))
        for _ in range(300):
            e._mj.mj_step(e.model, e.data)
        assert bool(e.box_placed()) is placed
    result = rollout(tight, experts.make("pick_place_goal_tight", tight), seed=0, cloud_every=8)
    assert result.success, result.meta


def test_one_side_variant_keeps_the_paper_layout_and_draws_the_snug_bin_over_the_region():
    one = sim.make("pick_place_goal_oneside", condition="id")
    tight = sim.make("pick_place_goal_tight", condition="id")
    assert one.task_config.bin_inner_xy == tight.task_config.bin_inner_xy
    c = one.task_config
    places = []
    for seed in range(30):
        one.reset(seed=seed, capture_cloud=False)
        tight.reset(seed=seed, capture_cloud=False)
        meta = one.episode_meta
        assert meta["layout"] == "paper" and meta["box_start"][1] > 0
        if tight.episode_meta["layout"] == "paper":  # the box is drawn before the layout
            assert meta["box_start"] == tight.episode_meta["box_start"]
        x, y = meta["bin_start"]
        assert y < 0 and x >= c.bin_x_min and y <= c.bin_y_max
        assert np.hypot(x - c.reach_centre[0], y - c.reach_centre[1]) <= c.reach_radius
        places.append((x, y))
    spread = np.ptp(places, axis=0)
    assert spread[0] > 0.10 and spread[1] > 0.12
    result = rollout(one, experts.make("pick_place_goal_oneside", one), seed=0, cloud_every=8)
    assert result.success, result.meta
