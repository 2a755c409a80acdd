"""The planner's cloud from 3D points, whatever made them: the crop and the subsampling that
the simulator's ray-cast camera and a real depth camera share (one implementation, so a real
robot's cloud is made exactly as the training data's was).

1. Crop in the gravity-aligned frame at the pelvis (z up, x the pelvis heading): a point is
   kept when it lies inside ``[crop_min, crop_max]`` there. Gravity alignment keeps the table
   plane out of the cloud while the pelvis tilts.
2. Farthest-point subsampling of the kept points, expressed in the pelvis frame, to exactly
   ``num_points`` (fpsample's bucket KD-line FPS from index 0, so the same points give the
   same cloud). Fewer points are padded by repeating them; none at all gives ``num_points``
   copies of a fallback point (a finite cloud, never NaN). Both add a warning.
"""

from __future__ import annotations

import numpy as np


def crop_and_sample(
    points_crop: np.ndarray,
    points_pelvis: np.ndarray,
    *,
    crop_min,
    crop_max,
    num_points: int,
    fps_tree_height: int,
    fallback_pelvis: np.ndarray,
) -> tuple[np.ndarray, list[str]]:
    """``points_crop`` (M, 3): the points in the gravity-aligned crop frame; ``points_pelvis``
    (M, 3): the same points in the pelvis frame. Returns the (num_points, 3) float64 cloud in
    the pelvis frame and the warnings raised."""
    lo, hi = np.asarray(crop_min), np.asarray(crop_max)
    keep = np.all((points_crop >= lo) & (points_crop <= hi), axis=1)
    kept = points_pelvis[keep]
    n, k = len(kept), num_points
    if n == 0:
        cloud = np.repeat(np.asarray(fallback_pelvis, dtype=np.float64)[None], k, axis=0)
        return cloud, [
            f"camera: no point inside the crop box {tuple(crop_min)}..{tuple(crop_max)} "
            f"({len(points_crop)} points before the crop); returned {k} copies of the "
            "fallback point ahead of the camera"
        ]
    if n < k:
        return kept[np.resize(np.arange(n), k)], [
            f"camera: only {n} points survived the crop; padded to {k} by repeating"
        ]
    if n == k:
        return kept, []
    import fpsample

    return kept[fpsample.bucket_fps_kdline_sampling(kept, k, h=fps_tree_height, start_idx=0)], []
