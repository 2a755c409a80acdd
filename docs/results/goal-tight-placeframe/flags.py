"""What a ``wrist_frame="place"`` planner does with its frame flags, teacher-forced on demos:
at every 8th step of every 6th episode of the store it plans from the demo's own
observations (DDIM from seeded noise) and compares each executed step's flag (above one half:
the wrists relative to the place goal) with the truth (1 from the carry on), and measures
how far the first keypoint, the goal the flagged steps are added to, moves from one plan to
the next over the carry and the place.

    .venv/bin/python docs/results/goal-tight-placeframe/flags.py STORE RUN

RUN is a run folder with its ``policy/`` (weights are not committed: re-train the cell of
``grid.yaml`` beside this file to rebuild ``flags.txt``).
"""

import sys

import numpy as np
import torch

from equivdp3.data.store import ReplayDataset
from equivdp3.policy import DP3Planner


def main(store: str, run: str) -> None:
    ds = ReplayDataset.open(store)
    planner = DP3Planner.from_pretrained(f"{run}/policy").eval()
    c = planner.config
    wrong = {False: 0, True: 0}
    counted = {False: 0, True: 0}
    moves = []
    for i in range(0, ds.n_episodes, 6):
        subtasks = ds.step_subtasks(i)
        episode = ds.episode(i, ["data/point_cloud", "data/state"])
        carry = int(np.argmax(subtasks == "carry"))
        starts = list(range(8, len(subtasks) - 16, 8))
        clouds = torch.as_tensor(
            np.stack([episode["data/point_cloud"][t - 1 : t + 1] for t in starts])
        )
        states = torch.as_tensor(np.stack([episode["data/state"][t - 1 : t + 1] for t in starts]))
        noise = torch.randn(
            len(starts), c.horizon, c.planned_dim, generator=torch.Generator().manual_seed(0)
        )
        with torch.no_grad():
            window = planner.denoise(planner.condition(clouds, states), noise)
            flags = planner.action_normalizer.unnormalize(window)[..., -1].numpy() > 0.5
            keypoints = planner.encoder.keypoints(clouds[:, -1])[:, 0, :2].numpy()
        for k, t in enumerate(starts):
            for j in range(c.n_action_steps):
                truth = t + j >= carry
                counted[truth] += 1
                wrong[truth] += bool(flags[k, c.action_start + j] != truth)
        after = [k for k, t in enumerate(starts) if t >= carry]
        moves += list(np.linalg.norm(np.diff(keypoints[after], axis=0), axis=1))
    for truth, name in ((False, "before the carry"), (True, "from the carry on")):
        print(f"{name}: {wrong[truth]} of {counted[truth]} executed steps with the wrong flag")
    print(
        "the first keypoint's move from one plan to the next, from the carry on: median "
        f"{100 * np.median(moves):.1f} cm, 90th percentile {100 * np.percentile(moves, 90):.1f} cm"
    )


if __name__ == "__main__":
    main(*sys.argv[1:3])
