"""The head camera: depths against analytic geometry, frames, the cloud's shape and content,
seeding, padding, the empty-view fallback and the camera-condition SIM(3) perturbation."""

from __future__ import annotations

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from scipy.spatial.transform import Rotation  # noqa: E402

from equivdp3.robot.assets import load_g1_spec  # noqa: E402
from equivdp3.sim.camera import CameraConfig, CloudPerturbation, EgocentricCamera  # noqa: E402
from equivdp3.sim.exceptions import CameraConfigError, CameraMountError  # noqa: E402

LEGS = [-0.312, 0.0, 0.0, 0.669, -0.363, 0.0]
LEFT_ARM = [0.2, 0.2, 0.0, 0.6, 0.0, 0.0, 0.0]
RIGHT_ARM = [0.2, -0.2, 0.0, 0.6, 0.0, 0.0, 0.0]
BOX_CENTER = np.array([0.40, 0.05, 0.90])
BOX_HALF = np.array([0.10, 0.125, 0.10])


def _scene(table: bool = True, box: bool = True):
    """G1 at its default standing joint angles, a floor, optionally a table (top at 0.80 m)
    and a static box on it; all scene geoms in group 0."""
    spec = load_g1_spec()
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05])
    if table:
        body = spec.worldbody.add_body(name="table", pos=[0.55, 0.0, 0.4])
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.25, 0.5, 0.4])
    if box:
        body = spec.worldbody.add_body(name="box", pos=BOX_CENTER.tolist())
        body.add_geom(type=mujoco.mjtGeom.mjGEOM_BOX, size=BOX_HALF.tolist())
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qpos[7:13] = LEGS
    data.qpos[13:19] = LEGS
    data.qpos[22:29] = LEFT_ARM
    data.qpos[29:36] = RIGHT_ARM
    mujoco.mj_forward(model, data)
    return model, data


@pytest.fixture(scope="module")
def table_scene():
    return _scene()


def _pelvis(model, data):
    pid = model.body("pelvis").id
    return data.xpos[pid].copy(), data.xmat[pid].reshape(3, 3).copy()


def test_mount_matches_the_urdf_camera_in_the_pelvis_frame(table_scene):
    model, data = table_scene
    cam = EgocentricCamera(model)
    p, R = _pelvis(model, data)
    world_T_camera = cam.world_T_camera(data)
    pelvis_p_camera = R.T @ (world_T_camera[:3, 3] - p)
    axis = R.T @ world_T_camera[:3, 0]
    np.testing.assert_allclose(pelvis_p_camera, [0.0537, 0.0175, 0.4739], atol=2e-4)
    np.testing.assert_allclose(axis, [0.674, 0.0, -0.738], atol=1e-3)


