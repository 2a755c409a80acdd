"""Where does a loco_manip_long planner send the robot at the start of the walk? Each ID
episode (evaluation seed 0) runs closed loop for its first STEPS control steps with the
evaluation's own scene and planner seeds; the stance goal of the last executed step is
read against the expert's grasp stance for that box, beside the box's offset d from the
robot's line (y = 0.18, the shelf's centre line).

    .venv/bin/python docs/results/task1-long-chiral/walk_goal.py RUN 50 200 > walk_goal_ENCODER.jsonl
    .venv/bin/python docs/results/task1-long-chiral/walk_goal.py summary walk_goal_*.jsonl

RUN is a trained run directory of this folder's sweep, of ../task1-long-b25's or of
../task1-long-centroid's (weights are not committed). The summary prints, per file, how the
planned goal's offset from the robot's line follows the expert stance's: a planner that
knows where the box lies follows it (correlation near 1); one that does not sends the robot
to the wrong side for some far boxes (near 0).
"""

import json
import sys
from pathlib import Path

import numpy as np
import torch

from equivdp3 import geometry as tf
from equivdp3 import sim
from equivdp3.eval.policies import seed_policy
from equivdp3.eval.seeds import episode_seeds
from equivdp3.policy import DP3Planner
from equivdp3.sim.runners import run_episode

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "task1-long-b25"))
from mirror_pairs import ROBOT_LINE  # noqa: E402  (beside this file)
from replay_stance import STANCE, GoalRecorder  # noqa: E402  (the replay's own recorder)


def summary(paths: list[str]) -> None:
    print(
        "file | episodes | corr(goal, stance) | median goal error (y) | stance beyond 15 cm: episodes, goal on the wrong side by > 5 cm, median goal error (y)"
    )
    for path in paths:
        rows = [json.loads(line) for line in open(path)]
        stance = np.array([r["stance_y_offset"] for r in rows])
        goal = np.array([r["goal_y_offset"] for r in rows])
        err = np.abs(goal - stance)
        far = np.abs(stance) > 0.15
        wrong = far & (np.sign(goal) != np.sign(stance)) & (np.abs(goal) > 0.05)
        print(
            f"{path.rsplit('/', 1)[-1]} | {len(rows)} | {np.corrcoef(stance, goal)[0, 1]:+.2f} | "
            f"{np.median(err) * 100:.1f} cm | {far.sum()}, {wrong.sum()}, {np.median(err[far]) * 100:.1f} cm"
        )


def records(run: str, n: int, steps: int, task: str = "loco_manip_long"):
    """One record per episode (the module doc); ../task1-deep reads them for its task."""
    torch.set_num_threads(1)
    planner = DP3Planner.from_pretrained(f"{run}/policy")
    env = sim.make(task, condition="id")
    for episode in range(n):
        seeds = episode_seeds(0, episode)
        seed_policy(planner, seeds.planner)
        rec = GoalRecorder(planner)
        box = []
        run_episode(
            env,
            rec,
            seed=seeds.scene,
            runner="sync",
            max_steps=steps,
            on_frame=lambda s, e, o, box=box: (
                box.append(tf.planar(e.privileged()["world_T_box_upright"])) if s == 0 else None
            ),
        )
        ideal = tf.planar_from_frame(np.array([-STANCE, 0.0, 0.0]), box[0])
        goal = np.array(rec.goals[steps - 1])
        err = tf.planar_in_frame(goal[None], ideal)[0]
        yield {
            "episode": episode,
            "box_offset": round(float(box[0][1] - ROBOT_LINE), 3),
            "box_yaw": round(float(box[0][2]), 3),
            "stance_y_offset": round(float(ideal[1] - ROBOT_LINE), 3),
            "goal_y_offset": round(float(goal[1] - ROBOT_LINE), 3),
            "goal_err": np.round(err, 3).tolist(),
        }


def main() -> None:
    if sys.argv[1] == "summary":
        summary(sys.argv[2:])
        return
    for record in records(sys.argv[1], int(sys.argv[2]), int(sys.argv[3])):
        print(json.dumps(record), flush=True)


if __name__ == "__main__":
    main()
