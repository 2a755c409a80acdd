"""Does a loco_manip_deep planner's stance goal follow the box? Two offline measures on the
store's own observations at the first step of each demo's walk (``walk_to_box``; the robot
still stands at its start, so the state cannot tell where the box is), every planned goal
sampled from the same seeded noise:

- held out: on every training episode outside the run's budget subset, the planned goal
  (x, y in the world) against the demo's, its median error and the slope of planned on
  demonstrated goal per axis over those episodes (1: follows the box, 0: one guess);
- moved: on the budget demos themselves, the scene moved 10 cm along +-x and +-y
  (``equivdp3.train.augment.SceneShift``, the hands kept, the crop the budget clouds'
  extent), the planned goal's move per unit of the move asked (1: follows).

With ``--along`` instead: on the held-out episodes, the median planned-goal error at the
first step of the walk, a third and two thirds into it and at its last step (the demo's
own observations: does the goal get better as the box comes near?), and the same with
each episode's clouds swapped for the next held-out episode's at that point of its walk
(the state kept: how much of the goal comes from the cloud?).

    .venv/bin/python docs/results/task1-deep-shift/walk_follow.py [--along] STORE [LABEL=]RUN ...

RUN: trained run directories (weights are not committed), each optionally labelled; STORE:
the Task 1 deep store they were trained on. Prints one row per run (walk_follow.txt).
"""

import json
import sys
from pathlib import Path

import numpy as np
import torch

from equivdp3.data.store import ReplayDataset
from equivdp3.policy import DP3Planner
from equivdp3.spec import Command
from equivdp3.train.augment import SceneShift

MOVE = 0.10
ALONG = (0.0, 1 / 3, 2 / 3, 1.0)  # fractions of the walk to the box
GOAL = slice(Command.BASE_GOAL.start, Command.BASE_GOAL.start + 2)


def walk_points(ds, episode, fractions=(0.0,)):
    """Per fraction of the walk (0: its first step, where the robot still stands at its
    start and its state says nothing of the box): clouds (1, 2, N, 3), states (1, 2, S) and
    the demo's goal x, y there; the episode is read once."""
    arrays, _ = ds.load([episode])
    walk = np.flatnonzero(ds.step_subtasks(episode) == "walk_to_box")
    points = []
    for fraction in fractions:
        t = int(walk[round(fraction * (len(walk) - 1))])
        window = slice(t - 1, t + 1)
        points.append(
            (
                torch.as_tensor(arrays["point_cloud"][window], dtype=torch.float32)[None],
                torch.as_tensor(arrays["state"][window], dtype=torch.float32)[None],
                arrays["action"][t, GOAL],
            )
        )
    return points


def planned(planner, clouds, states):
    """Each row from the same seeded noise, so rows differ by their observations only."""
    rows = []
    for c, s in zip(clouds, states, strict=True):
        gen = torch.Generator().manual_seed(0)
        rows.append(planner.sample(c[None], s[None], generator=gen)[0, 0, GOAL].numpy())
    return np.stack(rows)


def opened(store: str, run: Path):
    """(store, planner, budget demos, training episodes outside the budget)."""
    torch.set_num_threads(1)
    ds = ReplayDataset.open(store)
    planner = DP3Planner.from_pretrained(run / "policy")
    split = json.loads((run / "split.json").read_text())
    budget = [int(e) for e in split["budget"]]
    return ds, planner, budget, [int(e) for e in split["train"] if int(e) not in budget]


def along(store: str, label: str, run: Path) -> str:
    ds, planner, _, held = opened(store, run)
    points = [walk_points(ds, e, ALONG) for e in held]
    own, swapped = [], []
    for i, episode_points in enumerate(points):
        own.append([])
        swapped.append([])
        for k, (clouds, states, goal) in enumerate(episode_points):
            other = points[(i + 1) % len(points)][k][0]
            plans = planned(planner, torch.cat([clouds, other]), states.repeat(2, 1, 1))
            own[-1].append(np.linalg.norm(plans[0] - goal))
            swapped[-1].append(np.linalg.norm(plans[1] - goal))
    cells = [
        f"{100 * a:.1f} / {100 * b:.1f} cm"
        for a, b in zip(*np.median([own, swapped], 1), strict=True)
    ]
    return f"{label} | {len(held)} | " + " | ".join(cells)


def follow(store: str, label: str, run: Path) -> str:
    ds, planner, budget, held = opened(store, run)
    got, want = [], []
    for e in held:
        clouds, states, goal = walk_points(ds, e)[0]
        got.append(planned(planner, clouds, states)[0])
        want.append(goal)
    got, want = np.array(got), np.array(want)
    error = np.median(np.linalg.norm(got - want, axis=1))
    slope = [np.polyfit(want[:, k], got[:, k], 1)[0] for k in range(2)]
    shift = SceneShift.fit(MOVE, ds.load(budget)[0]["point_cloud"])
    moves = np.array([[0, 0], [MOVE, 0], [-MOVE, 0], [0, MOVE], [0, -MOVE]])
    ratios = []
    for e in budget:
        clouds, states, _ = walk_points(ds, e)[0]
        batch = {
            "point_cloud": clouds.repeat(len(moves), 1, 1, 1),
            "state": states.repeat(len(moves), 1, 1),
            "action": torch.zeros(len(moves), 1, Command.BASE_GOAL.stop),
        }
        moved = shift.apply(batch, moves, torch.Generator().manual_seed(0))
        asked = moved["action"][:, 0, GOAL].numpy()  # the world move each asks for
        plan = planned(planner, moved["point_cloud"], moved["state"])
        d_plan, d_ask = plan[1:] - plan[0], asked[1:] - asked[0]
        ratios.append((d_plan * d_ask).sum(1) / (d_ask**2).sum(1))
    r = np.mean(ratios, axis=0)
    return (
        f"{label} | {len(held)} | {100 * error:.1f} cm"
        f" | {slope[0]:+.2f}, {slope[1]:+.2f} | {r[0]:+.2f}, {r[1]:+.2f}, {r[2]:+.2f}, {r[3]:+.2f}"
    )


if __name__ == "__main__":
    on_the_way = sys.argv[1] == "--along"
    store, *runs = sys.argv[2:] if on_the_way else sys.argv[1:]
    if on_the_way:
        print(
            "run | held-out episodes | median goal error, own / swapped clouds: at the walk's"
            " start | a third into it | two thirds | its last step"
        )
    else:
        print(
            "run | held-out episodes | median goal error | slope planned on demo goal x, y"
            " | goal move per scene move +x, -x, +y, -y (budget demos)"
        )
    for arg in runs:
        label, _, path = arg.rpartition("=")
        print((along if on_the_way else follow)(store, label or path, Path(path)), flush=True)
