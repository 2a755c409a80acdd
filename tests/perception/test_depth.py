"""From a depth image to the planner's cloud: clear errors for bad input, and the cloud from
MuJoCo's rendered depth image of the head camera matches the simulator's ray-cast cloud."""

from __future__ import annotations

import numpy as np
import pytest

from equivdp3.perception import DepthInputError, Intrinsics, cloud_from_depth
from equivdp3.perception.depth import depth_in_metres, unproject
from equivdp3.sim.camera import CameraConfig

K = Intrinsics.from_fov(106, 80, (87.0, 58.0))


def test_units_shapes_and_intrinsics_are_checked():
    mm = np.full((80, 106), 600, dtype=np.uint16)
    np.testing.assert_allclose(depth_in_metres(mm), 0.6)
    np.testing.assert_allclose(depth_in_metres(mm.astype(np.float32), units="mm"), 0.6)
    holes = depth_in_metres(np.array([[0, 500]], dtype=np.uint16))
    assert np.isnan(holes[0, 0]) and holes[0, 1] == 0.5  # 0 = no return
    with pytest.raises(DepthInputError, match="millimetres"):
        depth_in_metres(mm.astype(np.float32))  # mm stored as floats, read as metres
    with pytest.raises(DepthInputError, match=r"\(H, W\)"):
        depth_in_metres(np.zeros((80, 106, 3)))
    with pytest.raises(DepthInputError, match="negative"):
        depth_in_metres(-np.ones((2, 2)))
    with pytest.raises(DepthInputError, match="intrinsics are for"):
        unproject(np.ones((79, 106)), K)
    with pytest.raises(DepthInputError, match="cx"):
        Intrinsics(106, 80, 55.0, 72.0, 300.0, 40.0)
    with pytest.raises(DepthInputError, match="lack"):
        Intrinsics.from_json({"fx": 1.0})
    assert Intrinsics.from_json({**K.to_json(), "ppx": 1.0, "ppy": 2.0}) == K  # cx wins
    with pytest.raises(DepthInputError, match="4x4"):
        cloud_from_depth(mm, K, np.eye(3), CameraConfig())
    bad = np.eye(4)
    bad[0, 0] = 2.0
    with pytest.raises(DepthInputError, match="rotation"):
        cloud_from_depth(mm, K, bad, CameraConfig())


def test_a_flat_wall_lands_where_the_camera_looks():
    """A wall 0.6 m ahead of a level camera 0.5 m above the pelvis: every point at x = 0.6."""
    cfg = CameraConfig(crop_min=(0.1, -1.0, -1.0), crop_max=(1.0, 1.0, 1.0))
    pose = np.eye(4)
    pose[:3, 3] = (0.0, 0.0, 0.5)
    cloud, warnings = cloud_from_depth(np.full((80, 106), 0.6), K, pose, cfg)
    assert cloud.shape == (1024, 3) and cloud.dtype == np.float32 and not warnings
    np.testing.assert_allclose(cloud[:, 0], 0.6, atol=1e-6)
    half_width = 0.6 * np.tan(np.deg2rad(87.0) / 2)
    assert 0.9 * half_width < cloud[:, 1].max() <= half_width  # y left, to the image edge
    empty, warnings = cloud_from_depth(np.zeros((80, 106), np.uint16), K, pose, cfg)
    assert np.isfinite(empty).all() and "no point" in warnings[0]


def test_rendered_depth_gives_the_ray_cast_cloud():
    """The image path on MuJoCo's own rendering of the head camera against the ray caster,
    at a pre-grasp pose of Task 2 (the box and both hands in view). Rendered depth equals the
    rays' to 0.6 mm at 99 % of pixels (meshes tessellate the capsules; silhouettes differ
    by a pixel), and farthest-point sampling picks different points from two nearly equal
    sets, so the two 1024-point clouds are compared to each other (Chamfer, a fraction of the
    ~9 mm ray spacing) and to the dense ray-cast surface (within 5 mm)."""
    from equivdp3.sim.render import choose_gl_backend

    if not choose_gl_backend():
        pytest.skip("no headless OpenGL backend (EGL or OSMesa) here")
    from dataclasses import replace

    from scipy.spatial import cKDTree

    from equivdp3 import experts, sim
    from equivdp3.sim.camera import EgocentricCamera

    env = sim.make("pick_place")
    obs, _ = env.reset(seed=4)
    expert = experts.make("pick_place", env)
    expert.reset()
    for _ in range(40):
        obs, *_ = env.step(expert.select_action(obs))
    ray_cloud, _ = env.capture_cloud()
    pelvis_T_camera, gravity_R_pelvis = env.head_camera_pose()
    cfg = env.camera_config
    cloud, warnings = cloud_from_depth(
        env.render_depth(),
        cfg.intrinsics(),
        pelvis_T_camera,
        cfg,
        gravity_R_pelvis=gravity_R_pelvis,
    )
    assert not warnings
    d_ab = cKDTree(ray_cloud).query(cloud)[0]
    d_ba = cKDTree(cloud).query(ray_cloud)[0]
    chamfer = 0.5 * (d_ab.mean() + d_ba.mean())
    within_5mm = (np.concatenate([d_ab, d_ba]) < 0.005).mean()
    every_ray = replace(cfg, num_points=cfg.width * cfg.height)
    dense, _ = EgocentricCamera(env.model, every_ray).capture(env.data, np.random.default_rng(0))
    on_surface = (cKDTree(np.unique(dense, axis=0)).query(cloud)[0] < 0.005).mean()
    print(
        f"symmetric Chamfer {chamfer * 1e3:.2f} mm, {100 * within_5mm:.1f} % within 5 mm; "
        f"{100 * on_surface:.1f} % within 5 mm of the dense ray-cast points"
    )
    assert chamfer < 4e-3 and on_surface > 0.98
