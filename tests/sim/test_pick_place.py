"""Task 2 judging: success in the bin, box dropped, timeout, the pick subgoal."""

import numpy as np
import pytest

pytest.importorskip("mujoco")
from equivdp3 import sim  # noqa: E402


@pytest.fixture(scope="module")
def env():
    return sim.make("pick_place", condition="id", max_steps=30)


def _place_box(env, xyz, yaw=0.0):
    adr = env._box_qadr
    env.data.qpos[adr : adr + 7] = [*xyz, np.cos(yaw / 2), 0, 0, np.sin(yaw / 2)]
    env.data.qvel[env._box_dadr : env._box_dadr + 6] = 0
    env._mj.mj_forward(env.model, env.data)


def _run(env, steps):
    info = {}
    for _ in range(steps):
        _, _, terminated, truncated, info = env.step(env.hold_command(), capture_cloud=False)
        if terminated or truncated:
            return terminated, truncated, info
    return False, False, info


def test_box_resting_in_bin_is_success(env):
    env.reset(seed=0, capture_cloud=False)
    c = env.task_config
    floor_top = c.table_height + c.bin_wall_thickness
    _place_box(env, (*c.bin_xy, floor_top + c.box_size[2] / 2 + 0.002))
    terminated, truncated, info = _run(env, 20)
    assert terminated and not truncated
    assert info["success"] and info["failure_reason"] is None
    assert info["subgoals"]["place"] is not None


def test_box_on_table_is_not_success_and_times_out(env):
    env.reset(seed=1, capture_cloud=False)
    terminated, truncated, info = _run(env, 40)
    assert truncated and not terminated
    assert not info["success"] and info["failure_reason"] == "timeout"
    assert info["step"] == env.max_steps
    assert info["subgoals"] == {"pick": None, "place": None}


def test_box_off_the_table_is_dropped(env):
    env.reset(seed=2, capture_cloud=False)
    _place_box(env, (0.9, 0.9, 0.3))
    terminated, _, info = _run(env, 3)
    assert terminated and info["failure_reason"] == "box_dropped" and not info["success"]


def test_lifted_box_reaches_pick(env):
    env.reset(seed=3, capture_cloud=False)
    start = env.privileged()["world_T_box"][:3, 3]
    _place_box(env, (start[0], start[1], start[2] + 0.10))  # falls 2 mm in one step
    *_, info = env.step(env.hold_command(), capture_cloud=False)
    assert info["subgoals"]["pick"] == 1 and info["subgoals"]["place"] is None


def test_box_pose_and_mass_are_randomised_within_ranges(env):
    c = env.task_config
    seen = []
    for seed in range(6):
        env.reset(seed=seed, capture_cloud=False)
        x, y, z, yaw = env.episode_meta["box_start"]
        assert c.box_x[0] <= x <= c.box_x[1] and c.box_y[0] <= y <= c.box_y[1]
        assert c.box_yaw[0] <= yaw <= c.box_yaw[1]
        assert c.box_mass[0] <= env.episode_meta["box_mass"] <= c.box_mass[1]
        seen.append((x, y, yaw))
    assert len(set(seen)) == 6


def test_end_stage_names_where_an_episode_ended(env):
    """The failure taxonomy: judged from the last info and where the box is."""
    c = env.task_config
    floor_top = c.table_height + c.bin_wall_thickness
    env.reset(seed=4, capture_cloud=False)
    start = env.privileged()["world_T_box"][:3, 3].copy()
    *_, info = _run(env, 2)
    assert env.end_stage(info) == "never_lifted"
    lifted = {**info, "subgoals": {"pick": 1, "place": None}}
    assert env.end_stage(lifted) == "missed_bin"  # on the table again
    _place_box(env, (start[0], start[1], start[2] + 0.1))
    assert env.end_stage(lifted) == "held_short_of_bin"
    _place_box(env, (*c.bin_xy, floor_top + c.box_size[2] / 2 + 0.1))
    assert env.end_stage(lifted) == "held_over_bin"
    _place_box(env, (0.9, 0.9, 0.3))
    assert env.end_stage({**lifted, "failure_reason": "box_dropped"}) == "dropped"
    assert env.end_stage({**lifted, "success": True}) == "placed"


def test_without_end_on_success_the_episode_goes_on():
    """Recording runs past the first successful step (demos then show the release)."""
    env = sim.make("pick_place", condition="id", max_steps=30, end_on_success=False)
    env.reset(seed=0, capture_cloud=False)
    c = env.task_config
    _place_box(env, (*c.bin_xy, c.table_height + c.bin_wall_thickness + c.box_size[2] / 2 + 0.002))
    terminated, truncated, info = _run(env, 20)
    assert not terminated and not truncated and info["success"] and info["step"] == 20


def test_wide_variant_draws_box_poses_far_outside_the_paper_range():
    wide = sim.make("pick_place_wide", condition="id", max_steps=30)
    narrow = sim.make("pick_place", condition="id", max_steps=30).task_config
    c = wide.task_config
    assert wide.task == "pick_place_wide"
    for field in ("box_x", "box_y", "box_yaw"):
        lo, hi = getattr(c, field)
        n_lo, n_hi = getattr(narrow, field)
        assert hi - lo > 2 * (n_hi - n_lo), field
    starts = []
    for seed in range(40):
        wide.reset(seed=seed, capture_cloud=False)
        starts.append(wide.episode_meta["box_start"])
    x, y, _, yaw = np.array(starts).T
    assert c.box_x[0] <= x.min() and x.max() <= c.box_x[1]
    assert c.box_yaw[0] <= yaw.min() and yaw.max() <= c.box_yaw[1]
    # most episodes put the box where the paper's Task 2 never does
    outside = (x < narrow.box_x[0]) | (x > narrow.box_x[1]) | (y < narrow.box_y[0])
    outside |= (y > narrow.box_y[1]) | (np.abs(yaw) > narrow.box_yaw[1])
    assert outside.mean() > 0.8


def test_sides_variant_mirrors_box_and_bin_in_about_half_the_episodes():
    sides = sim.make("pick_place_sides", condition="id", max_steps=30)
    paper = sim.make("pick_place", condition="id", max_steps=30)
    layouts = []
    for seed in range(40):
        sides.reset(seed=seed, capture_cloud=False)
        paper.reset(seed=seed, capture_cloud=False)
        layout = sides.episode_meta["layout"]
        layouts.append(layout)
        sign = -1.0 if layout == "mirrored" else 1.0
        # the same seed draws the paper's box, reflected in the sagittal plane when mirrored
        x, y, z, yaw = paper.episode_meta["box_start"]
        np.testing.assert_allclose(sides.episode_meta["box_start"], [x, sign * y, z, sign * yaw])
        box, bin_ = sides.data.xpos[sides._box], sides.data.xpos[sides._bin]
        assert np.sign(box[1]) == sign and np.sign(bin_[1]) == -sign
        np.testing.assert_allclose(bin_ * (1, sign, 1), paper.data.xpos[paper._bin], atol=1e-12)
    assert 12 <= layouts.count("mirrored") <= 28
    sides.reset(seed=3, capture_cloud=False)
    first = sides.episode_meta["layout"]
    sides.reset(seed=3, capture_cloud=False)
    assert sides.episode_meta["layout"] == first  # the same seed, the same layout
