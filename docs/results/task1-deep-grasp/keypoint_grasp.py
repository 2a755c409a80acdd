"""Where the first keypoint of a trained planner lies against the grasp point it was asked to
mark (``policy.keypoint_target="grasp"``), per subtask up to the grasp, on every 10th step of
the held-out demos of each run's own split and of the demos it trained on: the median planar
distance between keypoint 0 and the step's grasp point seen from the current pelvis (the
training's own targets), beside the distance of the best constant point (the targets'
median, what a keypoint that ignores the cloud could do).

    .venv/bin/python docs/results/task1-deep-grasp/keypoint_grasp.py STORE RUN [RUN ...] > keypoint_grasp.txt

STORE is the 40-demo loco_manip_deep store the runs trained on; RUN a trained run directory
(weights are not committed, so this needs the runs rebuilt by their sweep).
"""

import json
import sys

import numpy as np
import torch

from equivdp3.data.store import ReplayDataset
from equivdp3.policy import DP3Planner
from equivdp3.train.loop import _load  # the training's own grasp points and flags

EVERY = 10


def main() -> None:
    torch.set_num_threads(1)
    ds = ReplayDataset.open(sys.argv[1])
    for run in sys.argv[2:]:
        planner = DP3Planner.from_pretrained(f"{run}/policy").eval()
        split = json.load(open(f"{run}/split.json"))
        for label, episodes in (("held-out", split["val"]), ("trained on", split["budget"])):
            print(f"## {run.rstrip('/').split('/runs/')[-1]}: {label} demos {episodes}")
            table(planner, ds, episodes)


def table(planner: DP3Planner, ds: ReplayDataset, episodes: list[int]) -> None:
    rows: dict[str, list[tuple[np.ndarray, np.ndarray]]] = {}
    for i in episodes:
        arrays, _ = _load(ds, [i], planner.config)
        names = ds.step_subtasks(i)
        steps = np.arange(0, len(names), EVERY)
        steps = steps[arrays["before_lift"][steps] > 0.5]
        with torch.no_grad():
            points = torch.tensor(arrays["point_cloud"][steps])
            keypoint = planner.encoder.keypoints(points)[:, 0, :2].double().numpy()
        for name, k, g in zip(names[steps], keypoint, arrays["grasp_point"][steps], strict=True):
            rows.setdefault(str(name), []).append((k, g))
    print(f"every {EVERY}th step")
    print(
        "| subtask | steps | keypoint 0 to grasp point, median cm | best constant point, median cm |"
    )
    print("|---|---|---|---|")
    for name, pairs in rows.items():
        k, g = (np.array(x) for x in zip(*pairs, strict=True))
        err = np.linalg.norm(k - g, axis=1)
        const = np.linalg.norm(g - np.median(g, axis=0), axis=1)
        print(
            f"| {name} | {len(err)} | {100 * np.median(err):.1f} | {100 * np.median(const):.1f} |"
        )


if __name__ == "__main__":
    main()
