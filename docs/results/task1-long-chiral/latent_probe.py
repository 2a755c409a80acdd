"""How much of where the box lies along the shelf does a trained planner's cloud latent
hold? Ridge regression of the box's offset from the robot's line (and of its size) on the
latent of each demo's first frame, leave-one-out over the store's demos: the held-out R^2,
at the best of a few ridge strengths (optimistic for every encoder alike).

    .venv/bin/python docs/results/task1-long-chiral/latent_probe.py STORE RUN [RUN ...] > latent_probe.txt

STORE is the 40-demo loco_manip_long store the runs trained on; RUN a trained run directory
(weights are not committed, so this needs the runs rebuilt by their sweeps).
"""

import sys

import numpy as np
import torch
from mirror_pairs import first_frames  # beside this file

from equivdp3.policy import DP3Planner

ALPHAS = (0.1, 1.0, 10.0, 100.0, 1000.0)


def standardised(x: np.ndarray) -> np.ndarray:
    return (x - x.mean(0)) / (x.std(0) + 1e-9)


def loo_r2(z: np.ndarray, target: np.ndarray) -> float:
    best = -np.inf
    for alpha in ALPHAS:
        pred = np.empty_like(target)
        for k in range(len(target)):
            keep = np.arange(len(target)) != k
            a, b = z[keep], target[keep]
            w = np.linalg.solve(a.T @ a + alpha * np.eye(a.shape[1]), a.T @ (b - b.mean()))
            pred[k] = z[k] @ w + b.mean()
        resid = ((pred - target) ** 2).sum() / ((target - target.mean()) ** 2).sum()
        best = max(best, 1.0 - resid)
    return best


def main() -> None:
    torch.set_num_threads(1)
    offset, _, clouds = first_frames(sys.argv[1])
    points = torch.tensor(clouds[:, 0])
    print(f"{len(offset)} demos | run | R^2 of the offset | R^2 of its size |offset|")
    for run in sys.argv[2:]:
        planner = DP3Planner.from_pretrained(f"{run}/policy").eval()
        with torch.no_grad():
            z = planner.encoder(points).double().numpy()
        z = standardised(z)
        name = run.rstrip("/").split("/runs/")[-1]
        print(f" | {name} | {loo_r2(z, offset):.2f} | {loo_r2(z, np.abs(offset)):.2f}")


if __name__ == "__main__":
    main()
