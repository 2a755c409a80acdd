"""Simulation speed on one core: real-time factor of Task 2 expert rollouts, and the median
cost of one physics step, one IK solve and one cloud capture.

    .venv/bin/python benchmarks/sim.py [--episodes 2] [--seed 0] [--steps 500] [--json out.json]

Real-time factor = simulated seconds (steps x 0.02 s) / wall seconds, three ways:

- ``planner-rate clouds``: the expert drives the env, clouds are captured on the steps that
  feed a T_obs = 2, T_act = 8 planner (2 of every 8 steps, as the sync runner does for the
  paper's planner): physics + IK + clouds as in an evaluation, without the network;
- ``no clouds``: physics + IK only;
- ``run_episode (expert)``: the sync runner with the expert's own n_obs/n_action steps (the
  cost of data generation, where every step's cloud is recorded when the expert replans
  every step).

BLAS/OpenMP are set to one thread before numpy loads (``--pin`` also pins the process to one
CPU, which on a busy shared machine measures the neighbours too). The
machine is shared, so numbers drift between runs; report the median of the episodes.
"""

from __future__ import annotations

import os

for _var in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import argparse  # noqa: E402
import statistics  # noqa: E402
import time  # noqa: E402

PLANNER_OBS, PLANNER_ACT = 2, 8


def pin_to_one_core() -> int | None:
    if not hasattr(os, "sched_setaffinity"):
        return None
    cpu = min(os.sched_getaffinity(0))
    os.sched_setaffinity(0, {cpu})
    return cpu


def expert_rollout(env, expert, seed: int, steps: int, cloud_schedule) -> tuple[float, int]:
    """(wall seconds, steps done) of one expert episode with clouds where ``cloud_schedule(j)``."""
    obs, _ = env.reset(seed=seed, capture_cloud=True)
    expert.reset()
    history = [obs]
    done, j = False, 0
    start = time.perf_counter()
    while not done and j < steps:
        for command in expert.predict_action_chunk(history[-expert.n_obs_steps :]):
            obs, _, terminated, truncated, _ = env.step(
                command, capture_cloud=cloud_schedule(j + 1)
            )
            history = history[-expert.n_obs_steps :] + [obs]
            j += 1
            done = terminated or truncated or j >= steps
            if done:
                break
    return time.perf_counter() - start, j


def median_call_ms(fn, repeats: int, warmup: int = 5) -> float:
    for _ in range(warmup):
        fn()
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return 1e3 * statistics.median(times)


def per_call_costs(env, expert, seed: int, into_episode: int, repeats: int) -> dict[str, float]:
    """Median per-call cost at a state ``into_episode`` steps into an expert episode."""
    import mujoco

    from equivdp3.sim.camera import CameraConfig, EgocentricCamera

    _, done_steps = expert_rollout(env, expert, seed, into_episode, lambda j: False)
    if done_steps < into_episode:  # the episode ended early: stop half-way through it instead
        into_episode = done_steps // 2
        expert_rollout(env, expert, seed, into_episode, lambda j: False)
    m, d = env.model, env.data
    out = {"contacts_at_state": float(d.ncon), "state_step": float(into_episode)}
    out["cloud capture (env.capture_cloud)"] = median_call_ms(env.capture_cloud, repeats)
    camera = EgocentricCamera(m, CameraConfig(**env.config.camera_options))
    out["cloud ray cast only (mj_multiRay)"] = median_call_ms(lambda: camera.cast(d), repeats)
    pelvis_T_left, pelvis_T_right = env.ik.forward(env.ik.q)
    out["IK solve (pink, one QP)"] = median_call_ms(
        lambda: env.ik.solve(pelvis_T_left, pelvis_T_right), repeats
    )
    out["physics substep (mj_step, 5 ms)"] = median_call_ms(lambda: mujoco.mj_step(m, d), repeats)
    hold = env.hold_command()
    out["control step (env.step, 4 substeps + IK, no cloud)"] = median_call_ms(
        lambda: env.step(hold, capture_cloud=False), min(repeats, 50)
    )
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="pick_place")
    parser.add_argument("--episodes", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--steps", type=int, default=None, help="cap per episode")
    parser.add_argument("--repeats", type=int, default=200, help="calls per per-call median")
    parser.add_argument("--json", default=None, help="also write the numbers here (atomic)")
    parser.add_argument(
        "--pin", action="store_true", help="pin to one CPU (worse on a busy shared machine)"
    )
    args = parser.parse_args()
    cpu = pin_to_one_core() if args.pin else None
    load_before = os.getloadavg()

    from equivdp3 import experts, sim
    from equivdp3.sim.runners import needs_cloud, run_episode

    env = sim.make(args.task)
    expert = experts.make(args.task, env)
    steps = args.steps or env.max_steps
    schedules = {
        "planner-rate clouds (2 of 8 steps)": lambda j: needs_cloud(j, PLANNER_OBS, PLANNER_ACT),
        "no clouds": lambda j: False,
    }
    rtf: dict[str, list[float]] = {name: [] for name in [*schedules, "run_episode (expert)"]}
    lengths = []
    for k in range(args.episodes):
        seed = args.seed + k
        for name, schedule in schedules.items():
            wall, n = expert_rollout(env, expert, seed, steps, schedule)
            rtf[name].append(n * env.control_dt / wall)
        start = time.perf_counter()
        result = run_episode(env, expert, seed=seed, max_steps=steps)
        rtf["run_episode (expert)"].append(
            result.length * env.control_dt / (time.perf_counter() - start)
        )
        lengths.append(result.length)
    costs = per_call_costs(env, expert, args.seed, min(120, steps), args.repeats)

    load_after = os.getloadavg()
    where = f"pinned to CPU {cpu}" if cpu is not None else "one thread"
    print(
        f"task {args.task}, {args.episodes} episodes, lengths {lengths}, {where}, "
        f"1-min load average {load_before[0]:.1f} -> {load_after[0]:.1f} on {os.cpu_count()} CPUs"
    )
    print("| rollout | real-time factor (median) | per episode |\n|---|---|---|")
    for name, values in rtf.items():
        per = ", ".join(f"{v:.1f}" for v in values)
        print(f"| {name} | {statistics.median(values):.1f}x | {per} |")
    print("\n| call | median ms |\n|---|---|")
    for name, value in costs.items():
        if name not in ("contacts_at_state", "state_step"):
            print(f"| {name} | {value:.3f} |")
    print(
        f"(per-call state: step {int(costs['state_step'])} of seed {args.seed}, "
        f"{int(costs['contacts_at_state'])} contacts)"
    )
    if args.json:
        from equivdp3.io import atomic_write_json

        atomic_write_json(
            args.json,
            {
                "task": args.task,
                "lengths": lengths,
                "cpu": cpu,
                "real_time_factor": rtf,
                "per_call_ms": costs,
            },
        )
    env.close()


if __name__ == "__main__":
    main()
