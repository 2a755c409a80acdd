"""Generation throughput and success rate: episodes per minute of ``equivdp3 generate``.

    .venv/bin/python benchmarks/mimicgen.py --task pick_place --n 20 --workers 2 \
        [--sources sources.zarr] [--seed 0] [--json out.json]

Without ``--sources`` the recipe's number of expert sources is recorded first (not timed).
Generation runs into a temporary store (deleted afterwards); the numbers are wall-clock
episodes per minute (what the machine gave, neighbours included), the generation success
rate, and the 1-minute load average before and after (a shared machine's load changes the
wall clock, so report it with the number).
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
from pathlib import Path


def main() -> None:
    from equivdp3.mimicgen.config import GenerateConfig
    from equivdp3.mimicgen.generate import generate
    from equivdp3.mimicgen.recipes import get_recipe
    from equivdp3.mimicgen.sources import make_sources
    from equivdp3.spec import TASKS

    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--task", default="pick_place", choices=TASKS)
    parser.add_argument("--n", type=int, default=20)
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--sources", type=Path, default=None)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        sources = args.sources
        if sources is None:
            sources = Path(tmp) / "sources.zarr"
            make_sources(args.task, sources, get_recipe(args.task).n_sources)
        load_before = os.getloadavg()[0]
        config = GenerateConfig(
            args.task, sources, Path(tmp) / "out.zarr", n=args.n, seed=args.seed,
            workers=args.workers, progress=False,
        )  # fmt: skip
        report = generate(config)
        load_after = os.getloadavg()[0]
    result = {
        "task": args.task,
        "workers": args.workers,
        "episodes": report.new_episodes,
        "attempts": report.new_attempts,
        "success_rate": report.success_rate,
        "failures": report.failures,
        "seconds": round(report.seconds, 1),
        "episodes_per_minute": round(report.episodes_per_minute, 2),
        "load_1min": [round(load_before, 2), round(load_after, 2)],
        "cpus": os.cpu_count(),
    }
    print(json.dumps(result, indent=2))
    if args.json is not None:
        from equivdp3.io import atomic_write_json
        from equivdp3.stamp import benchmark_record

        atomic_write_json(args.json, benchmark_record(result, workers=args.workers))


if __name__ == "__main__":
    main()
