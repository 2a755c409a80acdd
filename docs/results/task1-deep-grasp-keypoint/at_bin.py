"""At the bin: what does a flagged-frame planner plan? One episode closed loop with the
evaluation's seeds (evaluation seed 0, ID, the `auto` path); every 50 steps the pelvis and
the planned goal in the bin's frame, the box's height, the sampled world-goal flags of the
executed steps and the commanded wrists (as ../task1-deep-grasp-keypoint-relyaw/phases.py).

    .venv/bin/python docs/results/task1-deep-grasp-keypoint/at_bin.py RUN 0 1800

RUN is a trained run directory (weights are not committed).
"""

import sys
from pathlib import Path

import numpy as np
import torch

import equivdp3.policy.planner as P
from equivdp3 import geometry as tf
from equivdp3 import sim
from equivdp3.eval.policies import seed_policy
from equivdp3.eval.seeds import episode_seeds
from equivdp3.policy import DP3Planner
from equivdp3.sim.runners import run_episode
from equivdp3.spec import Command

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "task1-deep-grasp-keypoint-relyaw"))
from phases import CommandRecorder  # noqa: E402  (the other folder's recorder)

flags = []
orig = P.from_planned


def spy(planned, state, anchor=None):
    flags.append(planned[0, :, -1].numpy().copy())
    return orig(planned, state, anchor)


P.from_planned = spy


run, ep, steps = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
torch.set_num_threads(1)
planner = DP3Planner.from_pretrained(f"{run}/policy", precision="auto")
env = sim.make("loco_manip_deep", condition="id")
seeds = episode_seeds(0, ep)
seed_policy(planner, seeds.planner)
rec = CommandRecorder(planner)
trace = []


def on_frame(s, e, o):
    pr = e.privileged()
    trace.append(
        (
            tf.planar(pr["world_T_pelvis"]),
            pr["world_T_box_upright"][:3, 3].copy(),
            tf.planar(pr["world_T_bin"]),
        )
    )


res = run_episode(env, rec, seed=seeds.scene, runner="sync", max_steps=steps, on_frame=on_frame)
a, s = planner.config.action_start, planner.config.n_action_steps
for m in range(0, min(len(rec.cmds), len(trace)), 50):
    pelvis, box, bin_ = trace[m]
    c = rec.cmds[m]
    f = flags[m // s][a : a + s]
    left, right = c[Command.LEFT_WRIST_POS], c[Command.RIGHT_WRIST_POS]
    print(
        m,
        "pelvis-in-bin",
        np.round(tf.planar_in_frame(pelvis[None], bin_)[0], 2),
        f"box z {box[2]:.2f}",
        "goal-in-bin",
        np.round(tf.planar_in_frame(c[Command.BASE_GOAL][None], bin_)[0], 2),
        f"flag {f.min():.2f}..{f.max():.2f}",
        f"wrists x {(left[0] + right[0]) / 2:.2f} gap {left[1] - right[1]:.2f} z {(left[2] + right[2]) / 2:.2f}",
    )
