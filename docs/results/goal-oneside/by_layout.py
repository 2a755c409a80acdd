"""Where the sighted planners place on pick_place_goal_tight: each evaluated episode's end
stage by its layout (paper: box on the left, bin on the right; mirrored: the other way),
the layout read back by resetting the task at the episode's logged seed, next to how many
of the budget's demonstrations had that layout (read from the grid's store, which
``equivdp3 sweep --grid goal-tight --out OUT --data-root OUT`` rebuilds, identically, at
OUT/data/pick_place_goal_tight.zarr).

    .venv/bin/python docs/results/goal-oneside/by_layout.py docs/results/goal-tight \\
        OUT/data/pick_place_goal_tight.zarr > docs/results/goal-oneside/by_layout.txt

and with ``docs/results/goal-tight-seeds`` into ``by_layout_seeds.txt`` (the same store).
"""

import collections
import json
import sys
from pathlib import Path

from equivdp3 import sim
from equivdp3.stamp import stamp

TASK = "pick_place_goal_tight"


def layouts(env, seeds) -> list[str]:
    out = []
    for seed in seeds:
        env.reset(seed=int(seed), capture_cloud=False)
        out.append(env.episode_meta["layout"])
    return out


def main(folder: Path, store: Path) -> None:
    from equivdp3.data import ReplayDataset

    demo_layout = [m["scene"]["layout"] for m in ReplayDataset.open(store).episode_meta]
    envs = {c: sim.make(TASK, condition=c) for c in ("id", "ood", "camera")}
    print(f"# {stamp(TASK)}")
    print("run condition layout episodes placed end stages | budget demos of that layout")
    for log in sorted((folder / "runs" / TASK).glob("*/n*/seed*/eval/*/episodes.jsonl")):
        run = log.parents[2]
        episodes = [json.loads(line) for line in log.read_text().splitlines()]
        split = json.loads((run / "split.json").read_text())
        demos = collections.Counter(demo_layout[i] for i in split["budget"])
        by = collections.defaultdict(list)
        env = envs[log.parent.name]  # the condition's draws
        for e, layout in zip(episodes, layouts(env, [e["seed"] for e in episodes]), strict=True):
            by[layout].append(e)
        for layout, group in sorted(by.items()):
            stages = collections.Counter(e["end_stage"] for e in group)
            print(
                f"{run.relative_to(folder / 'runs')} {log.parent.name} {layout} {len(group)} "
                f"{sum(e['success'] for e in group)} {dict(sorted(stages.items()))} | "
                f"{demos.get(layout, 0)}"
            )


if __name__ == "__main__":
    main(Path(sys.argv[1]), Path(sys.argv[2]))