def _ray_box(origin, dirs, center, half):
    """Slab-method entry distance along each ray (in units of the ray vector), inf if missed."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t1 = (center - half - origin) / dirs
        t2 = (center + half - origin) / dirs
    t_near = np.minimum(t1, t2).max(axis=1)
    t_far = np.maximum(t1, t2).min(axis=1)
    return np.where((t_near <= t_far) & (t_near > 0), t_near, np.inf)


def test_depth_matches_analytic_floor_and_box():
    model, data = _scene(table=False)
    cfg = CameraConfig(geomgroups=(0,), min_range=0.0, max_range=10.0, width=40, height=30)
    frame = EgocentricCamera(model, cfg).cast(data)
    o, v = frame.world_p_camera, frame.directions_world
    with np.errstate(divide="ignore"):
        t_floor = np.where(v[:, 2] < 0, -o[2] / v[:, 2], np.inf)
    expected = np.minimum(t_floor, _ray_box(o, v, BOX_CENTER, BOX_HALF))
    expected[expected > cfg.max_range] = np.inf
    depth = frame.depth.reshape(-1)
    assert np.array_equal(np.isinf(depth), np.isinf(expected))
    hit = np.isfinite(expected)
    assert hit.sum() > 0.5 * hit.size
    assert (np.isfinite(_ray_box(o, v, BOX_CENTER, BOX_HALF))).sum() > 20  # the box is in view
    np.testing.assert_allclose(depth[hit], expected[hit], atol=1e-6)
    # depth is measured along the optical axis: the unprojected point's camera-x equals it
    points = o + depth[hit, None] * v[hit]
    np.testing.assert_allclose((points - o) @ frame.world_R_camera[:, 0], depth[hit], atol=1e-9)


def test_cloud_is_finite_cropped_deterministic_and_keeps_the_box(table_scene):
    model, data = table_scene
    cam = EgocentricCamera(model)
    cloud, warnings = cam.capture(data, np.random.default_rng(0))
    again, _ = cam.capture(data, np.random.default_rng(1))
    assert cloud.shape == (1024, 3) and cloud.dtype == np.float32
    assert np.isfinite(cloud).all() and not warnings
    np.testing.assert_array_equal(cloud, again)  # no noise: the rng does not matter
    assert len(np.unique(cloud, axis=0)) == 1024
    lo, hi = np.array(cam.config.crop_min), np.array(cam.config.crop_max)
    assert ((cloud >= lo - 1e-6) & (cloud <= hi + 1e-6)).all()  # upright pelvis: g = pelvis
    p, R = _pelvis(model, data)
    box_pelvis = R.T @ (BOX_CENTER - p)
    on_box = np.all(np.abs(cloud - box_pelvis) <= BOX_HALF + 1e-4, axis=1)
    assert on_box.sum() > 500  # the table plane is cropped away, the box dominates


def test_crop_is_gravity_aligned_and_points_are_in_the_pelvis_frame():
    model, data = _scene()
    tilt = Rotation.from_euler("xyz", [0.05, 0.14, 0.3])  # ~8 deg pitch, some roll and yaw
    x, y, z, w = tilt.as_quat()
    data.qpos[3:7] = [w, x, y, z]
    mujoco.mj_forward(model, data)
    cam = EgocentricCamera(model)
    cloud, _ = cam.capture(data, np.random.default_rng(0))
    p, R = _pelvis(model, data)
    points_world = cloud.astype(np.float64) @ R.T + p
    yaw = tilt.as_euler("ZYX")[0]
    points_gravity = (points_world - p) @ Rotation.from_euler("z", yaw).as_matrix()
    lo, hi = np.array(cam.config.crop_min), np.array(cam.config.crop_max)
    assert ((points_gravity >= lo - 1e-5) & (points_gravity <= hi + 1e-5)).all()
    # nose-down pitch lifts the table top (world z 0.80) above z = 0.02 in the pelvis frame, so
    # a pelvis-frame crop would keep it; the gravity-aligned crop drops it
    assert points_world[:, 2].min() > 0.805
    table_pelvis = (np.array([0.4, 0.0, 0.80]) - p) @ R
    assert table_pelvis[2] > lo[2]
    # the returned points are in the pelvis frame, not the gravity-aligned one
    assert np.abs(points_gravity - cloud).max() > 0.02


def test_culling_geoms_outside_the_view_changes_no_point():
    spec = load_g1_spec()
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05])
    table = spec.worldbody.add_body(name="table", pos=[0.55, 0.0, 0.4])
    table.add_geom(name="table", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.25, 0.5, 0.4])
    box = spec.worldbody.add_body(name="box", pos=BOX_CENTER.tolist())
    box.add_geom(name="box", type=mujoco.mjtGeom.mjGEOM_BOX, size=BOX_HALF.tolist())
    far = spec.worldbody.add_body(name="shelf", pos=[1.6, 0.3, 1.0], euler=[0, 0, 0.4])
    far.add_geom(name="shelf", type=mujoco.mjtGeom.mjGEOM_BOX, size=[0.2, 0.4, 0.3])
    model = spec.compile()
    data = mujoco.MjData(model)
    data.qpos[7:13] = LEGS
    data.qpos[13:19] = LEGS
    data.qpos[22:36] = [-0.8, 0.2, 0, 0.3, 0, 0, 0, -0.8, -0.2, 0, 0.3, 0, 0, 0]  # reaching
    tilt = Rotation.from_euler("xyz", [0.03, 0.08, -0.2])
    x, y, z, w = tilt.as_quat()
    data.qpos[3:7] = [w, x, y, z]
    mujoco.mj_forward(model, data)
    culled = EgocentricCamera(model)
    plain = EgocentricCamera(model, CameraConfig(cull_outside_view=False))
    groups = model.geom_group.copy()
    a, _ = culled.capture(data, np.random.default_rng(0))
    b, _ = plain.capture(data, np.random.default_rng(0))
    np.testing.assert_array_equal(a, b)
    np.testing.assert_array_equal(model.geom_group, groups)  # restored after the cast
    pelvis = model.body("pelvis").id
    hidden = {
        model.geom(g).name
        for g in culled.geoms_outside_view(data, data.xpos[pelvis], culled.world_R_gravity(data))
    }
    # the floor, the table (top at 0.80 m, under the crop floor), the legs and the far shelf
    assert {"floor", "table", "shelf", "left_shin", "right_thigh"} <= hidden
    assert not {"box", "left_hand_collision", "right_hand_collision"} & hidden
    assert model.geom("shelf").id in plain.cast(data).geom_id  # in view, outside the crop


def test_hands_are_in_the_cloud_when_reaching():
    model, data = _scene(table=False, box=False)
    for first in (22, 29):  # left, right shoulder pitch
        data.qpos[first] = -0.8  # shoulder pitch forward
        data.qpos[first + 3] = 0.3  # elbow
    mujoco.mj_forward(model, data)
    cloud, _ = EgocentricCamera(model).capture(data, np.random.default_rng(0))
    p, R = _pelvis(model, data)
    for side in ("left", "right"):
        palm = R.T @ (data.site_xpos[model.site(f"{side}_palm").id] - p)
        assert (np.linalg.norm(cloud - palm, axis=1) < 0.08).sum() > 50


def test_depth_noise_is_seeded(table_scene):
    model, data = table_scene
    clean = EgocentricCamera(model).cast(data)
    noisy = EgocentricCamera(model, CameraConfig(depth_noise_std=0.01))
    a, _ = noisy.capture(data, np.random.default_rng(7))
    b, _ = noisy.capture(data, np.random.default_rng(7))
    c, _ = noisy.capture(data, np.random.default_rng(8))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    frame = noisy.cast(data, np.random.default_rng(3))
    both = np.isfinite(clean.depth) & np.isfinite(frame.depth)
    residual = (frame.depth - clean.depth)[both]
    assert abs(residual.std() - 0.01) < 0.001 and abs(residual.mean()) < 0.001
    with pytest.raises(CameraConfigError, match="rng"):
        noisy.cast(data, None)


def test_few_points_are_padded_by_repetition():
    model, data = _scene(table=False)
    cfg = CameraConfig(width=40, height=30)  # a small grid sees few box points
    cloud, warnings = EgocentricCamera(model, cfg).capture(data, np.random.default_rng(0))
    assert cloud.shape == (1024, 3) and np.isfinite(cloud).all()
    distinct = np.unique(cloud, axis=0)
    assert 0 < len(distinct) < 1024
    assert any("padded" in w for w in warnings)


def test_empty_view_gives_a_finite_fallback_and_a_warning(table_scene):
    model, data = table_scene
    cam = EgocentricCamera(model, CameraConfig(geomgroups=(5,)))  # nothing lives in group 5
    cloud, warnings = cam.capture(data, np.random.default_rng(0))
    assert cloud.shape == (1024, 3) and np.isfinite(cloud).all()
    assert (cloud == cloud[0]).all()
    assert any("no point" in w for w in warnings)
    p, R = _pelvis(model, data)
    world_T_camera = cam.world_T_camera(data)
    ahead = world_T_camera[:3, 3] + cam.config.fallback_distance * world_T_camera[:3, 0]
    np.testing.assert_allclose(cloud[0], R.T @ (ahead - p), atol=1e-6)


def test_perturbation_is_exactly_a_sim3_transform_of_the_clean_cloud(table_scene):
    model, data = table_scene
    rotation = Rotation.from_rotvec([0.3, -0.5, 0.2]).as_matrix()
    perturbation = CloudPerturbation.from_matrix(rotation, [0.1, -0.2, 0.05], 1.15)
    np.testing.assert_allclose(perturbation.matrix, rotation, atol=1e-12)
    clean, _ = EgocentricCamera(model).capture(data, np.random.default_rng(0))
    cfg = CameraConfig().with_perturbation(perturbation)
    moved, _ = EgocentricCamera(model, cfg).capture(data, np.random.default_rng(0))
    expected = 1.15 * (clean.astype(np.float64) @ rotation.T + [0.1, -0.2, 0.05])
    np.testing.assert_allclose(moved, expected, atol=1e-5)
    assert np.abs(moved - clean).max() > 0.05
    # the fallback cloud is perturbed too, so the policy never sees unperturbed points
    empty = CameraConfig(geomgroups=(5,))
    fallback, _ = EgocentricCamera(model, empty).capture(data, np.random.default_rng(0))
    fallback_moved, _ = EgocentricCamera(model, empty.with_perturbation(perturbation)).capture(
        data, np.random.default_rng(0)
    )
    np.testing.assert_allclose(
        fallback_moved, 1.15 * (fallback @ rotation.T + [0.1, -0.2, 0.05]), atol=1e-5
    )


@pytest.mark.parametrize(
    "field, value",
    [
        ("width", 0),
        ("fov_deg", (87.0, 190.0)),
        ("crop_max", (0.0, 0.6, 0.8)),
        ("geomgroups", (7,)),
        ("depth_noise_std", -1.0),
        ("max_range", 0.05),
    ],
)
def test_bad_config_fields_are_named(field, value):
    with pytest.raises(CameraConfigError, match=field):
        CameraConfig(**{field: value})


def test_bad_perturbation_and_mount_are_rejected(table_scene):
    with pytest.raises(CameraConfigError, match="quaternion"):
        CloudPerturbation(rotation_wxyz=(1.0, 1.0, 0.0, 0.0))
    with pytest.raises(CameraConfigError, match="scale"):
        CloudPerturbation(scale=0.0)
    with pytest.raises(CameraConfigError, match="preset"):
        CameraConfig.preset("kinect")
    model, _ = table_scene
    with pytest.raises(CameraMountError, match="head_link"):
        EgocentricCamera(model, CameraConfig(mount_body="head_link"))


def test_realsense_imperfections_grow_with_range_and_leave_holes(table_scene):
    """Noise std ~ a + b z^2, the dropout share of holes, and holes beside depth edges."""
    model, data = table_scene
    clean = EgocentricCamera(model).cast(data)
    quad = EgocentricCamera(model, CameraConfig(depth_noise_quadratic=0.02))
    frame = quad.cast(data, np.random.default_rng(0))
    both = np.isfinite(clean.depth) & np.isfinite(frame.depth)
    z, err = clean.depth[both], (frame.depth - clean.depth)[both]
    for lo, hi in ((0.3, 0.7), (1.2, 2.0)):
        band = (z > lo) & (z < hi)
        assert band.sum() > 200
        expected = 0.02 * np.sqrt(np.mean(z[band] ** 4))
        assert abs(err[band].std() / expected - 1) < 0.15, (lo, hi)
    holey = EgocentricCamera(model, CameraConfig(dropout=0.2))
    holes = holey.cast(data, np.random.default_rng(1))
    lost = np.isfinite(clean.depth) & ~np.isfinite(holes.depth)
    assert abs(lost.sum() / np.isfinite(clean.depth).sum() - 0.2) < 0.03
    edges = EgocentricCamera(model, CameraConfig(edge_holes=0.05)).cast(data)
    jumps = np.abs(np.diff(np.where(np.isfinite(clean.depth), clean.depth, 99), axis=1)) > 0.05
    shadow = np.isfinite(clean.depth) & ~np.isfinite(edges.depth)
    assert shadow.any() and shadow.sum() <= jumps.sum()  # one lost pixel per jump at most
    beside = np.zeros_like(shadow)
    beside[:, 1:] |= jumps
    beside[:, :-1] |= jumps
    assert not (shadow & ~beside).any()  # holes only beside a jump
    with pytest.raises(CameraConfigError, match="rng"):
        holey.cast(data, None)
    realsense, _ = EgocentricCamera(model, CameraConfig.preset("realsense")).capture(
        data, np.random.default_rng(2)
    )
    assert realsense.shape == (1024, 3) and np.isfinite(realsense).all()
