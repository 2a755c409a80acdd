"""How far the first keypoint of a planner trained with ``policy.keypoint_goal_weight`` lies
from the place goal it was taught (the mean of the demo's two wrist commands at the last
carry step, pelvis frame, x-y), on the budget (trained-on) and the other episodes of the
store, at the first step of each subtask.

    .venv/bin/python docs/results/goal-tight-kpplace/keypoint_goal.py STORE RUN

RUN is a run folder with its ``policy/`` (weights are not committed: re-train the cell of
``grid.yaml`` beside this file to rebuild ``keypoint_goal.txt``).
"""

import json
import sys

import numpy as np
import torch

from equivdp3.data.store import ReplayDataset
from equivdp3.policy import DP3Planner
from equivdp3.spec import Command

SUBTASKS = ("approach", "grasp", "lift", "carry", "place")


def main(store: str, run: str) -> None:
    ds = ReplayDataset.open(store)
    budget = set(json.load(open(f"{run}/split.json"))["budget"])
    planner = DP3Planner.from_pretrained(f"{run}/policy").eval()
    errors: dict[str, list] = {"budget": [], "other": []}
    goals: dict[str, list] = {"budget": [], "other": []}
    for i in range(ds.n_episodes):
        subtasks = ds.step_subtasks(i)
        episode = ds.episode(i, ["data/point_cloud", "data/action"])
        last = episode["data/action"][np.flatnonzero(subtasks == "carry")[-1]]
        goal = ((last[Command.LEFT_WRIST_POS] + last[Command.RIGHT_WRIST_POS]) / 2)[:2]
        steps = [int(np.argmax(subtasks == name)) for name in SUBTASKS]
        with torch.no_grad():
            clouds = torch.as_tensor(episode["data/point_cloud"][steps])
            keypoint = planner.encoder.keypoints(clouds)[:, 0, :2].numpy()
        key = "budget" if i in budget else "other"
        errors[key].append(np.linalg.norm(keypoint - goal, axis=1))
        goals[key].append(goal)
    for key in ("budget", "other"):
        err, goal = np.array(errors[key]), np.array(goals[key])
        spread = np.median(np.linalg.norm(goal - goal.mean(0), axis=1))
        print(
            f"{key} episodes (n = {len(err)}): keypoint to goal, median cm, at the first step of "
            f"{'/'.join(SUBTASKS)}: {[round(float(v), 1) for v in 100 * np.median(err, 0)]} "
            f"(the goals' median distance from their mean: {100 * spread:.1f} cm)"
        )


if __name__ == "__main__":
    main(*sys.argv[1:3])
