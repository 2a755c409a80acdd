"""From a real depth camera's image to the planner's cloud.

A depth image (uint16 millimetres, as a RealSense streams it, or float32 metres), the pinhole
intrinsics it was taken with and the camera's pose in the pelvis frame go in; the
(num_points, 3) pelvis-frame cloud comes out, through the same crop and farthest-point
subsampling as the simulator's head camera (``perception.cloud``). Pass the ``CameraConfig``
(``equivdp3.sim.camera``) the planner's training data was recorded with: its crop box, point
count and depth range.

Frames: intrinsics follow OpenCV / librealsense (pixel (u, v) = (column, row), integer pixel
centres, the optical frame x right, y down, z forward). ``pelvis_T_camera`` is the camera
*link* frame of the G1's URDF (x forward along the optical axis, y left, z up), the frame the
simulator mounts its camera in; on the robot it comes from the waist joints' kinematics.
``gravity_R_pelvis`` (from the IMU) levels the crop box; identity for a level pelvis.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from equivdp3.perception.cloud import crop_and_sample

# optical (x right, y down, z forward) -> link (x forward, y left, z up)
LINK_R_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
METRES_PER_MM = 1e-3
MAX_PLAUSIBLE_METRES = 20.0  # a float image whose median exceeds this is in millimetres


class DepthInputError(ValueError):
    """A depth image, intrinsics or pose that cannot be turned into a cloud."""


class CloudSpec(Protocol):
    """What the cloud needs from a camera config (``sim.camera.CameraConfig`` has it all)."""

    crop_min: tuple[float, float, float]
    crop_max: tuple[float, float, float]
    num_points: int
    fps_tree_height: int
    min_range: float
    max_range: float
    fallback_distance: float


@dataclass(frozen=True)
class Intrinsics:
    """Pinhole intrinsics in pixels (OpenCV convention: the centre of the top-left pixel is
    (0, 0)). ``from_json`` reads ``fx, fy, cx, cy, width, height`` (librealsense's ``ppx,
    ppy`` are accepted for cx, cy)."""

    width: int
    height: int
    fx: float
    fy: float
    cx: float
    cy: float

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise DepthInputError(f"intrinsics {name} must be a positive int, got {v!r}")
        for name in ("fx", "fy"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise DepthInputError(
                    f"intrinsics {name} must be a positive focal length in pixels, got {v!r}"
                )
        for name, size, axis in (("cx", self.width, "width"), ("cy", self.height, "height")):
            v = getattr(self, name)
            if not (np.isfinite(v) and -0.5 <= v <= size - 0.5):
                raise DepthInputError(
                    f"intrinsics {name}={v!r} lies outside the image {axis} {size}; "
                    "is it in pixels?"
                )

    @classmethod
    def from_fov(cls, width: int, height: int, fov_deg: tuple[float, float]) -> Intrinsics:
        """A centred pinhole camera of the given horizontal and vertical field of view."""
        fx = (width / 2) / np.tan(np.deg2rad(fov_deg[0]) / 2)
        fy = (height / 2) / np.tan(np.deg2rad(fov_deg[1]) / 2)
        return cls(width, height, float(fx), float(fy), (width - 1) / 2, (height - 1) / 2)

    @classmethod
    def from_json(cls, source: str | Path | dict) -> Intrinsics:
        raw = json.loads(Path(source).read_text()) if not isinstance(source, dict) else source
        if not isinstance(raw, dict):
            raise DepthInputError(f"intrinsics JSON must hold an object, got {type(raw).__name__}")
        raw = {**raw}
        for alias, name in (("ppx", "cx"), ("ppy", "cy")):
            if alias in raw and name not in raw:
                raw[name] = raw.pop(alias)
        missing = [k for k in ("width", "height", "fx", "fy", "cx", "cy") if k not in raw]
        if missing:
            raise DepthInputError(
                f"intrinsics lack {missing}; expected width, height, fx, fy, "
                "cx (or ppx), cy (or ppy), in pixels"
            )
        return cls(
            int(raw["width"]),
            int(raw["height"]),
            float(raw["fx"]),
            float(raw["fy"]),
            float(raw["cx"]),
            float(raw["cy"]),
        )

    def to_json(self) -> dict:
        return asdict(self)


def depth_in_metres(depth: np.ndarray, units: str = "auto") -> np.ndarray:
    """(H, W) float64 metres with NaN where the camera returned nothing (0, NaN, inf).

    ``units``: ``mm`` or ``m``; ``auto`` takes integer images as millimetres and float images
    as metres, and refuses a float image whose valid median exceeds 20 m (millimetres stored
    as floats)."""
    depth = np.asarray(depth)
    if depth.ndim == 3 and depth.shape[-1] == 1:
        depth = depth[..., 0]
    if depth.ndim != 2:
        raise DepthInputError(
            f"a depth image must be (H, W) (or (H, W, 1)), got shape "
            f"{depth.shape}; colour images are not depth"
        )
    if units not in ("auto", "mm", "m"):
        raise DepthInputError(f"units must be auto, mm or m, got {units!r}")
    is_int = np.issubdtype(depth.dtype, np.integer)
    if not is_int and not np.issubdtype(depth.dtype, np.floating):
        raise DepthInputError(
            f"depth dtype must be an integer (mm) or float (m), got {depth.dtype}"
        )
    if units == "auto":
        units = "mm" if is_int else "m"
    out = depth.astype(np.float64) * (METRES_PER_MM if units == "mm" else 1.0)
    if np.any(out < 0):
        raise DepthInputError("depth holds negative values; expected distances along the axis")
    out[~np.isfinite(out) | (out == 0)] = np.nan
    valid = out[np.isfinite(out)]
    if units == "m" and valid.size and np.median(valid) > MAX_PLAUSIBLE_METRES:
        raise DepthInputError(
            f"depth read as metres has a median of {np.median(valid):.0f} m; the image looks "
            "like millimetres: pass units='mm' (or a uint16 image)"
        )
    return out


def unproject(depth_m: np.ndarray, intrinsics: Intrinsics) -> np.ndarray:
    """(M, 3) points in the camera link frame (x forward) of the pixels with a depth."""
    if depth_m.shape != (intrinsics.height, intrinsics.width):
        raise DepthInputError(
            f"depth image is {depth_m.shape[1]} x {depth_m.shape[0]} (W x H) but the "
            f"intrinsics are for {intrinsics.width} x {intrinsics.height}"
        )
    rows, cols = np.nonzero(np.isfinite(depth_m))
    z = depth_m[rows, cols]
    optical = np.stack(
        [(cols - intrinsics.cx) * z / intrinsics.fx, (rows - intrinsics.cy) * z / intrinsics.fy, z],
        axis=1,
    )
    return optical @ LINK_R_OPTICAL.T


def _check_rotation(name: str, r: np.ndarray) -> None:
    if r.shape != (3, 3) or not np.allclose(r @ r.T, np.eye(3), atol=1e-5) or np.linalg.det(r) < 0:
        raise DepthInputError(f"{name} must hold a proper rotation (orthonormal, det +1)")


def cloud_from_depth(
    depth: np.ndarray,
    intrinsics: Intrinsics,
    pelvis_T_camera: np.ndarray,
    config: CloudSpec,
    *,
    gravity_R_pelvis: np.ndarray | None = None,
    units: str = "auto",
) -> tuple[np.ndarray, list[str]]:
    """The planner's (num_points, 3) float32 cloud in the pelvis frame, and warnings."""
    pelvis_T_camera = np.asarray(pelvis_T_camera, dtype=np.float64)
    if pelvis_T_camera.shape != (4, 4) or not np.all(np.isfinite(pelvis_T_camera)):
        raise DepthInputError(
            f"pelvis_T_camera must be a finite 4x4 pose, got shape {pelvis_T_camera.shape}"
        )
    _check_rotation("pelvis_T_camera[:3, :3]", pelvis_T_camera[:3, :3])
    g_R_p = np.eye(3) if gravity_R_pelvis is None else np.asarray(gravity_R_pelvis, float)
    _check_rotation("gravity_R_pelvis", g_R_p)
    metres = depth_in_metres(depth, units)
    metres[(metres < config.min_range) | (metres > config.max_range)] = np.nan
    cam = unproject(metres, intrinsics)
    pelvis = cam @ pelvis_T_camera[:3, :3].T + pelvis_T_camera[:3, 3]
    ahead = pelvis_T_camera[:3, 3] + config.fallback_distance * pelvis_T_camera[:3, 0]
    cloud, warnings = crop_and_sample(
        pelvis @ g_R_p.T,
        pelvis,
        crop_min=config.crop_min,
        crop_max=config.crop_max,
        num_points=config.num_points,
        fps_tree_height=config.fps_tree_height,
        fallback_pelvis=ahead,
    )
    return np.ascontiguousarray(cloud, dtype=np.float32), warnings
