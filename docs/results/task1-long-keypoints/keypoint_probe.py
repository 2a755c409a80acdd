"""Do the keypoints of a trained ``equivdp3_keypoints`` planner say where the box lies along
the shelf? On each demo's first frame: the correlation of every keypoint's y (its offset
along the shelf, in the cloud's frame) with the box's offset from the robot's line, and the
leave-one-out ridge R^2 of that offset from all the keypoints' coordinates and from the
whole latent (``../task1-long-chiral/latent_probe.py``'s probe, the same strengths).

    .venv/bin/python docs/results/task1-long-keypoints/keypoint_probe.py STORE RUN [RUN ...] > keypoint_probe.txt

STORE is the 40-demo loco_manip_long store the runs trained on; RUN a trained run directory
(weights are not committed, so this needs the runs rebuilt by their sweeps).
"""

import sys
from pathlib import Path

import numpy as np
import torch

from equivdp3.policy import DP3Planner

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "task1-long-chiral"))
from latent_probe import loo_r2, standardised  # noqa: E402  (the chiral folder's probe)
from mirror_pairs import first_frames  # noqa: E402


def main() -> None:
    torch.set_num_threads(1)
    offset, _, clouds = first_frames(sys.argv[1])
    points = torch.tensor(clouds[:, 0])
    print(f"{len(offset)} demos, first frames, box offset from the robot's line")
    for run in sys.argv[2:]:
        planner = DP3Planner.from_pretrained(f"{run}/policy").eval()
        with torch.no_grad():
            keypoints = planner.encoder.keypoints(points).double().numpy()  # (demos, K, 3)
            latent = planner.encoder(points).double().numpy()
        print(f"## {run.rstrip('/').split('/runs/')[-1]}")
        for k in range(keypoints.shape[1]):
            y = keypoints[:, k, 1]
            print(
                f"keypoint {k}: corr(y, offset) {np.corrcoef(y, offset)[0, 1]:+.2f}, std of y {y.std():.2f} m"
            )
        flat = standardised(keypoints.reshape(len(offset), -1))
        print(f"R^2 of the offset from the keypoints: {loo_r2(flat, offset):.2f}")
        print(f"R^2 of the offset from the latent: {loo_r2(standardised(latent), offset):.2f}")


if __name__ == "__main__":
    main()
