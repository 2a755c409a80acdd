"""Simulation speed on one core: real-time factor of Task 2 expert rollouts, and the median
cost of one physics step, one IK solve and one cloud capture.

    .venv/bin/python benchmarks/sim.py [--episodes 2] [--seed 0] [--steps 500] [--json out.json]

Real-time factor = simulated seconds (steps x 0.02 s) / seconds taken, three ways:

- ``planner-rate clouds``: the expert drives the env, clouds are captured on the steps that
  feed a T_obs = 2, T_act = 8 planner (2 of every 8 steps, as the sync runner does for the
  paper's planner): physics + IK + clouds as in an evaluation, without the network;
- ``no clouds``: physics + IK only;
- ``run_episode (expert)``: the sync runner with the expert's own n_obs/n_action steps (the
  cost of data generation, where every step's cloud is recorded when the expert replans
  every step).

Everything runs in one thread (BLAS/OpenMP set to one thread before numpy loads). Each number
comes twice: by this thread's CPU time (what one dedicated core takes; stable on a busy
machine) and by the wall clock (which on a shared machine also counts the neighbours).
``--pin`` also pins the process to one CPU.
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


class Clock:
    """Wall time and this thread's CPU time: on a shared machine the wall clock also counts
    the time the scheduler gave the neighbours, the CPU clock only this thread's own work
    (what one dedicated core would take)."""

    def __enter__(self) -> Clock:
        self.wall0, self.cpu0 = time.perf_counter(), time.thread_time()
        return self

    def __exit__(self, *exc) -> None:
        self.wall = time.perf_counter() - self.wall0
        self.cpu = time.thread_time() - self.cpu0


def expert_rollout(env, expert, seed: int, steps: int, cloud_schedule) -> tuple[Clock, int]:
    """(clock, steps done) of one expert episode with clouds where ``cloud_schedule(j)``."""
    obs, _ = env.reset(seed=seed, capture_cloud=True)
    expert.reset()
    history = [obs]
    done, j = False, 0
    with Clock() as clock:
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
    return clock, j


def median_call_ms(fn, repeats: int, warmup: int = 5) -> tuple[float, float]:
    """Median (wall ms, CPU ms) per call."""
    for _ in range(warmup):
        fn()
    wall, cpu = [], []
    for _ in range(repeats):
        with Clock() as clock:
            fn()
        wall.append(clock.wall)
        cpu.append(clock.cpu)
    return 1e3 * statistics.median(wall), 1e3 * statistics.median(cpu)


def per_call_costs(env, expert, seed: int, into_episode: int, repeats: int) -> dict:
    """Median per-call cost at a state ``into_episode`` steps into an expert episode."""
    import mujoco

    from equivdp3.sim.camera import CameraConfig, EgocentricCamera

    _, done_steps = expert_rollout(env, expert, seed, into_episode, lambda j: False)
    if done_steps < into_episode:  # the episode ended early: stop half-way through it instead
        into_episode = done_steps // 2
        expert_rollout(env, expert, seed, into_episode, lambda j: False)
    m, d = env.model, env.data
    calls = {"state": {"step": into_episode, "contacts": int(d.ncon)}}
    calls["cloud capture (env.capture_cloud)"] = median_call_ms(env.capture_cloud, repeats)
    camera = EgocentricCamera(m, CameraConfig(**env.config.camera_options))
    hidden = camera.geoms_outside_view(d, d.xpos[m.body("pelvis").id], camera.world_R_gravity(d))
    calls["ray cast, as in capture (geoms outside the view hidden)"] = median_call_ms(
        lambda: camera.cast(d, hidden=hidden), repeats
    )
    calls["ray cast, every geom"] = median_call_ms(lambda: camera.cast(d), repeats)
    pelvis_T_left, pelvis_T_right = env.ik.forward(env.ik.q)
    calls["IK solve (pink, one QP)"] = median_call_ms(
        lambda: env.ik.solve(pelvis_T_left, pelvis_T_right), repeats
    )
    scratch = mujoco.MjData(m)  # bare substeps leave the legs unpowered: a walking robot would
    mujoco.mj_copyData(scratch, m, d)  # fall and end the episode the next timing steps
    calls["physics substep (mj_step, 5 ms)"] = median_call_ms(
        lambda: mujoco.mj_step(m, scratch), repeats
    )
    hold = env.hold_command()
    calls["control step (env.step, 4 substeps + IK, no cloud)"] = median_call_ms(
        lambda: env.step(hold, capture_cloud=False), min(repeats, 50)
    )
    return calls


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
    parser.add_argument("--grid", default=None, help="camera rays WxH (default: the env's)")
    args = parser.parse_args()
    cpu = pin_to_one_core() if args.pin else None
    options = {}
    if args.grid:
        width, height = (int(v) for v in args.grid.lower().split("x"))
        options["camera_options"] = {"width": width, "height": height}
    load_before = os.getloadavg()

    from equivdp3 import experts, sim
    from equivdp3.sim.runners import needs_cloud, run_episode

    env = sim.make(args.task, **options)
    expert = experts.make(args.task, env)
    steps = args.steps or env.max_steps
    schedules = {
        "planner-rate clouds (2 of 8 steps)": lambda j: needs_cloud(j, PLANNER_OBS, PLANNER_ACT),
        "no clouds": lambda j: False,
    }
    names = [*schedules, "run_episode (expert, its own cloud schedule)"]
    rtf = {name: {"wall": [], "cpu": []} for name in names}
    lengths = []
    for k in range(args.episodes):
        seed = args.seed + k
        for name, schedule in schedules.items():
            clock, n = expert_rollout(env, expert, seed, steps, schedule)
            rtf[name]["wall"].append(n * env.control_dt / clock.wall)
            rtf[name]["cpu"].append(n * env.control_dt / clock.cpu)
        with Clock() as clock:
            result = run_episode(env, expert, seed=seed, max_steps=steps)
        rtf[names[-1]]["wall"].append(result.length * env.control_dt / clock.wall)
        rtf[names[-1]]["cpu"].append(result.length * env.control_dt / clock.cpu)
        lengths.append(result.length)
    calls = per_call_costs(env, expert, args.seed, min(120, steps), args.repeats)
    load_after = os.getloadavg()

    where = f"pinned to CPU {cpu}" if cpu is not None else "one thread"
    grid = f"{env._camera.config.width}x{env._camera.config.height}" if env._camera else "?"
    print(
        f"task {args.task}, camera {grid} rays, {args.episodes} episodes, lengths {lengths}, {where}, "
        f"1-min load average {load_before[0]:.1f} -> {load_after[0]:.1f} on {os.cpu_count()} CPUs"
    )
    print("| rollout | real-time factor, CPU time | wall clock |\n|---|---|---|")
    for name, v in rtf.items():
        print(
            f"| {name} | {statistics.median(v['cpu']):.1f}x | {statistics.median(v['wall']):.1f}x |"
        )
    print("\n| call (median) | CPU ms | wall ms |\n|---|---|---|")
    for name, value in calls.items():
        if name != "state":
            print(f"| {name} | {value[1]:.3f} | {value[0]:.3f} |")
    print(
        f"(per-call state: step {calls['state']['step']} of seed {args.seed}, {calls['state']['contacts']} contacts)"
    )
    if args.json:
        from equivdp3.io import atomic_write_json
        from equivdp3.stamp import benchmark_record

        results = {
            "task": args.task,
            "camera_grid": grid,
            "lengths": lengths,
            "cpu": cpu,
            "load_average": [load_before[0], load_after[0]],
            "real_time_factor": rtf,
            "per_call_ms": {k: v for k, v in calls.items() if k != "state"},
            "per_call_state": calls["state"],
        }
        atomic_write_json(args.json, benchmark_record(results, threads=1))
    env.close()


if __name__ == "__main__":
    main()
