"""Is a loco_manip_long scene with the box at +d nearly the mirror image of one at -d?

For every demo whose box lies more than 0.25 m from the robot's line (y = 0.18, the shelf's
centre line), its first-frame cloud (pelvis frame) is reflected in the robot's sagittal plane
(y -> -y) and compared with the first-frame cloud of the demo whose box offset is nearest -d:
a symmetric Chamfer distance much smaller for the reflected cloud than for the cloud itself
means the two scenes differ mostly by a mirror, which the EquivDP3 latent cannot see. The
floor for "the same scene" is the distance between a demo's first two frames (the robot
stands still; the clouds differ by their down-sampling).

    .venv/bin/python docs/results/task1-long-chiral/mirror_pairs.py STORE > mirror_pairs.txt
"""

import sys

import numpy as np
from scipy.spatial import cKDTree

from equivdp3.data.store import ReplayDataset
from equivdp3.sim.tasks.loco_manip import LocoManipLongConfig

ROBOT_LINE = LocoManipLongConfig().robot_xy[1]  # the shelf's centre line too
FAR = 0.25
MIRROR = np.array([1.0, -1.0, 1.0], dtype=np.float32)


def chamfer(a: np.ndarray, b: np.ndarray) -> float:
    return 0.5 * (cKDTree(b).query(a)[0].mean() + cKDTree(a).query(b)[0].mean())


def first_frames(store: str, frames: int = 1) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per demo: the box's offset from the robot's line, its yaw, and the clouds of the first
    ``frames`` steps (E, frames, N, 3)."""
    ds = ReplayDataset.open(store)
    offsets, yaws, clouds = [], [], []
    for i in range(ds.n_episodes):
        start, _ = ds.episode_bounds(i)
        box = ds.episode_meta[i]["scene"]["box_start"]  # x, y, z, yaw
        offsets.append(box[1] - ROBOT_LINE)
        yaws.append(box[3])
        clouds.append(ds.array("point_cloud", start, start + frames))
    return np.array(offsets), np.array(yaws), np.stack(clouds)


def main() -> None:
    offsets, yaws, first_two = first_frames(sys.argv[1], frames=2)
    clouds = first_two[:, 0]
    floor = [chamfer(a, b) for a, b in first_two]
    mirrored, plain = [], []
    print(
        "demo | box offset d (m) | yaw | partner | its d | yaw | Chamfer: mirror(demo) to partner, demo to partner (cm)"
    )
    for i in np.argsort(offsets):
        if abs(offsets[i]) <= FAR:
            continue
        j = int(np.argmin(np.abs(offsets + offsets[i])))
        m, p = chamfer(clouds[i] * MIRROR, clouds[j]), chamfer(clouds[i], clouds[j])
        mirrored.append(m)
        plain.append(p)
        print(
            f"{i} | {offsets[i]:+.3f} | {yaws[i]:+.2f} | {j} | {offsets[j]:+.3f} | {yaws[j]:+.2f} | {m * 100:.2f} | {p * 100:.2f}"
        )
    print(
        f"{len(mirrored)} demos beyond {FAR} m: median Chamfer {np.median(mirrored) * 100:.2f} cm "
        f"reflected, {np.median(plain) * 100:.2f} cm as seen; a demo's first two frames: "
        f"median {np.median(floor) * 100:.2f} cm over all {len(floor)} demos"
    )


if __name__ == "__main__":
    main()
