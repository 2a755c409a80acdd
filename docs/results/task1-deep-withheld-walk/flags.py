"""Does a flagged-frame planner know the phase from a state without its world position?
Offline, on the training episodes outside each run's budget subset, every 24th step: the
share of steps whose planned flag (the first executed step's, from seeded noise) says what
the demo's subtask says (1: the goal in the world, the carry and the place; 0: the walk to
the box and the grasp), per subtask, with the ``state_withheld`` parts withheld (the pass
``sample`` plans first) and with the full state.

    .venv/bin/python docs/results/task1-deep-withheld-walk/flags.py STORE [LABEL=]RUN ...

RUN: trained run directories (weights are not committed) of a ``goal_frame`` that plans a
flag and withholds ``state_withheld``. Prints one row per run and view (flags.txt).
"""

import json
import sys
from pathlib import Path

import numpy as np
import torch

from equivdp3.data.store import ReplayDataset
from equivdp3.policy import DP3Planner
from equivdp3.spec import TASK_SPECS

EVERY = 24


def flags(planner, clouds, states, world):
    """The planned flag of each window's first executed step (above one half: world)."""
    gen = torch.Generator().manual_seed(0)
    window, _ = planner.plan_window(clouds, states, gen, world)
    return (window[:, planner.config.action_start, -1] > 0.5).numpy()


def rows(store: str, label: str, run: Path) -> list[str]:
    torch.set_num_threads(1)
    ds = ReplayDataset.open(store)
    planner = DP3Planner.from_pretrained(run / "policy")
    split = json.loads((run / "split.json").read_text())
    held = [int(e) for e in split["train"] if int(e) not in {int(b) for b in split["budget"]}]
    in_world = TASK_SPECS[ds.task].world_goal_subtasks
    right = {"withheld": {}, "full state": {}}
    for episode in held:
        arrays, _ = ds.load([episode])
        names = ds.step_subtasks(episode)
        steps = np.arange(1, len(names), EVERY)
        clouds = torch.as_tensor(
            np.stack([arrays["point_cloud"][t - 1 : t + 1] for t in steps]), dtype=torch.float32
        )
        states = torch.as_tensor(
            np.stack([arrays["state"][t - 1 : t + 1] for t in steps]), dtype=torch.float32
        )
        want = np.array([names[t] in in_world for t in steps])
        views = (("withheld", torch.zeros(len(steps))), ("full state", torch.ones(len(steps))))
        for view, world in views:
            got = flags(planner, clouds, states, world)
            for name in dict.fromkeys(names[steps]):
                at = names[steps] == name
                right[view].setdefault(name, []).extend(got[at] == want[at])
    out = []
    for view, per in right.items():
        cells = [f"{name} {100 * np.mean(v):.0f} % of {len(v)}" for name, v in per.items()]
        out.append(f"{label} | {view} | " + " | ".join(cells))
    return out


if __name__ == "__main__":
    store, *runs = sys.argv[1:]
    print("run | state | steps whose planned flag matches the demo's subtask, per subtask")
    for arg in runs:
        label, _, path = arg.rpartition("=")
        print("\n".join(rows(store, label or path, Path(path))), flush=True)
