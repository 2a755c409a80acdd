"""Where the scripted expert still places the box, with the pick_place_goal bin held at one
place (paper layout; mirrored episodes use the place reflected): the measurement the task's
bin region (``reach_centre``, ``reach_radius``) was chosen from. Seeds 0-5 per place, ID.

    .venv/bin/python docs/results/goal-task2/bin_reach.py > docs/results/goal-task2/bin_reach.txt
"""

import numpy as np

from equivdp3 import experts, sim
from equivdp3.sim.record import rollout
from equivdp3.sim.tasks.pick_place_goal import PickPlaceGoalConfig
from equivdp3.stamp import stamp

TASK = "pick_place_goal"
PLACES = [  # bin centre (x, y) in the pelvis frame, paper layout
    (0.28, -0.10), (0.28, -0.14), (0.28, -0.26), (0.28, -0.32),
    (0.32, -0.26), (0.34, -0.23), (0.36, -0.22), (0.36, -0.26),
    (0.40, -0.10), (0.40, -0.14), (0.40, -0.24), (0.40, -0.32),
    (0.44, -0.14), (0.44, -0.22), (0.48, -0.18),
]
SEEDS = range(6)


def main() -> None:
    env = sim.make(TASK, condition="id")
    c = env.task_config
    print(f"# {stamp(TASK)}")
    print("bin_x bin_y in_region placed_of_6 failures")
    for x, y in PLACES:
        PickPlaceGoalConfig.draw_bin = lambda self, rng, x=x, y=y: (x, y)
        inside = x >= c.bin_x_min and y <= c.bin_y_max
        inside &= bool(np.hypot(x - c.reach_centre[0], y - c.reach_centre[1]) <= c.reach_radius)
        placed, failures = 0, []
        for seed in SEEDS:
            result = rollout(env, experts.make(TASK, env), seed, cloud_every=8, record_extras=False)
            placed += result.success
            if not result.success:
                failures.append(result.failure_reason or "unknown")
        print(f"{x:.2f} {y:.2f} {int(inside)} {placed} {','.join(failures) or '-'}", flush=True)


if __name__ == "__main__":
    main()
