"""What a planner that does not see the bin can at best do on pick_place_goal: the scripted
expert, told the right side but carrying to the bin's average place on that side (the mean
of 20,000 draws from the task's region), over seeded ID episodes. The expert grasps from the
true box pose, so this bounds a blind planner from above: it must also guess the side (about
half the episodes) and grasp without seeing the box.

    .venv/bin/python docs/results/goal-task2/average_bin.py 40 > docs/results/goal-task2/average_bin.txt

A second argument names another variant of it (``pick_place_goal_tight``: ../goal-tight).
"""

import sys

import numpy as np

from equivdp3 import experts, sim
from equivdp3.sim.record import rollout
from equivdp3.stamp import stamp


def main(episodes: int, task: str) -> None:
    env = sim.make(task, condition="id")
    rng = np.random.default_rng(0)
    average = np.mean([env.task_config.draw_bin(rng) for _ in range(20_000)], axis=0)
    truth = env.task_privileged

    def average_bin() -> dict:
        out = truth()
        world_T_bin = out["world_T_bin"].copy()
        world_T_bin[:2, 3] = average[0], np.sign(world_T_bin[1, 3]) * abs(average[1])
        return {**out, "world_T_bin": world_T_bin}

    env.task_privileged = average_bin
    print(f"# {stamp(task)}")
    print(f"# average bin place (paper layout): x {average[0]:.3f} m, y {average[1]:.3f} m")
    print("seed layout bin_x bin_y miss_cm success failure")
    successes = 0
    for seed in range(episodes):
        result = rollout(env, experts.make(task, env), seed, cloud_every=8, record_extras=False)
        x, y = env.episode_meta["bin_start"]
        miss = 100 * np.hypot(x - average[0], abs(y) - abs(average[1]))
        successes += result.success
        print(
            f"{seed} {env.episode_meta['layout']} {x:.3f} {y:.3f} {miss:.1f} "
            f"{int(result.success)} {result.failure_reason or '-'}",
            flush=True,
        )
    print(f"# {successes} of {episodes} placed")


if __name__ == "__main__":
    main(int(sys.argv[1]), sys.argv[2] if len(sys.argv) > 2 else "pick_place_goal")
