"""At the bin, offline: how often does a trained planner start the lowering on the demos' own
observations? For the first 4 budget demos and the 4 validation demos of a run's split, at
8-24 steps after each demo's place subtask begins, 8 seeded draws of the planned chunk; a
draw starts the lowering when the mean commanded wrist z falls by more than 4 mm over the
executed steps (the demo's own chunk is judged the same way).

    .venv/bin/python docs/results/task1-deep-grasp-keypoint-world/onset.py STORE NAME=RUN ...
    .venv/bin/python .../onset.py STORE NAME=RUN --goal-offset 0.6   # goal x, y inpainted

RUN is a trained run directory (weights are not committed), STORE the Task 1 deep store it
was trained on. ``--goal-offset D``: the predicted x0's goal x (then y) is clamped at every
DDIM step to the demo's goal moved by D metres, to see whether the onset reads the planned
goal against the pose (world-frame planners only).
"""

import argparse
import json

import numpy as np
import torch

from equivdp3.data.store import ReplayDataset
from equivdp3.policy import DP3Planner
from equivdp3.spec import Command

OFFSETS = (8, 16, 24)
DRAWS = 8


def mean_z_drop(chunk: np.ndarray) -> float:
    z = (chunk[:, Command.LEFT_WRIST_POS][:, 2] + chunk[:, Command.RIGHT_WRIST_POS][:, 2]) / 2
    return float(z[0] - z[-1])


def clamped_sample(planner, points, state, goal_xy, gen) -> np.ndarray:
    """One draw whose predicted x0 has its goal x, y (normalised) clamped at every step."""
    c = planner.config
    _, scheduler = planner._schedulers()
    cond = planner.condition(points, state)
    x = torch.randn((1, c.horizon, c.planned_dim), generator=gen)
    xy = [Command.BASE_GOAL.start, Command.BASE_GOAL.start + 1]
    scheduler.set_timesteps(c.num_inference_steps)
    for k in scheduler.timesteps:
        out = planner.unet(x, k, cond)
        out[..., xy] = goal_xy
        x = scheduler.step(out, k, x, eta=0.0).prev_sample
    window = planner.action_normalizer.unnormalize(x)[0]
    return window[c.action_start : c.action_start + c.n_action_steps].numpy()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("store")
    ap.add_argument("runs", nargs="+", help="NAME=RUN_DIR")
    ap.add_argument("--goal-offset", type=float)
    args = ap.parse_args()
    torch.set_num_threads(1)
    store = ReplayDataset.open(args.store)
    print(f"# onset.py, offsets {OFFSETS} steps after the place begins, {DRAWS} draws each")
    for name, run in (r.split("=", 1) for r in args.runs):
        planner = DP3Planner.from_pretrained(f"{run}/policy")
        split = json.load(open(f"{run}/split.json"))
        episodes = split["budget"][:4] + split["val"]
        variants = [None] if args.goal_offset is None else [0, 1]
        for axis in variants:
            started, demo = np.zeros(len(OFFSETS)), np.zeros(len(OFFSETS))
            for e in episodes:
                ep = store.episode(e, ("point_cloud", "state", "action"))
                place = int(np.argmax(store.step_subtasks(e) == "place"))
                for j, off in enumerate(OFFSETS):
                    t = place + off
                    demo[j] += mean_z_drop(ep["action"][t : t + 8]) > 0.004
                    history = [
                        {"point_cloud": ep["point_cloud"][i], "state": ep["state"][i]}
                        for i in (t - 1, t)
                    ]
                    gen = torch.Generator().manual_seed(1)
                    for _ in range(DRAWS):
                        if axis is None:
                            chunk = planner.predict_action_chunk(history, generator=gen)
                        else:
                            full = torch.zeros(planner.config.planned_dim)
                            full[Command.BASE_GOAL] = torch.as_tensor(
                                ep["action"][t, Command.BASE_GOAL]
                            )
                            full[Command.BASE_GOAL.start + axis] += args.goal_offset
                            goal = planner.action_normalizer.normalize(full[None])[0]
                            xy = goal[[Command.BASE_GOAL.start, Command.BASE_GOAL.start + 1]]
                            points = torch.as_tensor(ep["point_cloud"][[t - 1, t]])[None]
                            state = torch.as_tensor(ep["state"][[t - 1, t]])[None]
                            with torch.no_grad():
                                chunk = clamped_sample(planner, points, state, xy, gen)
                        started[j] += mean_z_drop(chunk) > 0.004
            label = name if axis is None else f"{name}, goal {'xy'[axis]} +{args.goal_offset} m"
            print(
                f"{label} ({planner.config.goal_frame}): started in",
                " ".join(f"{v:.2f}" for v in started / (DRAWS * len(episodes))),
                f"of the draws; the demos {' '.join(f'{v:.0f}' for v in demo)} of {len(episodes)}",
                flush=True,
            )


if __name__ == "__main__":
    main()
