"""How lenient Arena's success test (the paper's tasks) is: the Task 2 expert carrying the
box to a place beside the bin's centre, by each offset below, seeds 0-3 of ``pick_place``.
Printed per episode: success, where the box ended relative to the bin, and its tilt.

    .venv/bin/python docs/results/goal-task2/arena_leniency.py > docs/results/goal-task2/arena_leniency.txt
"""

import numpy as np

from equivdp3 import experts, sim
from equivdp3.sim.record import rollout
from equivdp3.stamp import stamp

TASK = "pick_place"
OFFSETS = [(0.0, 0.0), (0.0, 0.05), (0.0, 0.09), (0.0, 0.13), (0.04, 0.0), (0.08, 0.0)]


def main() -> None:
    env = sim.make(TASK, condition="id")
    truth = env.task_privileged
    print(f"# {stamp(TASK)}")
    print("dx dy seed success box_minus_bin_xyz tilt_deg")
    for dx, dy in OFFSETS:

        def aimed(dx=dx, dy=dy) -> dict:
            out = truth()
            world_T_bin = out["world_T_bin"].copy()
            world_T_bin[:2, 3] += dx, dy
            return {**out, "world_T_bin": world_T_bin}

        env.task_privileged = aimed
        for seed in range(4):
            result = rollout(env, experts.make(TASK, env), seed, cloud_every=8, record_extras=False)
            d = env.data
            rel = d.xpos[env._box] - d.xpos[env._bin]
            tilt = np.degrees(np.arccos(np.clip(d.xmat[env._box][8], -1.0, 1.0)))
            print(f"{dx:.2f} {dy:.2f} {seed} {int(result.success)} {np.round(rel, 3).tolist()} {tilt:.0f}")


if __name__ == "__main__":
    main()
