"""The G1 head depth camera (RealSense D435) as a ray caster, and its egocentric point cloud.

Why rays and not the renderer: without a GPU, ``mujoco.mj_multiRay`` against the robot's
collision capsules and the scene primitives costs about 3 ms per capture
(docs/results/benchmarks/sim_*.json), rendering depth with llvmpipe several times more
(docs/reference.md, "Head depth camera"); both give the same depths.
Geoms that no ray to a cropped point can touch are hidden during the cast
(``CameraConfig.cull_outside_view``).

Pipeline of :meth:`EgocentricCamera.capture` (frames named as ``a_T_b`` maps b into a):

1. ``world_T_camera = world_T_mount @ mount_T_camera`` (mount: ``torso_link``; the camera
   frame is the URDF link frame, x forward along the optical axis, y left, z up).
2. One ray per pixel: ``v = (1, -u tan(fov_h/2), -w tan(fov_v/2))`` in the camera frame with
   u, w in (-1, 1) at the pixel centres. Because v has a unit x component, the distance
   ``mj_multiRay`` returns (a multiple of v) is the depth along the optical axis, so
   ``p_world = o + depth * (world_R_camera v)`` is the unprojection.
3. Optional sensor imperfections, drawn from the caller's generator (all off by default;
   the ``realsense`` preset turns them on): depth noise ``N(0, sigma(z)^2)`` with
   ``sigma(z) = depth_noise_std + depth_noise_quadratic z^2`` (a stereo camera's error grows
   with the square of the range), random holes (``dropout``, the share of pixels returning
   nothing) and edge holes (the farther pixel of each horizontal depth jump above
   ``edge_holes`` metres returns nothing, as the stereo shadow beside an occluding edge).
4. Crop in the gravity-aligned frame g at the pelvis (origin at the pelvis, z up, x the
   pelvis heading), ``p_g = g_R_world (p_world - world_p_pelvis)``, and farthest-point
   subsampling of ``points_pelvis = pelvis_R_world (p_world - world_p_pelvis)`` to exactly
   ``num_points``: ``equivdp3.perception.crop_and_sample``, the code a real depth camera's
   images go through too (none left gives copies of a point ``fallback_distance`` ahead of
   the camera).
5. The ``camera`` condition's perturbation, a global SIM(3) transform of the whole cloud,
   ``points_out = s (R points_pelvis + t)``: the cloud as seen in an unknown, perturbed
   camera frame with a depth-scale error.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np
from scipy.spatial.transform import Rotation

from equivdp3.perception.cloud import crop_and_sample
from equivdp3.perception.depth import Intrinsics
from equivdp3.sim.exceptions import CameraConfigError, CameraMountError

# Unitree's G1 URDF (g1_29dof_rev_1_0): the D435 on torso_link, pitched 0.8308 rad down.
D435_MOUNT_POS = (0.0576, 0.0175, 0.4299)
D435_MOUNT_RPY = (0.0, 0.8308, 0.0)
D435_DEPTH_FOV_DEG = (87.0, 58.0)  # horizontal, vertical
CULL_MARGIN = 1e-6  # metres: absorbs rounding in the huge bounding boxes of planes
HEAD_CAMERA = "head_depth"  # the same camera as a MuJoCo camera, for rendering its depth
# MuJoCo's camera frame (x right, y up, looking along -z) in the URDF camera link frame
LINK_R_MJCAMERA = np.array([[0.0, 0.0, -1.0], [-1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


@dataclass(frozen=True)
class CloudPerturbation:
    """A global similarity transform of the cloud: ``p -> scale * (R p + translation)``.

    ``rotation_wxyz`` is a unit quaternion (w, x, y, z). The identity is ``CloudPerturbation()``.
    """

    rotation_wxyz: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0)
    translation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    scale: float = 1.0

    def __post_init__(self) -> None:
        q = np.asarray(self.rotation_wxyz, dtype=np.float64)
        if q.shape != (4,) or not np.all(np.isfinite(q)) or abs(np.linalg.norm(q) - 1) > 1e-6:
            raise CameraConfigError(
                f"rotation_wxyz must be a finite unit quaternion (w, x, y, z), got "
                f"{self.rotation_wxyz}; normalise it first"
            )
        t = np.asarray(self.translation, dtype=np.float64)
        if t.shape != (3,) or not np.all(np.isfinite(t)):
            raise CameraConfigError(f"translation must be 3 finite floats, got {self.translation}")
        if not (np.isfinite(self.scale) and self.scale > 0):
            raise CameraConfigError(f"scale must be a finite positive float, got {self.scale}")

    @property
    def matrix(self) -> np.ndarray:
        w, x, y, z = self.rotation_wxyz
        return Rotation.from_quat([x, y, z, w]).as_matrix()

    def apply(self, points: np.ndarray) -> np.ndarray:
        """``scale * (R p + t)`` for each row p of ``points`` (N, 3)."""
        return self.scale * (points @ self.matrix.T + np.asarray(self.translation))

    @classmethod
    def from_matrix(
        cls, rotation: np.ndarray, translation, scale: float = 1.0
    ) -> CloudPerturbation:
        """From a 3x3 rotation matrix (e.g. one drawn by ``sim.conditions``)."""
        rotation = np.asarray(rotation, dtype=np.float64)
        if rotation.shape != (3, 3) or not np.allclose(rotation @ rotation.T, np.eye(3), atol=1e-6):
            raise CameraConfigError(f"rotation must be a 3x3 rotation matrix, got {rotation!r}")
        x, y, z, w = Rotation.from_matrix(rotation).as_quat()
        q = np.array([w, x, y, z]) * (1.0 if w >= 0 else -1.0)
        q /= np.linalg.norm(q)
        return cls(tuple(float(v) for v in q), tuple(float(v) for v in translation), float(scale))


@dataclass(frozen=True)
class CameraConfig:
    """The head camera and the cloud it produces. Lengths in metres, angles in radians.

    ``geomgroups`` selects what the rays can hit. The default (0, 3) is the scene plus the
    robot's collision capsules: the arms and hands stay in the cloud (as in DP3) at 1-2 ms per
    capture. (0, 1) hits the robot's visual meshes instead: truer hand shapes, 8-14 ms.

    ``cull_outside_view``: before casting the cloud's rays, hide every geom whose bounding
    box (in the gravity-aligned crop frame) misses the box around the camera and the crop box
    (floor, table top, legs, far furniture). This changes no cropped point: a ray reaches a
    point inside the crop along a segment from the camera, which lies inside the convex hull
    of the camera and the crop box, where a hidden geom has no surface. It is skipped while
    depth noise or edge holes are on (``EgocentricCamera.cullable``).
    """

    mount_body: str = "torso_link"
    base_body: str = "pelvis"
    mount_pos: tuple[float, float, float] = D435_MOUNT_POS
    mount_rpy: tuple[float, float, float] = D435_MOUNT_RPY  # URDF fixed-axis roll, pitch, yaw
    fov_deg: tuple[float, float] = D435_DEPTH_FOV_DEG  # horizontal, vertical
    width: int = 106
    height: int = 80
    min_range: float = 0.1
    max_range: float = 4.0
    crop_min: tuple[float, float, float] = (0.1, -0.6, 0.02)  # gravity-aligned pelvis frame
    crop_max: tuple[float, float, float] = (1.0, 0.6, 0.8)
    num_points: int = 1024
    geomgroups: tuple[int, ...] = (0, 3)
    depth_noise_std: float = 0.0
    depth_noise_quadratic: float = 0.0  # noise std grows by this many metres per m^2 of range
    dropout: float = 0.0  # share of pixels that return nothing
    edge_holes: float = 0.0  # metres: depth jumps above this lose their farther pixel (0: off)
    fps_tree_height: int = 5
    fallback_distance: float = 0.5
    cull_outside_view: bool = True
    perturbation: CloudPerturbation | None = None

    def __post_init__(self) -> None:
        def bad(name: str, expected: str) -> CameraConfigError:
            return CameraConfigError(
                f"CameraConfig.{name}: expected {expected}, got {getattr(self, name)!r}"
            )

        if len(self.mount_pos) != 3 or len(self.mount_rpy) != 3:
            raise bad("mount_pos" if len(self.mount_pos) != 3 else "mount_rpy", "3 floats")
        if len(self.fov_deg) != 2 or not all(0 < f < 180 for f in self.fov_deg):
            raise bad("fov_deg", "(horizontal, vertical) degrees, each in (0, 180)")
        for name in ("width", "height", "num_points"):
            if not isinstance(getattr(self, name), int) or getattr(self, name) < 1:
                raise bad(name, "a positive int")
        if not 0 <= self.min_range < self.max_range:
            raise bad("max_range", f"> min_range = {self.min_range} >= 0")
        if len(self.crop_min) != 3 or len(self.crop_max) != 3:
            raise bad("crop_min", "3 floats (and crop_max too)")
        if not all(lo < hi for lo, hi in zip(self.crop_min, self.crop_max, strict=True)):
            raise bad("crop_max", f"every entry > crop_min = {self.crop_min}")
        if not self.geomgroups or not all(0 <= g < 6 for g in self.geomgroups):
            raise bad("geomgroups", "a non-empty tuple of MuJoCo geom groups in 0..5")
        if len(set(self.geomgroups)) == 6:
            raise bad("geomgroups", "at most 5 of the 6 groups (one stays free for culling)")
        for name in ("depth_noise_std", "depth_noise_quadratic", "edge_holes"):
            if not getattr(self, name) >= 0:
                raise bad(name, "a float >= 0")
        if not 0 <= self.dropout < 1:
            raise bad("dropout", "a share in [0, 1)")
        if not 1 <= self.fps_tree_height <= 12:
            raise bad("fps_tree_height", "an int in 1..12 (fpsample KD-tree height)")
        if not self.fallback_distance > 0:
            raise bad("fallback_distance", "a float > 0")
        if self.perturbation is not None and not isinstance(self.perturbation, CloudPerturbation):
            raise bad("perturbation", "None or a CloudPerturbation")

    @classmethod
    def preset(cls, name: str, **overrides) -> CameraConfig:
        """``d435`` (106 x 80 rays, collision geoms), ``fast`` (80 x 60, the smallest grid that
        still gives 1024 distinct points at the pre-grasp pose), ``visual`` (106 x 80 against
        the robot's visual meshes, about 7x slower), ``realsense`` (d435 with a D435's
        imperfections, approximately: 1.2 mm + 4.7 mm/m^2 z^2 of noise, i.e. RMS subpixel
        0.08 over fx 337 px and a 50 mm baseline, 1 % random holes and edge holes at jumps
        of 4 cm)."""
        presets = {
            "d435": {},
            "fast": {"width": 80, "height": 60},
            "visual": {"geomgroups": (0, 1)},
            "realsense": {
                "depth_noise_std": 0.0012,
                "depth_noise_quadratic": 0.0047,
                "dropout": 0.01,
                "edge_holes": 0.04,
            },
        }
        if name not in presets:
            raise CameraConfigError(
                f"unknown camera preset {name!r}; choose one of {list(presets)}"
            )
        return cls(**{**presets[name], **overrides})

    def with_perturbation(self, perturbation: CloudPerturbation | None) -> CameraConfig:
        return replace(self, perturbation=perturbation)

    def intrinsics(self) -> Intrinsics:
        """The ray grid as pinhole intrinsics: pixel (u, v) is the ray through its centre."""
        return Intrinsics.from_fov(self.width, self.height, self.fov_deg)


def add_head_camera(spec, config: CameraConfig) -> None:
    """Add the head camera to a model spec as a MuJoCo camera (``HEAD_CAMERA``) on its mount,
    with the ray grid's resolution and intrinsics, so MuJoCo's renderer sees what the rays
    see pixel for pixel (``G1Env.render_depth``)."""
    k = config.intrinsics()
    mount_R_link = Rotation.from_euler("xyz", config.mount_rpy).as_matrix()
    x, y, z, w = Rotation.from_matrix(mount_R_link @ LINK_R_MJCAMERA).as_quat()
    size = 1e-3  # sensor metres per pixel: only the ratio to the focal length matters
    spec.body(config.mount_body).add_camera(
        name=HEAD_CAMERA,
        pos=list(config.mount_pos),
        quat=[w, x, y, z],
        resolution=[k.width, k.height],
        sensor_size=[k.width * size, k.height * size],
        focal_pixel=[k.fx, k.fy],
        principal_pixel=[0.0, 0.0],  # MuJoCo's is an offset from the image centre
    )


@dataclass
class DepthFrame:
    """One ray cast: depth along the optical axis (H, W), ``inf`` where no ray hit within
    [min_range, max_range]; the camera pose in the world; the per-ray direction (H*W, 3) in
    the world frame with unit optical-axis component (``p = origin + depth * direction``)."""

    depth: np.ndarray
    geom_id: np.ndarray
    world_p_camera: np.ndarray
    world_R_camera: np.ndarray
    directions_world: np.ndarray


class EgocentricCamera:
    """Head depth camera on the G1 producing the (num_points, 3) pelvis-frame cloud."""

    def __init__(self, model, config: CameraConfig | None = None) -> None:
        import mujoco

        self.model = model
        self.config = config or CameraConfig()
        cfg = self.config
        self._mount_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, cfg.mount_body)
        self._base_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, cfg.base_body)
        for name, idx in ((cfg.mount_body, self._mount_id), (cfg.base_body, self._base_id)):
            if idx < 0:
                raise CameraMountError(
                    f"body {name!r} is not in the model; set CameraConfig.mount_body/base_body "
                    f"to one of the model's bodies (the G1 has torso_link and pelvis)"
                )
        self.mount_T_camera = np.eye(4)
        self.mount_T_camera[:3, :3] = Rotation.from_euler("xyz", cfg.mount_rpy).as_matrix()
        self.mount_T_camera[:3, 3] = cfg.mount_pos
        self.directions_camera = self._ray_directions(cfg)
        # Rotate once into the mount frame; per capture only world_R_mount is applied.
        self._directions_mount = self.directions_camera @ self.mount_T_camera[:3, :3].T
        self._geomgroup = np.zeros(6, dtype=np.uint8)
        self._geomgroup[list(cfg.geomgroups)] = 1
        self._hidden_group = int(np.flatnonzero(self._geomgroup == 0)[0])
        n = cfg.width * cfg.height
        self._geom_id = np.empty(n, dtype=np.int32)
        self._dist = np.empty(n, dtype=np.float64)
        self._crop_min = np.asarray(cfg.crop_min)
        self._crop_max = np.asarray(cfg.crop_max)

    @property
    def noisy(self) -> bool:
        return self.config.depth_noise_std > 0 or self.config.depth_noise_quadratic > 0

    @property
    def imperfect(self) -> bool:
        """Some imperfection that draws from the caller's generator."""
        return self.noisy or self.config.dropout > 0

    @property
    def cullable(self) -> bool:
        """Culling changes no cropped point: unless noise could move a hidden surface's point
        into the crop, or a hidden background would change the depth jumps of edge holes."""
        return self.config.cull_outside_view and not self.noisy and self.config.edge_holes == 0

    @staticmethod
    def _ray_directions(cfg: CameraConfig) -> np.ndarray:
        """(H*W, 3) pinhole rays, row-major from the top-left pixel, unit x component."""
        tan_h = np.tan(np.deg2rad(cfg.fov_deg[0]) / 2)
        tan_v = np.tan(np.deg2rad(cfg.fov_deg[1]) / 2)
        u = (np.arange(cfg.width) + 0.5) / cfg.width * 2 - 1  # -1 left .. +1 right
        w = (np.arange(cfg.height) + 0.5) / cfg.height * 2 - 1  # -1 top .. +1 bottom
        uu, ww = np.meshgrid(u, w)  # (H, W)
        dirs = np.stack([np.ones_like(uu), -uu * tan_h, -ww * tan_v], axis=-1)
        return dirs.reshape(-1, 3)

    def world_R_gravity(self, data) -> np.ndarray:
        """The crop frame's axes: z up, x the pelvis heading (its x axis projected on the
        ground plane), ``yaw = atan2(R[1, 0], R[0, 0])`` of world_R_pelvis."""
        world_R_pelvis = data.xmat[self._base_id].reshape(3, 3)
        yaw = np.arctan2(world_R_pelvis[1, 0], world_R_pelvis[0, 0])
        c, s = np.cos(yaw), np.sin(yaw)
        return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])

    def world_T_camera(self, data) -> np.ndarray:
        world_T_mount = np.eye(4)
        world_T_mount[:3, :3] = data.xmat[self._mount_id].reshape(3, 3)
        world_T_mount[:3, 3] = data.xpos[self._mount_id]
        return world_T_mount @ self.mount_T_camera

    def cast(
        self, data, rng: np.random.Generator | None = None, hidden: np.ndarray | None = None
    ) -> DepthFrame:
        """Cast all rays from the current kinematics in ``data`` (xpos/xmat, geom_xpos).

        ``hidden``: geom ids the rays pass through (their group is switched to an unseen one
        for the cast and restored after).
        """
        import mujoco

        cfg = self.config
        world_R_mount = data.xmat[self._mount_id].reshape(3, 3)
        world_T_camera = self.world_T_camera(data)
        origin = np.ascontiguousarray(world_T_camera[:3, 3])
        directions_world = np.ascontiguousarray(self._directions_mount @ world_R_mount.T)
        n = directions_world.shape[0]
        if hidden is not None and len(hidden):
            saved = self.model.geom_group[hidden].copy()
            self.model.geom_group[hidden] = self._hidden_group
        try:
            mujoco.mj_multiRay(
                self.model,
                data,
                origin,
                directions_world.reshape(-1),
                self._geomgroup,
                1,  # static (world-body) geoms are visible
                self._mount_id,  # the camera sits inside head_collision on torso_link
                self._geom_id,
                self._dist,
                None,
                n,
                cfg.max_range,
            )
        finally:
            if hidden is not None and len(hidden):
                self.model.geom_group[hidden] = saved
        depth = self._dist.copy()
        hit = self._geom_id >= 0
        if cfg.edge_holes > 0:  # before the noise: the jumps are the scene's, not the noise's
            grid = np.where(hit, depth, np.inf).reshape(cfg.height, cfg.width)
            jump = np.abs(np.diff(grid, axis=1)) > cfg.edge_holes  # inf - finite counts too
            far_right = grid[:, 1:] > grid[:, :-1]
            shadow = np.zeros_like(grid, dtype=bool)
            shadow[:, 1:] |= jump & far_right
            shadow[:, :-1] |= jump & ~far_right
            hit &= ~shadow.reshape(-1)
        if self.imperfect:
            if rng is None:
                raise CameraConfigError(
                    "depth noise and dropout need an rng (np.random.Generator), for "
                    "reproducible clouds"
                )
            if cfg.depth_noise_std > 0 or cfg.depth_noise_quadratic > 0:
                sigma = cfg.depth_noise_std + cfg.depth_noise_quadratic * np.square(depth)
                depth += rng.normal(0.0, 1.0, size=n) * sigma
            if cfg.dropout > 0:
                hit &= rng.random(n) >= cfg.dropout
        hit &= (depth >= cfg.min_range) & (depth <= cfg.max_range)
        depth[~hit] = np.inf
        return DepthFrame(
            depth=depth.reshape(cfg.height, cfg.width),
            geom_id=self._geom_id.reshape(cfg.height, cfg.width).copy(),
            world_p_camera=origin,
            world_R_camera=world_T_camera[:3, :3],
            directions_world=directions_world,
        )

    def geoms_outside_view(
        self, data, world_p_frame: np.ndarray, world_R_frame: np.ndarray
    ) -> np.ndarray:
        """Ids of the visible geoms whose bounding box misses the hull box: the axis-aligned
        box around the crop box and the camera, in the crop frame f (origin world_p_frame,
        axes world_R_frame). For a geom with local box (centre c, half size h) and world pose
        (p, R): centre_f = f_R_world (p + R c - world_p_frame), half_f = |f_R_world R| h."""
        # read from the model on every call, so edits to it (sizes, groups) are honoured
        ids = np.flatnonzero(self._geomgroup[self.model.geom_group] == 1)
        aabb = self.model.geom_aabb[ids]  # local frame: centre (3), half size (3)
        world_R_geom = data.geom_xmat[ids].reshape(-1, 3, 3)
        centre_world = data.geom_xpos[ids] + np.einsum("nij,nj->ni", world_R_geom, aabb[:, :3])
        centre_f = (centre_world - world_p_frame) @ world_R_frame
        frame_R_geom = np.einsum("ji,njk->nik", world_R_frame, world_R_geom)
        half_f = np.einsum("nik,nk->ni", np.abs(frame_R_geom), aabb[:, 3:])
        camera_f = (self.world_T_camera(data)[:3, 3] - world_p_frame) @ world_R_frame
        lo = np.minimum(self._crop_min, camera_f) - CULL_MARGIN
        hi = np.maximum(self._crop_max, camera_f) + CULL_MARGIN
        outside = np.any((centre_f + half_f < lo) | (centre_f - half_f > hi), axis=1)
        return ids[outside]

    def capture(self, data, rng: np.random.Generator) -> tuple[np.ndarray, list[str]]:
        """The (num_points, 3) float32 cloud in the pelvis frame (perturbed under the camera
        condition) and the warnings raised while making it.

        Uses the kinematics in ``data`` as they are (``xpos``/``xmat``/``geom_xpos`` from the
        last ``mj_forward`` or ``mj_step``), the same ones the env's state reads. Not
        thread-safe: the cast briefly switches hidden geoms' groups in ``model``."""
        cfg = self.config
        world_R_pelvis = data.xmat[self._base_id].reshape(3, 3)
        world_p_pelvis = data.xpos[self._base_id]
        world_R_gravity = self.world_R_gravity(data)
        hidden = None
        if self.cullable:
            hidden = self.geoms_outside_view(data, world_p_pelvis, world_R_gravity)
        frame = self.cast(data, rng, hidden=hidden)
        depth = frame.depth.reshape(-1)
        hit = np.isfinite(depth)
        points_world = frame.world_p_camera + depth[hit, None] * frame.directions_world[hit]

        offset = points_world - world_p_pelvis
        ahead_world = frame.world_p_camera + cfg.fallback_distance * frame.world_R_camera[:, 0]
        cloud, warnings = crop_and_sample(
            offset @ world_R_gravity,  # rows: gravity_R_world @ offset
            offset @ world_R_pelvis,  # rows: pelvis_R_world @ offset
            crop_min=cfg.crop_min,
            crop_max=cfg.crop_max,
            num_points=cfg.num_points,
            fps_tree_height=cfg.fps_tree_height,
            fallback_pelvis=(ahead_world - world_p_pelvis) @ world_R_pelvis,
        )
        if cfg.perturbation is not None:
            cloud = cfg.perturbation.apply(cloud)
        return np.ascontiguousarray(cloud, dtype=np.float32), warnings
