"""The tasks' precision budget: the scripted expert's success when its commands are perturbed.

    .venv/bin/python benchmarks/precision_budget.py --task pick_place [--episodes 50]
        [--seed 8000] [--json out.json]

Per setting (``equivdp3.experts.perturb``): per-step Gaussian noise and constant per-episode
offsets on the wrist positions and the wrist orientations, and for Task 1 on the base
commands (velocities, or the pelvis goal of ``loco_manip_stance``); each over the same
seeded episodes (``seed``, ``seed + 1``, ...), no clouds.
A planner's error can be held against these: it has to stay where the expert still succeeds.
Prints success with a 95 % Wilson interval and the failure reasons per setting.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import math  # noqa: E402
import time  # noqa: E402
from collections import Counter  # noqa: E402

from equivdp3.spec import TASK_SPECS  # noqa: E402

CM, DEG = 0.01, math.pi / 180
WRIST_SETTINGS = [
    {},
    *({"pos_noise": s * CM} for s in (0.5, 1, 2)),
    *({"pos_offset": s * CM} for s in (0.5, 1, 2, 4)),
    *({"rot_noise": s * DEG} for s in (2, 5, 10)),
    *({"rot_offset": s * DEG} for s in (5, 10, 20)),
]
VELOCITY_SETTINGS = [
    *({"vel_noise": s} for s in (0.05, 0.1, 0.2)),
    *({"vel_offset": s} for s in (0.05, 0.1, 0.2)),
]
# a stance goal's entries are x, y (metres) and yaw (radians): one number perturbs all three
GOAL_SETTINGS = [
    *({"vel_noise": s * CM} for s in (2, 5, 10)),
    *({"vel_offset": s * CM} for s in (2, 5, 10)),
]


def base_settings(task: str) -> list[dict]:
    """The base-command settings of a walking task, in the units of its base command."""
    spec = TASK_SPECS[task]
    if spec.family != "loco_manip":
        return []
    return GOAL_SETTINGS if spec.base_command == "stance" else VELOCITY_SETTINGS


def label(setting: dict, base_command: str = "velocity") -> str:
    """The setting in the units it was chosen in: cm, degrees, m/s (rad/s for wz); a stance
    goal's in cm (and as many hundredths of a radian of yaw)."""
    units = {"pos": (1 / CM, "cm"), "rot": (1 / DEG, "deg"), "vel": (1.0, "m/s")}
    if base_command == "stance":
        units["vel"] = (1 / CM, "cm")
    parts = []
    for key, value in setting.items():
        scale, unit = units[key.split("_")[0]]
        name = key.replace("_", " ")
        if base_command == "stance":
            name = name.replace("vel", "goal")
        parts.append(f"{name} {value * scale:g} {unit}")
    return ", ".join(parts) or "none"


def run_setting(task: str, setting: dict, seeds: list[int], env) -> dict:
    from equivdp3 import experts
    from equivdp3.analysis.stats import wilson_interval
    from equivdp3.experts.perturb import Perturbation, PerturbedPolicy
    from equivdp3.sim.record import rollout

    pert = Perturbation(**setting)
    reasons: Counter[str] = Counter()
    ok = 0
    t0 = time.process_time()
    for seed in seeds:
        policy = PerturbedPolicy(experts.make(task, env), pert, seed)
        result = rollout(env, policy, seed, cloud_every=10**9, record_extras=False)
        ok += result.success
        if not result.success:
            reasons[result.failure_reason or "unknown"] += 1
    lo, hi = wilson_interval(ok, len(seeds))
    return {
        "setting": setting,
        "label": label(setting, TASK_SPECS[task].base_command),
        "successes": ok,
        "episodes": len(seeds),
        "wilson_95": [lo, hi],
        "failure_reasons": dict(reasons),
        "cpu_s": time.process_time() - t0,
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--task", default="pick_place", choices=list(TASK_SPECS))
    ap.add_argument("--episodes", type=int, default=50)
    ap.add_argument("--seed", type=int, default=8000)
    ap.add_argument("--json", default=None, help="also write the rows here (after each row)")
    ap.add_argument(
        "--only",
        default=None,
        help="comma-separated kinds to run: none, pos, rot, vel (default all)",
    )
    args = ap.parse_args()

    from equivdp3 import sim
    from equivdp3.machine import describe

    env = sim.make(args.task, condition="id")
    seeds = list(range(args.seed, args.seed + args.episodes))
    settings = WRIST_SETTINGS + base_settings(args.task)
    if args.only:
        kinds = set(args.only.split(","))
        settings = [s for s in settings if ({k.split("_")[0] for k in s} or {"none"}) <= kinds]
    print(f"# {args.task}: expert success under perturbed commands, seeds {seeds[0]}..{seeds[-1]}")
    print(f"# machine: {describe()}")
    print("| perturbation | success | 95% CI | failures | CPU s |")
    print("|---|---|---|---|---|")
    rows = []
    for setting in settings:
        row = run_setting(args.task, setting, seeds, env)
        rows.append(row)
        lo, hi = row["wilson_95"]
        print(
            f"| {row['label']} | {row['successes']}/{row['episodes']} | "
            f"{100 * lo:.0f}-{100 * hi:.0f}% | {row['failure_reasons'] or '-'} | {row['cpu_s']:.0f} |",
            flush=True,
        )
        if args.json:
            from equivdp3.io import atomic_write_json
            from equivdp3.stamp import benchmark_record

            record = benchmark_record({"task": args.task, "rows": rows}, task=args.task, threads=1)
            atomic_write_json(args.json, record)


if __name__ == "__main__":
    main()
