"""When the lifted-but-not-placed episodes lifted: a box lifted late has too little of the
1800-step episode left for the carry and the place (the placed episodes' own lift-to-place
time says how much they need), so it ends held without having stalled. Reads committed
per-episode logs only.

    .venv/bin/python docs/results/task1-deep-seed44/timing.py LABEL=EPISODES_JSONL[,MORE] ...

Run from the repository root; the committed output is timing.txt.
"""

import json
import statistics
import sys
from pathlib import Path

EPISODE_STEPS = 1800  # loco_manip_deep's episode length at 50 Hz


def load(paths: str) -> list[dict]:
    return [json.loads(line) for p in paths.split(",") for line in Path(p).read_text().splitlines()]


def main() -> None:
    print("# timing.py: lift (sg2), carry (sg3) and place (sg4) steps of the episodes that lifted")
    for arg in sys.argv[1:]:
        label, paths = arg.split("=", 1)
        rows = load(paths)
        lifted = [r for r in rows if r["subgoals"].get("sg2") is not None]
        placed = [r for r in lifted if r["success"]]
        held = [r for r in lifted if not r["success"]]
        need = max((r["subgoals"]["sg4"] - r["subgoals"]["sg2"] for r in placed), default=0)
        late = [r for r in held if EPISODE_STEPS - r["subgoals"]["sg2"] < need]
        print(f"## {label}: {len(rows)} episodes, {len(lifted)} lifted, {len(placed)} placed")
        if placed:
            spans = [r["subgoals"]["sg4"] - r["subgoals"]["sg2"] for r in placed]
            lifts = [r["subgoals"]["sg2"] for r in placed]
            print(
                f"placed: lift at step {statistics.median(lifts):.0f} (median), lift to place "
                f"{statistics.median(spans):.0f} steps (median), {need} at most"
            )
        print(
            f"lifted, not placed: {len(held)}; lifted with fewer steps left than the slowest "
            f"placed episode's lift to place: {len(late)}; with more: {len(held) - len(late)}"
        )
        by_stage: dict[str, list[int]] = {}
        for r in held:
            by_stage.setdefault(r["end_stage"], []).append(r["subgoals"]["sg2"])
        for stage, lifts in sorted(by_stage.items()):
            print(f"  {stage}: lifted at steps {sorted(lifts)}")


if __name__ == "__main__":
    main()
