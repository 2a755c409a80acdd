"""Forward latency of every encoder on this machine: median and p95 over repeated calls.

    .venv/bin/python benchmarks/encoders.py [--points 1024] [--batches 1 2 64] [--repeats 30]
        [--train-batch 32] [--train-repeats 3] [--threads 1] [--clock wall|cpu] [--json out.json]

Float32, inference mode, structured clouds, weights from seed 0. Ratios are to PointNet at
the same batch size, measured in the same run (the machine is shared, so absolute numbers
drift between runs; the ratios drift less). B = 2 is the planner's T_obs = 2 clouds. Two
more rows time EquivDP3's evaluation in float32 throughout and in float64 on every point,
beside its default (float64 on the max-pool's contenders).
A second table times one training step (forward + backward of sum(z^2), train mode) at
``--train-batch`` clouds: the planner's batch 16 x T_obs 2 = 32 (``--train-batch 0`` skips it).
"""

from __future__ import annotations

import argparse
import statistics
import time

import torch

from equivdp3.encoders import available
from equivdp3.encoders.invariance import seeded_encoder
from equivdp3.encoders.synthetic import structured_clouds


def time_forward(
    encoder, points: torch.Tensor, repeats: int, warmup: int = 3, clock=time.perf_counter
) -> list[float]:
    """Seconds of each of ``repeats`` forward passes, after ``warmup`` untimed. ``clock``:
    time.perf_counter (wall) or time.process_time (CPU seconds summed over this process's
    threads: the work done, which stays readable when other jobs share the cores)."""
    times = []
    with torch.inference_mode():
        for _ in range(warmup):
            encoder(points)
        for _ in range(repeats):
            start = clock()
            encoder(points)
            times.append(clock() - start)
    return times


def time_train_step(
    encoder, points: torch.Tensor, repeats: int, warmup: int = 1, clock=time.perf_counter
) -> list[float]:
    """Seconds of each of ``repeats`` forward + backward passes (loss sum(z^2)), train mode."""
    encoder.train()
    times = []
    for i in range(warmup + repeats):
        encoder.zero_grad(set_to_none=True)
        start = clock()
        encoder(points).pow(2).sum().backward()
        if i >= warmup:
            times.append(clock() - start)
    encoder.eval()
    return times


# EquivDP3's evaluation arithmetic, beside its default (float64 on the max-pool's contenders):
# (row label, encoder config, dtype of the weights and the clouds)
EQUIVDP3_ARITHMETIC = (
    ("equivdp3 [float32 throughout]", {"eval_precision": "module"}, torch.float32),
    ("equivdp3 [float64 on every point]", {"eval_precision": "module"}, torch.float64),
)


def p95(xs: list[float]) -> float:
    xs = sorted(xs)
    return xs[min(len(xs) - 1, round(0.95 * (len(xs) - 1)))]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--points", type=int, default=1024)
    parser.add_argument("--batches", type=int, nargs="+", default=[1, 2, 64])
    parser.add_argument("--repeats", type=int, default=30, help="calls at B <= 8")
    parser.add_argument("--repeats-large", type=int, default=5, help="calls at B > 8")
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--clock", choices=["wall", "cpu"], default="wall")
    parser.add_argument("--encoders", nargs="+", default=None, help="default: all but blind")
    parser.add_argument("--train-batch", type=int, default=32, help="0: no train-step table")
    parser.add_argument("--train-repeats", type=int, default=3)
    parser.add_argument(
        "--train-encoders", nargs="+", default=["equivdp3"], help="timed against pointnet"
    )
    parser.add_argument("--json", default=None, help="also write the numbers here (atomic)")
    args = parser.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    clock = time.perf_counter if args.clock == "wall" else time.process_time

    wanted = args.encoders or [n for n in available() if n != "blind"]
    names = ["pointnet"] + [n for n in wanted if n != "pointnet"]  # the ratios' reference
    n_clouds = max(*args.batches, args.train_batch)
    clouds = structured_clouds(n_clouds, args.points, torch.Generator().manual_seed(0))
    clouds = clouds.float()
    stats: dict[tuple[str, int], tuple[float, float]] = {}
    params = {}
    rows = [(name, name, {}, torch.float32) for name in names]
    if "equivdp3" in names:
        rows += [(label, "equivdp3", cfg, dtype) for label, cfg, dtype in EQUIVDP3_ARITHMETIC]
    # one untimed pass at the largest batch first: until the allocator has grown once, the
    # first row's small batches page-faulted (PointNet B = 2 measured at 6-8 ms, not 3)
    time_forward(seeded_encoder(names[0], 0).eval(), clouds[: max(args.batches)], 1)
    for label, name, cfg, dtype in rows:
        encoder = seeded_encoder(name, 0, **cfg).to(dtype).eval()
        params[label] = encoder.num_parameters()
        for b in args.batches:
            reps = args.repeats if b <= 8 else args.repeats_large
            ts = time_forward(encoder, clouds[:b].to(dtype), reps, clock=clock)
            stats[label, b] = (statistics.median(ts) * 1e3, p95(ts) * 1e3)

    print(
        f"torch {torch.__version__}, {torch.get_num_threads()} threads, N = {args.points}, "
        f"float32, inference mode; {args.clock} time in ms (median / p95)"
    )
    head = "| Encoder | Parameters |"
    rule = "|---|---|"
    for b in args.batches:
        head += f" B={b} median | B={b} p95 | B={b} / PointNet |"
        rule += "---|---|---|"
    print(head)
    print(rule)
    for label, *_ in rows:
        row = f"| {label} | {params[label]:,} |"
        for b in args.batches:
            med, hi = stats[label, b]
            row += f" {med:.2f} | {hi:.2f} | {med / stats['pointnet', b][0]:.2f}x |"
        print(row)

    train = {}
    if args.train_batch:
        b = args.train_batch
        train_names = ["pointnet"] + [n for n in args.train_encoders if n != "pointnet"]
        for name in train_names:
            encoder = seeded_encoder(name, 0)
            ts = time_train_step(encoder, clouds[:b], args.train_repeats, clock=clock)
            train[name] = (statistics.median(ts) * 1e3, max(ts) * 1e3)
        print()
        print(
            f"Train step (forward + backward), B = {b}, N = {args.points}, "
            f"{args.train_repeats} steps after 1 warm-up; {args.clock} time in ms"
        )
        print("| Encoder | median | max | / PointNet |")
        print("|---|---|---|---|")
        for name in train_names:
            med, hi = train[name]
            print(f"| {name} | {med:.0f} | {hi:.0f} | {med / train['pointnet'][0]:.2f}x |")
    if args.json:
        from equivdp3.io import atomic_write_json
        from equivdp3.stamp import benchmark_record

        results = {
            "points": args.points,
            "clock": args.clock,
            "parameters": params,
            "forward_ms": {
                f"{n}/B{b}": {"median": m, "p95": p} for (n, b), (m, p) in stats.items()
            },
            "train_step_ms": {n: {"median": m, "max": x} for n, (m, x) in train.items()},
        }
        threads = torch.get_num_threads()
        atomic_write_json(args.json, benchmark_record(results, threads=threads))


if __name__ == "__main__":
    main()
