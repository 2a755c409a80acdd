"""How far does the camera condition move the box in the planner's cloud on loco_manip_deep?

The camera condition shows the planner ``s (R p + t)`` of its pelvis-frame cloud, one unknown
similarity per episode (sim/conditions.py). A planner that must walk to the box reads where
the box lies from that cloud, so the shift of the box's centre between the true and the
perturbed cloud, at the episode's start, is how far off such a planner aims before any other
error. Episodes as the evaluation draws them (evaluation seed 0, episodes 0..N-1); given
camera-condition episode logs, the successes among the episodes below and above the median
shift.

    .venv/bin/python docs/results/task1-deep-6000/camera_shift.py 50 [EPISODES.jsonl ...]
"""

import json
import sys

import numpy as np

from equivdp3 import sim
from equivdp3.eval import episode_seeds


def shifts(n: int, task: str = "loco_manip_deep") -> np.ndarray:
    """(n, 3): the box centre's apparent minus true position in the cloud's frame, metres."""
    env = sim.make(task, condition="camera")
    out = []
    for episode in range(n):
        env.reset(seed=episode_seeds(0, episode).scene, capture_cloud=False)
        world = env.privileged()
        pelvis = np.linalg.inv(world["world_T_pelvis"]) @ world["world_T_box_upright"]
        box = pelvis[:3, 3]
        out.append(env.episode_conditions.camera.apply(box[None])[0] - box)
    return np.array(out)


def main() -> None:
    d = shifts(int(sys.argv[1]))
    planar = np.linalg.norm(d[:, :2], axis=1)
    q = np.percentile(planar, [10, 50, 90]) * 100
    print(f"episodes {len(d)}, camera condition, evaluation seed 0")
    print(
        f"box centre's shift in x, y: 10 / 50 / 90th percentile {q[0]:.1f} / {q[1]:.1f} / {q[2]:.1f} cm"
    )
    for axis, name in enumerate("xyz"):
        print(f"  |{name}| median {np.median(np.abs(d[:, axis])) * 100:.1f} cm")
    print(f"episodes with the x, y shift under 7 cm: {int((planar < 0.07).sum())} of {len(d)}")
    near = planar < np.median(planar)
    for path in sys.argv[2:]:
        placed = np.zeros(len(d), dtype=bool)
        for line in open(path):
            row = json.loads(line)
            if row["episode"] < len(d):
                placed[row["episode"]] = row["success"]
        print(
            f"{path}: placed {placed[near].sum()} of {near.sum()} below the median shift, "
            f"{placed[~near].sum()} of {(~near).sum()} above"
        )


if __name__ == "__main__":
    main()
