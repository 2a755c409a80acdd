"""Task 1 env: seeded scene, walking under the command, cloud in the pelvis frame, judging."""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco")
pytest.importorskip("pink")

import equivdp3.sim as sim  # noqa: E402
from equivdp3 import geometry as tf  # noqa: E402
from equivdp3.sim.exceptions import InvalidConfig  # noqa: E402
from equivdp3.spec import Command, State  # noqa: E402


@pytest.fixture(scope="module")
def env():
    e = sim.make("loco_manip", condition="id")
    yield e
    e.close()


def _box_qpos(env):
    a = env._box_qadr
    return env.data.qpos[a : a + 7]


def _settle_box(env, pos, quat=(1.0, 0.0, 0.0, 0.0)):
    """Teleport the box at rest (a test set-up, not something a policy can do)."""
    _box_qpos(env)[:] = [*pos, *quat]
    env.data.qvel[env._box_dadr : env._box_dadr + 6] = 0.0
    env._mj.mj_forward(env.model, env.data)


def test_reset_is_seeded_and_in_range(env):
    c = env.task_config
    _, info = env.reset(seed=3, capture_cloud=False)
    start = env.episode_meta["box_start"]
    env.reset(seed=3, capture_cloud=False)
    assert env.episode_meta["box_start"] == start
    env.reset(seed=4, capture_cloud=False)
    assert env.episode_meta["box_start"] != start
    x, y, z, yaw = start
    assert c.box_x[0] <= x <= c.box_x[1] and c.box_y[0] <= y <= c.box_y[1]
    assert c.box_yaw[0] <= yaw <= c.box_yaw[1]
    assert z == pytest.approx(c.shelf_height + c.box_size[2] / 2)
    assert info["subgoals"] == {"sg1": None, "sg2": None, "sg3": None, "sg4": None}
    assert env.max_steps == 1800


def test_ood_widens_box_yaw():
    e = sim.make("loco_manip", condition="ood")
    c = e.task_config
    yaws = []
    for seed in range(4):
        e.reset(seed=seed, capture_cloud=False)
        yaws.append(abs(e.episode_meta["box_start"][3]))
    assert all(c.box_yaw_ood[0] <= y <= c.box_yaw_ood[1] for y in yaws)
    assert min(yaws) > c.box_yaw[1]


@pytest.mark.parametrize("end", [0, 1])
def test_the_long_shelf_keeps_the_box_on_it_and_in_view_at_either_end(end):
    """``loco_manip_long``: at each end of the box's range the box lies wholly on the shelf
    and a sizeable share of the start cloud falls on it (the cloud can say where it is)."""
    from equivdp3.sim.tasks.loco_manip import LocoManipLongConfig

    c = LocoManipLongConfig()
    y = c.box_y[end]
    e = sim.make("loco_manip_long", condition="id", box_y=(y, y))
    obs, _ = e.reset(seed=0)
    half_shelf, half_box = c.shelf_size_xy[1] / 2, c.box_size[1] / 2
    assert abs(y - c.shelf_center_xy[1]) + half_box < half_shelf
    priv = e.privileged()
    box = (tf.inv_T(priv["world_T_pelvis"]) @ priv["world_T_box_upright"])[:3, 3]
    pts = obs["point_cloud"]
    on_box = np.all(np.abs(pts[:, :2] - box[:2]) < [0.12, 0.14], axis=1)
    assert abs(box[1]) > 0.4 and on_box.sum() > 100
    e.close()


