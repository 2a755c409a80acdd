"""Where does the walk end and what do the hands do? Closed loop with the evaluation's scene
and planner seeds (evaluation seed 0, ID, the `auto` inference path), every 50 steps of
each listed episode: the pelvis and the planned stance goal in the box's frame (the expert's
grasp stance is (-0.30, 0, 0) there) and the commanded wrists (mean x, gap between them,
mean z, pelvis frame: ready 0.12 / 0.60, pregrasp about 0.27 / 0.36, squeezed about 0.28).

    .venv/bin/python docs/results/task1-deep-grasp-keypoint-relyaw/phases.py RUN 0,1,2 900

RUN is a trained run directory (weights are not committed).
"""

import sys

import numpy as np
import torch

from equivdp3 import geometry as tf
from equivdp3 import sim
from equivdp3.eval.policies import seed_policy
from equivdp3.eval.seeds import episode_seeds
from equivdp3.policy import DP3Planner
from equivdp3.sim.runners import run_episode
from equivdp3.spec import Command


class CommandRecorder:
    """The planner, with the command of every executed step kept (../task1-deep-grasp-keypoint
    /at_bin.py uses it too)."""

    def __init__(self, policy):
        self.policy, self.cmds = policy, []

    def __getattr__(self, name):
        return getattr(self.policy, name)

    def predict_action_chunk(self, history):
        chunk = np.asarray(self.policy.predict_action_chunk(history), dtype=np.float64)
        self.cmds.extend(chunk[: self.policy.n_action_steps])
        return chunk


def main() -> None:
    run, eps, steps = sys.argv[1], [int(e) for e in sys.argv[2].split(",")], int(sys.argv[3])
    torch.set_num_threads(1)
    planner = DP3Planner.from_pretrained(f"{run}/policy", precision="auto")
    env = sim.make("loco_manip_deep", condition="id")
    for ep in eps:
        seeds = episode_seeds(0, ep)
        seed_policy(planner, seeds.planner)
        rec = CommandRecorder(planner)
        trace = []

        def on_frame(s, e, o, trace=trace):
            pr = e.privileged()
            trace.append((tf.planar(pr["world_T_pelvis"]), tf.planar(pr["world_T_box_upright"])))

        run_episode(env, rec, seed=seeds.scene, runner="sync", max_steps=steps, on_frame=on_frame)
        print("episode", ep)
        for m in range(50, min(len(rec.cmds), len(trace)), 50):
            pelvis, box = trace[m]
            c = rec.cmds[m]
            p = tf.planar_in_frame(pelvis[None], box)[0]
            g = tf.planar_in_frame(c[Command.BASE_GOAL][None], box)[0]
            left, right = c[Command.LEFT_WRIST_POS], c[Command.RIGHT_WRIST_POS]
            print(
                m,
                "pelvis",
                np.round(p, 3),
                "goal",
                np.round(g, 3),
                f"wrists x {(left[0] + right[0]) / 2:.3f} gap {left[1] - right[1]:.3f} z {(left[2] + right[2]) / 2:.3f}",
            )


if __name__ == "__main__":
    main()
