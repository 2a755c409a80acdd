"""From recorded depth frames to planner commands: what a G1 with a RealSense runs.

A frame directory (``equivdp3.perception.frames``: 16-bit PNG depth in millimetres, an
intrinsics JSON, and per frame the camera's pose in the pelvis frame and the 28-d state)
goes through the same crop and farthest-point sampling as the simulator's head camera, and a
trained planner turns each observation into a 23-d command (the first one of each chunk is
planned from that frame and the one before). Without a robot, record a directory from the
simulator first:

    .venv/bin/python examples/depth_to_actions.py record-sim --out frames --steps 48
    .venv/bin/python examples/depth_to_actions.py plan --frames frames \\
        --policy runs/pick_place/equivdp3/n10/seed42 --out actions.jsonl

On the robot, write the same directory from the camera driver (depth as uint16 mm, the
intrinsics of the depth stream, ``pelvis_T_camera`` from the waist joints' kinematics and
``gravity_R_pelvis`` from the IMU) and run ``plan`` on it.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np


def record_sim(out: Path, task: str, seed: int, steps: int) -> None:
    """Frames of a scripted-expert episode, as the head camera's depth stream would give them."""
    from equivdp3.sim.render import choose_gl_backend

    if not choose_gl_backend():
        raise SystemExit("no headless OpenGL backend (EGL or OSMesa): cannot render depth")
    from equivdp3 import experts, sim
    from equivdp3.perception.frames import write_frames

    env = sim.make(task)
    obs, _ = env.reset(seed=seed)
    expert = experts.make(task, env)
    expert.reset()
    frames = []
    for _ in range(steps):
        pelvis_T_camera, gravity_R_pelvis = env.head_camera_pose()
        frames.append(
            {
                "depth": env.render_depth(),
                "pelvis_T_camera": pelvis_T_camera,
                "gravity_R_pelvis": gravity_R_pelvis,
                "state": obs["state"],
            }
        )
        obs, *_ = env.step(expert.select_action(obs))
    write_frames(out, env.camera_config.intrinsics(), frames)
    print(f"wrote {len(frames)} frames of {task} (seed {seed}) to {out}")


def plan(frames: Path, policy: Path, out: Path, device: str) -> None:
    from equivdp3.perception.frames import read_frames
    from equivdp3.policy.planner import DP3Planner
    from equivdp3.sim.camera import CameraConfig

    policy_dir = policy / "policy" if (policy / "policy").is_dir() else policy
    planner = DP3Planner.from_pretrained(policy_dir, device=device)
    planner.reset(seed=0)
    lines = []
    for i, obs in enumerate(read_frames(frames, CameraConfig())):
        for warning in obs.pop("warnings"):
            print(f"frame {i}: {warning}")
        command = planner.select_action(obs)
        lines.append(json.dumps({"frame": i, "command": np.asarray(command).tolist()}) + "\n")
    out.write_text("".join(lines))
    print(f"planned {len(lines)} commands from {frames} with {policy_dir} into {out}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    rec = sub.add_parser("record-sim", help="write a frame directory from the simulator")
    rec.add_argument("--out", type=Path, required=True)
    rec.add_argument("--task", default="pick_place")
    rec.add_argument("--seed", type=int, default=0)
    rec.add_argument("--steps", type=int, default=48)
    pl = sub.add_parser("plan", help="plan commands from a frame directory")
    pl.add_argument("--frames", type=Path, required=True)
    pl.add_argument("--policy", type=Path, required=True, help="a run or policy directory")
    pl.add_argument("--out", type=Path, default=Path("actions.jsonl"))
    pl.add_argument("--device", default="cpu")
    args = ap.parse_args()
    if args.command == "record-sim":
        record_sim(args.out, args.task, args.seed, args.steps)
    else:
        plan(args.frames, args.policy, args.out, args.device)


if __name__ == "__main__":
    main()