def test_stands_under_hold_then_walks_and_the_cloud_stays_egocentric(env):
    obs, _ = env.reset(seed=0, capture_cloud=True)
    assert obs["point_cloud"].shape == (1024, 3) and obs["state"].shape == (28,)
    base0 = obs["state"][State.BASE_POS].copy()
    box0 = _box_qpos(env)[:3].copy()
    hold = env.hold_command()
    for _ in range(150):  # 3 s
        obs, _, terminated, truncated, info = env.step(hold, capture_cloud=False)
        assert not terminated and not truncated
    base = obs["state"][State.BASE_POS]
    assert np.linalg.norm(base[:2] - base0[:2]) < 0.05 and base[2] > 0.7
    np.testing.assert_allclose(_box_qpos(env)[:3], box0, atol=1e-3)
    assert info["subgoals"]["sg1"] is None  # the hands start beyond 0.45 m of the box

    walk = hold.copy()
    walk[Command.BASE_VEL] = (0.0, 0.0, 0.6)  # turn in place, away from the shelf
    yaw0 = tf.yaw_of(tf.quat_to_mat(obs["state"][State.BASE_QUAT]))
    for _ in range(100):
        obs, _, terminated, _, info = env.step(walk, capture_cloud=False)
        assert not terminated, info
    yaw = tf.yaw_of(tf.quat_to_mat(obs["state"][State.BASE_QUAT]))
    assert 0.6 < yaw - yaw0 < 1.4  # 1.2 rad commanded; the policy tracks about 90 %
    obs, *_ = env.step(hold, capture_cloud=True)
    world_T_pelvis = tf.pose_to_T(obs["state"][State.BASE_POS.start : State.BASE_QUAT.stop])
    pelvis_T_world = tf.inv_T(world_T_pelvis)
    box_pelvis = (pelvis_T_world @ np.append(_box_qpos(env)[:3], 1.0))[:3]
    assert box_pelvis[1] < -0.2  # the box is now on the robot's right, in the pelvis frame
    assert np.all(np.isfinite(obs["point_cloud"]))


def test_subgoals_success_and_failures(env):
    c = env.task_config
    env.reset(seed=1, capture_cloud=False)
    hold = env.hold_command()
    start = _box_qpos(env)[:3].copy()

    # lifted in place (sg2), then moved over the bin and set down inside it (sg3, sg4)
    _settle_box(env, start + [0.0, 0.0, 0.10])
    _, _, terminated, _, info = env.step(hold, capture_cloud=False)
    assert info["subgoals"]["sg2"] == 1 and info["subgoals"]["sg3"] is None
    bin_xy = np.array(c.bin_xy)
    _settle_box(env, [*bin_xy, 0.02 + c.box_size[2] / 2 + 0.002])
    for _ in range(30):
        _, _, terminated, _, info = env.step(hold, capture_cloud=False)
        if terminated:
            break
    assert info["success"] and info["failure_reason"] is None
    assert info["subgoals"]["sg3"] is not None and info["subgoals"]["sg4"] == info["step"]

    # dropped on the floor outside the bin
    env.reset(seed=1, capture_cloud=False)
    _settle_box(env, [1.2, 0.6, c.box_size[2] / 2])
    _, _, terminated, _, info = env.step(env.hold_command(), capture_cloud=False)
    assert terminated and info["failure_reason"] == "box_dropped"
    assert info["subgoals"]["sg3"] is None  # never lifted: sg3 is gated on sg2

    # knocked over
    env.reset(seed=1, capture_cloud=False)
    b = env._base_qadr
    env.data.qpos[b + 3 : b + 7] = [np.cos(0.6), np.sin(0.6), 0.0, 0.0]  # 69 deg roll
    env._mj.mj_forward(env.model, env.data)
    _, _, terminated, _, info = env.step(env.hold_command(), capture_cloud=False)
    assert terminated and info["failure_reason"] == "fell"


def test_the_body_cannot_walk_through_the_shelf(env):
    """Legs, pelvis and torso collide with furniture: walking at the shelf is stopped there."""
    from equivdp3.sim.scene import BODY_BIT, TABLE_GEOM

    c = env.task_config
    front_face_x = c.shelf_center_xy[0] - c.shelf_size_xy[0] / 2
    m, d = env.model, env.data
    shelf_geoms = {m.geom(TABLE_GEOM).id} | set(np.flatnonzero(m.geom_conaffinity == BODY_BIT))
    body_geoms = set(np.flatnonzero(m.geom_contype == BODY_BIT))
    env.reset(seed=0, capture_cloud=False)
    walk = env.hold_command()
    walk[Command.BASE_VEL] = (0.6, 0.0, 0.0)
    touched, max_x = False, -np.inf
    for _ in range(300):  # 6 s: without the body bit the pelvis ends 0.27 m past the face
        obs, _, terminated, _, _ = env.step(walk, capture_cloud=False)
        max_x = max(max_x, obs["state"][State.BASE_POS][0])
        pairs = zip(d.contact.geom1, d.contact.geom2, strict=True)
        touched |= any({a, b} & body_geoms and {a, b} & shelf_geoms for a, b in pairs)
        if terminated:
            break
    assert touched
    assert max_x < front_face_x


