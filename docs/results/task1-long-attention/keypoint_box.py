"""Where do the keypoints of a trained keypoint planner lie against the box? On each demo's
first frame (the robot at its start pose, so the pelvis frame is the start frame): the
median planar distance from each keypoint to the box centre, and the correlation of its y
with the box's.

    .venv/bin/python docs/results/task1-long-attention/keypoint_box.py STORE RUN [RUN ...] > keypoint_box.txt

STORE is the 40-demo loco_manip_long store the runs trained on; RUN a trained run directory
(weights are not committed, so this needs the runs rebuilt by their sweeps).
"""

import sys
from pathlib import Path

import numpy as np
import torch

from equivdp3.data.store import ReplayDataset
from equivdp3.policy import DP3Planner

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "task1-long-chiral"))
from mirror_pairs import ROBOT_LINE, first_frames  # noqa: E402  (the chiral folder's reader)


def main() -> None:
    torch.set_num_threads(1)
    ds = ReplayDataset.open(sys.argv[1])
    box = np.array([ds.episode_meta[i]["scene"]["box_start"] for i in range(ds.n_episodes)])
    box_xy = np.c_[box[:, 0], box[:, 1] - ROBOT_LINE]  # the start frame: robot at (0, ROBOT_LINE)
    _, _, clouds = first_frames(sys.argv[1])
    print(f"{len(box)} demos, first frames")
    for run in sys.argv[2:]:
        planner = DP3Planner.from_pretrained(f"{run}/policy").eval()
        with torch.no_grad():
            keypoints = planner.encoder.keypoints(torch.tensor(clouds[:, 0])).double().numpy()
        print(f"## {run.rstrip('/').split('/runs/')[-1]}")
        for k in range(keypoints.shape[1]):
            distance = np.linalg.norm(keypoints[:, k, :2] - box_xy, axis=1)
            corr = np.corrcoef(keypoints[:, k, 1], box_xy[:, 1])[0, 1]
            mean = ", ".join(f"{v:+.2f}" for v in keypoints[:, k].mean(axis=0))
            print(
                f"keypoint {k}: to the box centre median {100 * np.median(distance):.1f} cm "
                f"(max {100 * distance.max():.1f}), corr(y, box y) {corr:+.2f}, mean ({mean}) m"
            )


if __name__ == "__main__":
    main()
