"""Can an attention keypoint find the grasp point at all? The encoder alone (no U-Net), its
first keypoint trained on the grasp-point loss only (``keypoint_target="grasp"``: current
clouds of the budget demos up to the grasp, batches of 16, Adam), from the same seed for each
score frame; the median planar distance to the grasp point on every 10th such step of the
held-out demos, every 100 steps.

    .venv/bin/python docs/results/task1-deep-grasp/keypoint_only.py STORE SPLIT canonical sensor > keypoint_only.txt

STORE is the 40-demo loco_manip_deep store, SPLIT a run's split.json (budget and held-out
demos); each further argument an ``attention_frame`` of ``equivdp3_attention``.
"""

import json
import sys
import time

import numpy as np
import torch

from equivdp3.data.store import ReplayDataset
from equivdp3.policy import DP3Planner
from equivdp3.policy.config import preset
from equivdp3.train.loop import _load  # the training's own grasp points and flags

STEPS, LR, BATCH, EVERY = 300, 3e-3, 16, 10


def main() -> None:
    torch.set_num_threads(1)
    ds = ReplayDataset.open(sys.argv[1])
    split = json.load(open(sys.argv[2]))
    for frame in sys.argv[3:]:
        cfg = preset(
            "cpu",
            encoder="equivdp3_attention",
            keypoint_goal_weight=1.0,
            keypoint_target="grasp",
            encoder_kwargs={"attention_frame": frame},
        )
        torch.manual_seed(0)
        encoder = DP3Planner(cfg, seed=0).encoder
        train_clouds, train_goals = before_lift(ds, split["budget"], cfg)
        val_clouds, val_goals = before_lift(ds, split["val"], cfg)
        val_clouds, val_goals = val_clouds[::EVERY], val_goals[::EVERY]
        opt = torch.optim.Adam(encoder.parameters(), lr=LR)
        rng = np.random.default_rng(0)
        start = time.time()
        print(f"## attention_frame={frame}: median cm to the grasp point, held-out demos")
        for step in range(1, STEPS + 1):
            ids = rng.choice(len(train_clouds), BATCH)
            keypoint = encoder.keypoints(train_clouds[ids])[:, 0, :2]
            loss = ((keypoint - train_goals[ids]) ** 2).mean()
            opt.zero_grad()
            loss.backward()
            opt.step()
            if step % 100 == 0:
                encoder.eval()
                with torch.no_grad():
                    k = encoder.keypoints(val_clouds)[:, 0, :2]
                encoder.train()
                err = np.linalg.norm((k - val_goals).numpy(), axis=1) * 100
                print(
                    f"step {step}: median {np.median(err):.1f} cm, 90th percentile "
                    f"{np.percentile(err, 90):.1f} cm ({time.time() - start:.0f} s)",
                    flush=True,
                )


def before_lift(ds, episodes, cfg) -> tuple[torch.Tensor, torch.Tensor]:
    arrays, _ = _load(ds, episodes, cfg)
    keep = arrays["before_lift"] > 0.5
    return torch.tensor(arrays["point_cloud"][keep]), torch.tensor(arrays["grasp_point"][keep])


if __name__ == "__main__":
    main()
