"""Where along the shelf the box lay in each evaluated episode, and how the episode ended.

    .venv/bin/python docs/results/box_positions.py RUNS [--store STORE] > box_positions.txt

For the Task 1 variants whose box moves along the shelf (the results folders that read
their episodes' box positions from this script's output). Each ID episode's box is read
back from its logged scene seed (``env.reset(seed)`` draws the same scene); with ``--store``
(the MimicGen store the runs trained on, rebuilt by the folder's ``equivdp3 generate``
command) the training demos' boxes of each run are listed too. ``--x-bands N`` (for
``loco_manip_deep``, whose shelf's distance is drawn too) adds each placed box's x and the
episodes placed per band of N equal bands over the box's x range.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from equivdp3 import sim

FAR = 0.25  # metres: "beyond" in the README's reading


def box_xy(env, seed: int) -> tuple[float, float]:
    env.reset(seed=seed, capture_cloud=False)
    x, y = env.episode_meta["box_start"][:2]
    return round(float(x), 3), round(float(y), 3)


def box_y(env, seed: int) -> float:
    return box_xy(env, seed)[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("runs", type=Path)
    ap.add_argument("--store", type=Path, default=None)
    ap.add_argument("--x-bands", type=int, default=0)
    args = ap.parse_args()
    envs: dict[str, object] = {}
    demo_meta = None
    if args.store is not None:
        from equivdp3.data import ReplayDataset

        demo_meta = ReplayDataset.open(args.store).episode_meta
    for log in sorted(args.runs.glob("*/*/n*/seed*/eval/id/episodes.jsonl")):
        run = log.parents[2]
        rows = [json.loads(line) for line in log.open()]
        task = rows[0]["task"]
        if task not in envs:
            envs[task] = sim.make(task, condition="id")
        env = envs[task]
        xy = [box_xy(env, r["seed"]) for r in rows]
        ys = [(y, r["end_stage"]) for (_, y), r in zip(xy, rows, strict=True)]
        lifted = sorted(
            y for (y, _), r in zip(ys, rows, strict=True) if r["subgoals"]["sg2"] is not None
        )
        placed = sorted(y for y, stage in ys if stage == "placed")
        far = [stage for y, stage in ys if y > FAR]
        print(f"## {run.relative_to(args.runs)}")
        print(
            f"box y over all {len(ys)} episodes: {min(y for y, _ in ys)} to {max(y for y, _ in ys)}"
        )
        print(f"every episode's box y: {sorted(y for y, _ in ys)}")
        print(f"placed ({len(placed)}): {placed}")
        print(f"lifted (SG2, {len(lifted)}): {lifted}")
        print(f"episodes with y > {FAR}: {len(far)}, placed {far.count('placed')}")
        if demo_meta is not None:
            split = json.loads((run / "split.json").read_text())
            seeds = [int(demo_meta[i]["seed"]) for i in split["budget"]]
            print(f"training demos' box y: {sorted(box_y(env, s) for s in seeds)}")
        if args.x_bands:
            print_x(env.task_config.box_x, xy, rows, args.x_bands)
        print()


def print_x(box_x, xy: list, rows: list[dict], bands: int) -> None:
    """Each placed box's (x, y), and the episodes placed per band of the box's x range."""
    placed = [p for p, r in zip(xy, rows, strict=True) if r["end_stage"] == "placed"]
    print(f"placed (x, y): {sorted(placed)}")
    lo, hi = box_x
    edges = [lo + (hi - lo) * k / bands for k in range(bands + 1)]
    for a, b in zip(edges, edges[1:], strict=False):
        inside = [r for (x, _), r in zip(xy, rows, strict=True) if a <= x <= b]
        won = sum(r["end_stage"] == "placed" for r in inside)
        print(f"box x {a:.3f}-{b:.3f} m: placed {won} of {len(inside)}")


if __name__ == "__main__":
    main()
