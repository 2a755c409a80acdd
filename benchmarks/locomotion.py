"""How the frozen locomotion policy follows the planner's base and torso commands in the env.

    .venv/bin/python benchmarks/locomotion.py [--policy ppo fastsac] [--json out.json]

Task 1's env (``loco_manip``, seed 0), turned to face away from the shelf so that nothing
stands in the way (``robot_yaw = pi``), from standing:
each base-velocity command held for a few seconds, the arms held where they start by the
IK (``hold_command``), the net planar displacement of the pelvis in its starting frame
divided by the time; then each waist offset held standing for 2 s, the waist joint's
reached angle as a share of the offset. Why: a velocity command is an integral the planner
has to close, and how much of it the legs deliver decides how much re-planning a walk
needs (README, "Task 1 and the locomotion policy").
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import math  # noqa: E402

# (name, vx, vy, wz, seconds)
VELOCITIES = [
    ("stand", 0.0, 0.0, 0.0, 4.0),
    ("vx 0.5", 0.5, 0.0, 0.0, 4.0),
    ("vx 0.3", 0.3, 0.0, 0.0, 4.0),
    ("wz 0.8", 0.0, 0.0, 0.8, 3.0),
    ("vy 0.4", 0.0, 0.4, 0.0, 3.0),
]
# (name, index into the torso roll/pitch/yaw command, offset in rad)
WAIST = [("roll 0.2", 0, 0.2), ("pitch 0.3", 1, 0.3), ("yaw 0.5", 2, 0.5)]
WAIST_JOINTS = ("waist_roll_joint", "waist_pitch_joint", "waist_yaw_joint")


def _env(policy: str):
    from equivdp3 import sim

    return sim.make("loco_manip", condition="id", policy=policy, robot_yaw=math.pi)


def _hold(env, cmd, seconds: float) -> bool:
    """Step ``cmd`` for ``seconds``; whether the robot fell."""
    for _ in range(int(round(seconds / env.control_dt))):
        _, _, terminated, truncated, info = env.step(cmd, capture_cloud=False)
        if terminated or truncated:
            return info.get("failure_reason") == "fell"
    return False


def velocity_row(env, name: str, vx: float, vy: float, wz: float, seconds: float):
    from equivdp3 import geometry as tf
    from equivdp3.spec import Command

    env.reset(seed=0)
    cmd = env.hold_command()
    cmd[Command.BASE_VEL] = (vx, vy, wz)
    start = tf.planar(env.privileged()["world_T_pelvis"])
    fell = _hold(env, cmd, seconds)
    moved = tf.planar_in_frame(tf.planar(env.privileged()["world_T_pelvis"]), start)
    rate = moved / seconds
    return {
        "command": name,
        "commanded": [vx, vy, wz],
        "measured": {"vx": rate[0], "vy": rate[1], "wz": rate[2]},
        "seconds": seconds,
        "fell": fell,
    }


def waist_row(env, name: str, axis: int, offset: float):
    from equivdp3.spec import Command

    env.reset(seed=0)
    joint = env.model.joint(WAIST_JOINTS[axis])
    adr = int(joint.qposadr[0])
    q0 = float(env.data.qpos[adr])
    cmd = env.hold_command()
    cmd[Command.TORSO_RPY.start + axis] += offset
    fell = _hold(env, cmd, 2.0)
    reached = float(env.data.qpos[adr]) - q0
    return {
        "command": name,
        "offset": offset,
        "reached": reached,
        "share": reached / offset,
        "fell": fell,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--policy", nargs="+", default=["ppo", "fastsac"])
    ap.add_argument("--json", default=None, help="also write the results here")
    args = ap.parse_args()

    from equivdp3.machine import describe

    print(f"# machine: {describe()}")
    results = {}
    for policy in args.policy:
        env = _env(policy)  # every row starts from the same seeded reset
        rows = [velocity_row(env, *v) for v in VELOCITIES]
        waist = [waist_row(env, *w) for w in WAIST]
        results[policy] = {"velocity": rows, "waist": waist}
        print(f"## {policy}")
        print("| command | vx (m/s) | vy (m/s) | wz (rad/s) | fell |")
        print("|---|---|---|---|---|")
        for r in rows:
            m = r["measured"]
            print(
                f"| {r['command']} | {m['vx']:.3f} | {m['vy']:.3f} | {m['wz']:.3f} | {r['fell']} |"
            )
        print("| waist offset | reached (rad) | share | fell |")
        print("|---|---|---|---|")
        for w in waist:
            print(f"| {w['command']} | {w['reached']:.3f} | {w['share']:.2f} | {w['fell']} |")
    if args.json:
        from equivdp3.io import atomic_write_json
        from equivdp3.stamp import benchmark_record

        atomic_write_json(args.json, benchmark_record(results, threads=1))


if __name__ == "__main__":
    main()
