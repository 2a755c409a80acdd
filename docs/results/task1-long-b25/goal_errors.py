"""Offline check behind the README's goal errors: a trained planner's first planned stance
goal and left-wrist position against the demo's, every 80 steps of four held-out demos.

    python goal_errors.py RUN STORE   # RUN: a trained run folder (with policy/), STORE: its zarr
"""

import json
import sys

import numpy as np
import torch

from equivdp3.data import validate
from equivdp3.policy import DP3Planner
from equivdp3.spec import Command
from equivdp3.train.windows import WindowDataset

run, store = sys.argv[1], sys.argv[2]
planner = DP3Planner.from_pretrained(f"{run}/policy")
c = planner.config
held_out = json.load(open(f"{run}/split.json"))["val"][:4]
data = validate(store, check_values=False)
torch.set_num_threads(1)
for e in held_out:
    arrays, ends = data.load([e])
    subtasks = data.step_subtasks(e)
    windows = WindowDataset(arrays, ends, c.horizon, c.n_obs_steps, c.n_action_steps)
    for i in range(0, len(windows), 80):
        b = windows.batch([i])
        t = min(i + c.n_obs_steps - 1, len(subtasks) - 1)
        g = torch.Generator().manual_seed(0)
        planned = planner.sample(b["point_cloud"], b["state"], generator=g, return_window=True)
        step, demo = planned[0, c.action_start], b["action"][0, c.action_start]
        goal_err = (step[Command.BASE_GOAL] - demo[Command.BASE_GOAL]).numpy()
        wrist_err = (step[Command.LEFT_WRIST][:3] - demo[Command.LEFT_WRIST][:3]).numpy()
        print(
            e,
            t,
            subtasks[t],
            "goal",
            np.round(demo[Command.BASE_GOAL].numpy(), 3),
            "goal err",
            np.round(goal_err, 3),
            "left wrist err",
            np.round(wrist_err, 3),
        )
