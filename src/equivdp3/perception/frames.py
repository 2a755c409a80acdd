"""A directory of recorded depth frames: what a real robot logs for the planner.

    intrinsics.json   {"width", "height", "fx", "fy", "cx", "cy"} in pixels (ppx/ppy accepted)
    frames.jsonl      one line per frame: {"depth": "depth_000000.png",
                      "pelvis_T_camera": 4x4, "gravity_R_pelvis": 3x3 (optional),
                      "state": the 28-d proprioception (spec.State)}
    depth_*.png       16-bit PNG depth in millimetres (0 = no return), as a RealSense saves it

``read_frames`` yields each frame's cloud (``cloud_from_depth``) and state, ready to be one
observation of the planner.
"""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from equivdp3.io import atomic_write_json, atomic_write_text
from equivdp3.perception.depth import CloudSpec, DepthInputError, Intrinsics, cloud_from_depth
from equivdp3.spec import OBS_POINT_CLOUD, OBS_STATE, STATE_DIM

INTRINSICS_FILE = "intrinsics.json"
FRAMES_FILE = "frames.jsonl"


def write_frames(directory: str | Path, intrinsics: Intrinsics, frames: list[dict]) -> Path:
    """Write a frame directory: ``frames`` hold ``depth`` (H, W) metres, ``pelvis_T_camera``,
    ``state`` and optionally ``gravity_R_pelvis``; depth is stored as uint16 millimetres."""
    import imageio.v2 as imageio

    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_json(out / INTRINSICS_FILE, intrinsics.to_json())
    lines = []
    for i, frame in enumerate(frames):
        name = f"depth_{i:06d}.png"
        mm = np.round(np.nan_to_num(np.asarray(frame["depth"]), nan=0.0) * 1000.0)
        imageio.imwrite(out / name, np.clip(mm, 0, 65535).astype(np.uint16))
        line = {
            "depth": name,
            "pelvis_T_camera": np.asarray(frame["pelvis_T_camera"]).tolist(),
            "state": np.asarray(frame["state"]).tolist(),
        }
        if frame.get("gravity_R_pelvis") is not None:
            line["gravity_R_pelvis"] = np.asarray(frame["gravity_R_pelvis"]).tolist()
        lines.append(json.dumps(line) + "\n")
    atomic_write_text(out / FRAMES_FILE, "".join(lines))
    return out


def read_frames(directory: str | Path, config: CloudSpec) -> Iterator[dict]:
    """Each frame as a planner observation ``{point_cloud, state}`` plus its ``warnings``."""
    import imageio.v2 as imageio

    root = Path(directory)
    for name in (INTRINSICS_FILE, FRAMES_FILE):
        if not (root / name).is_file():
            raise DepthInputError(f"{root} has no {name}; see equivdp3.perception.frames")
    intrinsics = Intrinsics.from_json(root / INTRINSICS_FILE)
    for line_no, text in enumerate((root / FRAMES_FILE).read_text().splitlines(), start=1):
        where = f"{root / FRAMES_FILE} line {line_no}"
        try:
            line = json.loads(text)
            depth_file = root / line["depth"]
            pose = np.asarray(line["pelvis_T_camera"], dtype=np.float64)
            state = np.asarray(line["state"], dtype=np.float32)
        except (json.JSONDecodeError, KeyError, TypeError, ValueError) as err:
            raise DepthInputError(
                f"{where}: expected depth, pelvis_T_camera and state ({err!r})"
            ) from None
        if state.shape != (STATE_DIM,) or not np.all(np.isfinite(state)):
            raise DepthInputError(f"{where}: state must be {STATE_DIM} finite numbers")
        if not depth_file.is_file():
            raise DepthInputError(f"{where}: depth image {depth_file} does not exist")
        gravity = line.get("gravity_R_pelvis")
        cloud, warnings = cloud_from_depth(
            imageio.imread(depth_file),
            intrinsics,
            pose,
            config,
            gravity_R_pelvis=None if gravity is None else np.asarray(gravity, dtype=np.float64),
        )
        yield {OBS_POINT_CLOUD: cloud, OBS_STATE: state, "warnings": warnings}
