"""Why a planner's box ends over the bin but not placed: replay a run's `held_over_bin` ID
episodes (same seeds, so the same episodes as its log) and print where the box stands at
the end against the variant's test (upright within 5 deg, bottom within 1 cm of the bin
floor, at rest). The weights are not committed; RUN is a sweep's run folder.

    .venv/bin/python docs/results/goal-task2/held_over_bin.py RUN [EPISODES_JSONL]
"""

import json
import sys
from pathlib import Path

import numpy as np

from equivdp3.eval.identity import policy_id
from equivdp3.eval.worker import EpisodeWorker, WorkerSpec
from equivdp3.stamp import stamp

TASK = "pick_place_goal"


def main(run: Path, log: Path) -> None:
    records = [json.loads(line) for line in log.read_text().splitlines() if line.strip()]
    held = [r for r in records if r.get("end_stage") == "held_over_bin"]
    if not held:
        raise SystemExit(f"{log}: no episode ended held_over_bin")
    first = held[0]
    spec = WorkerSpec(
        kind="planner",
        task=TASK,
        condition=first["condition"],
        policy_dir=str(run / "policy"),
        policy_id=policy_id(run / "policy"),
        seed=0,
        precision=first["precision"] or "auto",
    )
    worker = EpisodeWorker(spec)
    env, c = worker.env, worker.env.task_config
    print(f"# {stamp(TASK)}")
    print(f"# {len(held)} of {len(records)} episodes ended held_over_bin (evaluation seed 0)")
    print("episode seed same_end bottom_above_floor_cm tilt_deg speed_m_s")
    for r in held:
        record = worker.run(r["episode"])
        d = env.data
        bottom = d.xpos[env._box, 2] - c.box_size[2] / 2 - d.xpos[env._bin, 2]
        tilt = np.degrees(np.arccos(np.clip(d.xmat[env._box].reshape(3, 3)[2, 2], -1, 1)))
        speed = np.linalg.norm(d.qvel[env._box_dadr : env._box_dadr + 3])
        same = record.end_stage == r["end_stage"] and record.length == r["length"]
        print(
            f"{r['episode']} {r['seed']} {int(same)} {100 * bottom:.1f} {tilt:.1f} {speed:.3f}",
            flush=True,
        )
    worker.close()


if __name__ == "__main__":
    run = Path(sys.argv[1])
    main(run, Path(sys.argv[2]) if len(sys.argv) > 2 else run / "eval" / "id" / "episodes.jsonl")
