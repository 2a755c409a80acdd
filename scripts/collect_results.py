"""Copy a sweep's logs (never its weights) into a results folder and build its report.

    .venv/bin/python scripts/collect_results.py SWEEP_OUT docs/results/NAME [--grid GRID]

Copies, from ``SWEEP_OUT/runs``, each run's configs, split, training log, loss curve and
evaluation logs (``episodes.jsonl``, ``eval_info.json``, ``log_spec.json``), an unfinished
evaluation as it stands; leaves out checkpoints, weights and locks. The
grid file, where given, is copied beside ``runs/``. The sweep's logs name its folder by its
absolute path; those paths become relative to it (``runs/...``, and ``data/...`` where the
data root was that folder), and any other absolute path left in a log is refused (a data
root elsewhere: pass ``--data-root`` inside the sweep folder). Then writes ``report/`` as
``equivdp3 report --runs DEST/runs --out DEST/report`` does, which
tests/analysis/test_committed_reports.py rebuilds.
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

KEPT = (
    "config.json",
    "split.json",
    "train_log.jsonl",
    "loss_curve.png",
    "sensitivity.json",
    "episodes.jsonl",
    "eval_info.json",
    "log_spec.json",
)


def collect(sweep_out: Path, dest: Path, grid: Path | None = None) -> list[Path]:
    source = sweep_out.resolve() / "runs"
    if not source.is_dir():
        raise SystemExit(f"{source} does not exist: SWEEP_OUT is the sweep's --out folder")
    copied = []
    for path in sorted(source.rglob("*")):
        rel = path.relative_to(source)
        if not path.is_file() or path.name not in KEPT or "checkpoints" in rel.parts:
            continue
        target = dest / "runs" / rel
        target.parent.mkdir(parents=True, exist_ok=True)
        if path.suffix in (".json", ".jsonl"):
            text = path.read_text().replace(f"{sweep_out.resolve()}/", "")
            for line in text.splitlines() if path.suffix == ".jsonl" else [text]:
                if line.strip() and (found := _absolute_path(json.loads(line))):
                    raise SystemExit(f"{path} names {found}: committed logs are relative")
            target.write_text(text)
        else:
            shutil.copyfile(path, target)
        copied.append(target)
    if grid is not None:
        shutil.copyfile(grid, dest / grid.name)
    return copied


def _absolute_path(value) -> str | None:
    """The first string in a JSON value that is an absolute path, if any."""
    if isinstance(value, str):
        return value if value.startswith("/") and len(value) > 1 else None
    items = value.values() if isinstance(value, dict) else value if isinstance(value, list) else []
    return next((p for v in items if (p := _absolute_path(v))), None)


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("sweep_out", type=Path)
    parser.add_argument("dest", type=Path)
    parser.add_argument("--grid", type=Path, default=None)
    args = parser.parse_args(argv)
    copied = collect(args.sweep_out, args.dest, args.grid)
    from equivdp3.analysis.report import build_report

    report = build_report(args.dest / "runs", args.dest / "report")
    print(f"{len(copied)} files into {args.dest / 'runs'}; {report}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
