"""How much of the loco_manip_long cloud is the robot itself while it walks to the shelf?

The invariant encoders would need a robot-fixed reference in the cloud to place the box
relative to the robot. The rays see the robot's collision capsules (the camera's default
geom groups), so this counts, along the scripted expert's approach (steps 60-300, every 60),
the cloud points within 5 mm of a robot capsule's surface and those on the two hand capsules.

    .venv/bin/python docs/results/task1-long-chiral/robot_points.py > robot_points.txt
"""

import numpy as np

from equivdp3 import sim
from equivdp3.experts.loco_manip import LocoManipExpert

SEEDS = range(10)
STEPS = (60, 120, 180, 240, 300)
CAPSULE = 3  # mujoco.mjtGeom.mjGEOM_CAPSULE
ROBOT_GROUP = 3  # the G1's collision geoms


def on_capsules(env, points_pelvis: np.ndarray) -> tuple[int, int]:
    """(points on any robot capsule, points on a hand capsule)."""
    m, d = env.model, env.data
    world_T_pelvis = env.privileged()["world_T_pelvis"]
    points = points_pelvis @ world_T_pelvis[:3, :3].T + world_T_pelvis[:3, 3]
    robot = np.zeros(len(points), bool)
    hands = np.zeros(len(points), bool)
    for i in np.flatnonzero((m.geom_group == ROBOT_GROUP) & (m.geom_type == CAPSULE)):
        local = (points - d.geom_xpos[i]) @ d.geom_xmat[i].reshape(3, 3)
        radius, half_length = m.geom_size[i][:2]
        axis = np.clip(local[:, 2], -half_length, half_length)
        local[:, 2] -= axis
        hit = np.linalg.norm(local, axis=1) - radius < 0.005
        robot |= hit
        if "hand" in m.geom(i).name:
            hands |= hit
    return int(robot.sum()), int(hands.sum())


def main() -> None:
    env = sim.make("loco_manip_long", condition="id")
    print(f"points of 1024 (on the robot / on its hands) at steps {STEPS}")
    hand_counts = []
    for seed in SEEDS:
        expert = LocoManipExpert(env)
        obs, _ = env.reset(seed=seed)
        expert.reset()
        history, counts, step = [obs, obs], [], 0
        box_y = env.privileged()["world_T_box_upright"][1, 3]
        while step < max(STEPS):
            for command in expert.predict_action_chunk(history[-2:]):
                obs, *_ = env.step(command)
                step += 1
                history.append(obs)
                if step in STEPS:
                    counts.append(on_capsules(env, obs["point_cloud"]))
        hand_counts += [h for _, h in counts]
        cells = "  ".join(f"{r}/{h}" for r, h in counts)
        print(f"seed {seed}  box y {box_y:+.2f} m  {cells}")
    print(
        f"hand points: min {min(hand_counts)}, median {int(np.median(hand_counts))}, max {max(hand_counts)}"
    )


if __name__ == "__main__":
    main()
