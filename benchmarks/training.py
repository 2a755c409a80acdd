"""Planner training throughput: samples/s of a whole training step (the loss, its backward
pass and the AdamW update) per encoder, with the autograd graph on the max-pool winners
only (the default, ``winners_backward``) against the graph on every point, and the winners
path under bf16 autocast (``TrainConfig.precision``), interleaved in one run so the ratios
hold on a shared machine.

    .venv/bin/python benchmarks/training.py
    .venv/bin/python benchmarks/training.py --encoders equivdp3 pointnet --repeats 5 \\
        --json docs/results/benchmarks/training.json
    .venv/bin/python benchmarks/training.py --threads 1 2   # both counts in one run

The clouds are structured synthetic scenes (``planner.train_throughput``). Speed
is measured here, never asserted in tests; ``tests/encoders`` and ``tests/train`` check that
both paths give the same values, gradients and learning.
"""

from __future__ import annotations

import argparse
import inspect
import statistics

import torch

from equivdp3 import encoders, machine
from planner import make_planner, train_throughput  # benchmarks/planner.py


def has_winners_path(encoder: str) -> bool:
    init = inspect.signature(encoders.encoder_class(encoder).__init__)
    return "winners_backward" in init.parameters


def run(args) -> dict[str, dict[str, dict[str, float]]]:
    """{threads: {encoder: {path_samples_per_s: rate}}}, every (encoder, path, threads)
    timed in turn within each repeat, so the ratios hold on a shared machine."""
    device = torch.device("cpu")
    results: dict[str, dict[str, dict[str, float]]] = {str(t): {} for t in args.threads}
    for name in args.encoders:
        paths = {"winners": make_planner(args.preset, name, device, 1024, "gemm")}
        if has_winners_path(name):
            plain = make_planner(args.preset, name, device, 1024, "gemm", winners_backward=False)
            paths["plain"] = plain
        runs = [(path, planner, "fp32") for path, planner in paths.items()]
        if args.bf16:
            runs.append(("winners_bf16", paths["winners"], "bf16"))
        rates = {(t, path): [] for t in args.threads for path, _, _ in runs}
        for _ in range(args.repeats):
            for threads in args.threads:
                torch.set_num_threads(threads)
                for path, planner, precision in runs:
                    rate = train_throughput(planner, args.batch, args.steps, device, precision)
                    rates[threads, path].append(rate)
        for (threads, path), v in rates.items():
            rows = results[str(threads)].setdefault(name, {})
            rows[f"{path}_samples_per_s"] = statistics.median(v)
    return results


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--encoders", nargs="+", default=["equivdp3", "pointnet", "blind"])
    ap.add_argument("--preset", default="cpu")
    ap.add_argument("--batch", type=int, default=16, help="the cpu recipe's batch size")
    ap.add_argument("--steps", type=int, default=3, help="timed steps per repeat")
    ap.add_argument("--repeats", type=int, default=3, help="interleaved repeats per path")
    ap.add_argument(
        "--threads",
        type=int,
        nargs="+",
        default=[1],
        help="torch thread counts, each timed in the same run (the first is the baseline's)",
    )
    ap.add_argument(
        "--bf16",
        action=argparse.BooleanOptionalAction,
        default=machine.has_bf16_units(),
        help="also time bf16 autocast (default: where the CPU has bf16 units)",
    )
    ap.add_argument("--json", help="write the stamped results here")
    args = ap.parse_args()
    results = run(args)
    print(
        f"{machine.describe()}; torch {torch.__version__}, {args.preset} preset, "
        f"batch {args.batch}, median of {args.repeats} x {args.steps} steps"
    )
    base_threads = str(args.threads[0])
    print(
        "| Encoder | threads | samples/s, graph on winners | on every point | ratio | "
        f"winners / every point at {base_threads} thread(s) | winners, bf16 autocast |"
    )
    print("|---|---|---|---|---|---|---|")
    for threads, by_encoder in results.items():
        for name, r in by_encoder.items():
            fast, plain = r["winners_samples_per_s"], r.get("plain_samples_per_s")
            base = results[base_threads][name].get("plain_samples_per_s")
            bf16 = r.get("winners_bf16_samples_per_s")
            cells = [threads, f"{fast:.1f}", f"{plain:.1f}" if plain else "- (no max-pool)"]
            cells.append(f"{fast / plain:.2f}x" if plain else "-")
            cells.append(f"{fast / base:.2f}x" if base else "-")
            cells.append(f"{bf16:.1f}" if bf16 else "-")
            print(f"| {name} | " + " | ".join(cells) + " |")
    if args.json:
        from equivdp3.io import atomic_write_json
        from equivdp3.stamp import benchmark_record

        record = {"preset": args.preset, "batch": args.batch, "rates_by_threads": results}
        atomic_write_json(args.json, benchmark_record(record, threads=args.threads))


if __name__ == "__main__":
    main()