def test_bad_options_are_named():
    with pytest.raises(InvalidConfig):
        sim.make("loco_manip", box_yaw=(0.3, 0.1))
    with pytest.raises(InvalidConfig):
        sim.make("loco_manip", no_such_option=1)
    with pytest.raises(InvalidConfig):
        sim.make("loco_manip", fixed_base=True)


def test_stance_commands_hold_and_walk_to_a_pelvis_goal():
    """``loco_manip_stance``: the hold command's base entries are the pelvis's pose; a goal is
    a pose, not a velocity (not clipped), and the low level walks there and stands."""
    env = sim.make("loco_manip_stance", condition="id")
    try:
        env.reset(seed=0, capture_cloud=False)
        hold = env.hold_command()
        start = tf.planar(env.privileged()["world_T_pelvis"])
        np.testing.assert_allclose(hold[Command.BASE_GOAL], start, atol=1e-12)
        for _ in range(20):
            _, _, _, _, info = env.step(hold, capture_cloud=False)
        assert env._stance.reached is not None
        assert np.hypot(*(tf.planar(env.privileged()["world_T_pelvis"])[:2] - start[:2])) < 0.02
        goal = hold.copy()
        goal[Command.BASE_GOAL] = start + [0.15, -0.10, -0.3]
        for _ in range(400):
            _, _, terminated, _, info = env.step(goal, capture_cloud=False)
            assert info["clipped"] == 0 and not terminated
        reached = env._stance.reached
        np.testing.assert_array_equal(env.privileged()["base_goal_arrived"], reached)
        np.testing.assert_allclose(reached, goal[Command.BASE_GOAL])
        pose = tf.planar(env.privileged()["world_T_pelvis"])
        # accepted inside ``settled`` (7 cm); the gait's last steps and sway add a few cm,
        # as on the expert's walks (the mimicgen walk test allows the same)
        assert np.hypot(*(pose[:2] - reached[:2])) < 0.15
        assert abs(tf.wrap_angle(pose[2] - reached[2])) < 0.15
    finally:
        env.close()


@pytest.mark.parametrize("corner", [(0, 0), (1, 1), (1, 0)])
def test_the_deep_shelf_carries_the_box_and_keeps_it_in_view(corner):
    """``loco_manip_deep``: the shelf stands wherever the box's x is drawn, with the box on it
    as on the fixed shelf, and the start cloud still holds the box at the far corners."""
    from equivdp3.sim.tasks.loco_manip import LocoManipDeepConfig

    c = LocoManipDeepConfig()
    x, y = c.box_x[corner[0]], c.box_y[corner[1]]
    e = sim.make("loco_manip_deep", condition="id", box_x=(x, x), box_y=(y, y))
    obs, _ = e.reset(seed=0)
    top = e.model.geom("table_top")
    shelf = e.data.geom_xpos[top.id]
    assert shelf[0] == pytest.approx(x + c.shelf_behind_box)
    front_edge = shelf[0] - top.size[0]
    assert front_edge < x - c.box_size[0] / 2  # the box's front face is on the shelf
    priv = e.privileged()
    box = (tf.inv_T(priv["world_T_pelvis"]) @ priv["world_T_box_upright"])[:3, 3]
    on_box = np.all(np.abs(obs["point_cloud"][:, :2] - box[:2]) < [0.12, 0.14], axis=1)
    assert on_box.sum() > 100, on_box.sum()
    e.close()


def test_the_deep_shelf_is_drawn_per_episode_and_refuses_an_overhang():
    from equivdp3.sim.tasks.loco_manip import LocoManipDeepConfig

    e = sim.make("loco_manip_deep", condition="id")
    xs = []
    for seed in range(4):
        e.reset(seed=seed, capture_cloud=False)
        xs.append(e.data.geom_xpos[e.model.geom("table_top").id][0])
    e.close()
    assert np.ptp(xs) > 0.05
    with pytest.raises(InvalidConfig, match="overhangs"):
        LocoManipDeepConfig(shelf_behind_box=0.2)
