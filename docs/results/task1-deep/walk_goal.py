"""Where does a loco_manip_deep planner send the robot at the start of the walk, along the
shelf (y) and towards it (x)? ../task1-long-chiral/walk_goal.py's records (each ID episode of
evaluation seed 0 run closed loop for its first STEPS control steps; the planned stance goal
of the last executed step against the expert's grasp stance for that box), on this task, with
the box's x (the shelf's distance) beside them.

    .venv/bin/python docs/results/task1-deep/walk_goal.py RUN 50 200 > walk_goal_ENCODER.jsonl
    .venv/bin/python docs/results/task1-deep/walk_goal.py summary walk_goal_*.jsonl

RUN is a trained run directory of this folder's sweeps (weights are not committed). The
summary prints, per file, the median goal error towards the shelf (x, against the approach
stance) and along it (y), and how the planned goal follows the box in each.
"""

import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "task1-long-chiral"))
from walk_goal import records  # noqa: E402  (../task1-long-chiral)


def summary(paths: list[str]) -> None:
    """At STEPS = 200 (4 s) the expert is still walking to its approach stance for most boxes,
    ``stance_far - stance_grasp`` behind the grasp stance the records are read against, so
    the x error is given against the approach stance, signed, per third of the box's x range."""
    from equivdp3.experts.loco_manip import LocoManipExpertConfig
    from equivdp3.sim.tasks.loco_manip import LocoManipDeepConfig

    c = LocoManipExpertConfig()
    behind = c.stance_far - c.stance_grasp
    lo, hi = LocoManipDeepConfig().box_x
    edges = np.linspace(lo, hi, 4)
    print(
        "file | episodes | median |goal error| x (approach stance), y | corr(goal, box) x, y"
        " | mean signed x error per third of the box's x range (near to far)"
    )
    for path in paths:
        rows = [json.loads(line) for line in open(path)]
        err = np.array([r["goal_err"][:2] for r in rows]) + [behind, 0.0]
        box_x = np.array([r["box_x"] for r in rows])
        stance_y = np.array([r["stance_y_offset"] for r in rows])
        goal_y = np.array([r["goal_y_offset"] for r in rows])
        med = np.median(np.abs(err), axis=0) * 100
        cx = np.corrcoef(box_x, box_x + err[:, 0])[0, 1]
        cy = np.corrcoef(stance_y, goal_y)[0, 1]
        thirds = np.digitize(box_x, edges[1:-1])
        signed = ", ".join(f"{err[thirds == k, 0].mean() * 100:+.1f} cm" for k in range(3))
        print(
            f"{path.rsplit('/', 1)[-1]} | {len(rows)} | {med[0]:.1f} cm, {med[1]:.1f} cm | "
            f"{cx:+.2f}, {cy:+.2f} | {signed}"
        )


def main() -> None:
    if sys.argv[1] == "summary":
        summary(sys.argv[2:])
        return
    import equivdp3.sim as sim
    from equivdp3.eval.seeds import episode_seeds

    env = sim.make("loco_manip_deep", condition="id")
    run, n, steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
    for record in records(run, n, steps, task="loco_manip_deep"):
        env.reset(seed=episode_seeds(0, record["episode"]).scene, capture_cloud=False)
        record["box_x"] = round(float(env.episode_meta["box_start"][0]), 3)
        print(json.dumps(record), flush=True)


if __name__ == "__main__":
    main()
