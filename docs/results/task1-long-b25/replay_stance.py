"""Closed-loop replay of logged ``loco_manip_long`` ID episodes: where does the walk to the
grasp end, and is it the planner's stance goal or the walk that is off?

    .venv/bin/python docs/results/task1-long-b25/replay_stance.py RUN EPISODES_JSONL 0,1,2 \
        > replay_ENCODER.jsonl

RUN is a trained run directory (its ``policy/``; weights are not committed, so this needs
the run rebuilt by this folder's sweep), EPISODES_JSONL its logged evaluation (evaluation
seed 0); each listed episode is replayed with the evaluation's own scene and planner seeds,
and ``same_as_logged`` says whether it ended as logged. The pelvis and the planner's goal are
read in the frame of the expert's grasp stance (the box's upright planar pose moved back by
the expert's ``stance_grasp``), at the step where the pelvis came closest to it.
"""

import json
import sys

import numpy as np
import torch

from equivdp3 import geometry as tf
from equivdp3 import sim
from equivdp3.eval.policies import seed_policy
from equivdp3.eval.seeds import episode_seeds
from equivdp3.experts.loco_manip import LocoManipExpertConfig
from equivdp3.policy import DP3Planner
from equivdp3.sim.runners import run_episode
from equivdp3.spec import Command

STANCE = LocoManipExpertConfig().stance_grasp


class GoalRecorder:
    """The planner, with the stance goal of every executed step kept."""

    def __init__(self, policy):
        self.policy, self.goals = policy, []

    def __getattr__(self, name):
        return getattr(self.policy, name)

    def predict_action_chunk(self, history):
        chunk = np.asarray(self.policy.predict_action_chunk(history), dtype=np.float64)
        self.goals.extend(chunk[: self.policy.n_action_steps, Command.BASE_GOAL])
        return chunk


def replay(planner, env, episode: int, logged: dict) -> dict:
    seeds = episode_seeds(0, episode)
    seed_policy(planner, seeds.planner)
    recorder = GoalRecorder(planner)
    trace = []

    def on_frame(step, env, obs):
        pr = env.privileged()
        trace.append((tf.planar(pr["world_T_pelvis"]), tf.planar(pr["world_T_box_upright"])))

    res = run_episode(env, recorder, seed=seeds.scene, runner="sync", on_frame=on_frame)
    pelvis = np.array([p for p, _ in trace])
    box = trace[0][1]
    ideal = tf.planar_from_frame(np.array([-STANCE, 0.0, 0.0]), box)
    err = tf.planar_in_frame(pelvis, ideal)  # the pelvis in the ideal stance's frame
    goal_err = tf.planar_in_frame(np.array(recorder.goals), ideal)
    n = min(len(goal_err), len(pelvis))
    dist = np.linalg.norm(err[:n, :2], axis=1)
    closest = int(np.argmin(dist))
    return {
        "episode": episode,
        "success": bool(res.success),
        "same_as_logged": bool(res.success) == logged["success"]
        and int(res.length) == logged["length"],
        "end_stage": res.end_stage,
        "box_y": round(float(box[1]), 3),
        "box_yaw": round(float(box[2]), 3),
        "closest_step": closest,
        "closest_dist": round(float(dist[closest]), 3),
        "pelvis_err_at_closest": np.round(err[closest], 3).tolist(),
        "goal_err_at_closest": np.round(goal_err[closest], 3).tolist(),
    }


def main() -> None:
    torch.set_num_threads(1)
    run, log, episodes = sys.argv[1], sys.argv[2], [int(e) for e in sys.argv[3].split(",")]
    logged = {r["episode"]: r for r in map(json.loads, open(log))}
    planner = DP3Planner.from_pretrained(f"{run}/policy")
    env = sim.make("loco_manip_long", condition="id")
    for episode in episodes:
        print(json.dumps(replay(planner, env, episode, logged[episode])), flush=True)


if __name__ == "__main__":
    main()
