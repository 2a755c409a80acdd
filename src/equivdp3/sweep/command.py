"""What ``equivdp3 sweep`` does with its options: build the launcher, then plan, report
status, or run. Returns the process exit code (0 all done or submitted, 1 failures)."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from pathlib import Path
from typing import Any

from equivdp3.sweep.grid import load_grid
from equivdp3.sweep.launchers import make_launcher
from equivdp3.sweep.launchers.base import Launcher
from equivdp3.sweep.plan import missing_datasets
from equivdp3.sweep.run import plan_all, run_sweep, state_dir_of
from equivdp3.sweep.status import sweep_status


def build_launcher(name: str, out: Path, o: dict[str, Any]) -> Launcher:
    if name == "local":
        return make_launcher("local", jobs=o.get("jobs", 1))
    if name == "ray":
        return make_launcher(
            "ray",
            address=o.get("address"),
            cpus_per_task=o.get("cpus", 1.0),
            gpus_per_task=o.get("gpus", 0.0),
        )
    if name == "slurm":
        return make_launcher(
            "slurm",
            folder=state_dir_of(out) / "slurm",
            partition=o.get("partition"),
            time_min=o.get("time_min", 1440),
            gpus_per_node=int(o.get("gpus", 0)),
            cpus_per_task=max(1, int(o.get("cpus", 1))),
            array_parallelism=o.get("array_parallelism", 64),
            cluster=o.get("slurm_cluster", "slurm"),
            wait=True if o.get("wait") else None,
        )
    return make_launcher(name)  # raises LauncherError naming the known launchers


def sweep_main(
    grid: str,
    out: str,
    launcher: str,
    dry_run: bool = False,
    status: bool = False,
    data_root: str | None = None,
    options: dict[str, Any] | None = None,
    echo: Callable[[str], None] = print,
    device: str | None = None,
) -> int:
    g = load_grid(grid)
    if device is not None:
        g = dataclasses.replace(g, device=device)
    out_p = Path(out).resolve()
    root = Path(data_root) if data_root else Path.cwd()
    lau = build_launcher(launcher, out_p, options or {})
    if status:
        chains = plan_all(g, lau, out_p, root)
        st = sweep_status(chains, state_dir_of(out_p))
        echo(f"grid {g.name!r} under {out_p}")
        echo(st.format())
        return 0
    if dry_run:
        result = run_sweep(g, lau, out_p, root, dry_run=True)
        echo(f"grid {g.name!r}: {len(result.chains)} chains on {lau.describe()}")
        for chain in result.chains:
            echo(f"chain {chain.key}")
            for job in chain.jobs:
                echo(f"  [{result.status.states[job.key]:>7}] {job.key}")
        for task, p in missing_datasets(g, root).items():
            how = (
                "generate recipe given"
                if g.tasks[task].generate
                else "missing: run `equivdp3 generate`"
            )
            echo(f"dataset {task}: {p} ({how})")
        if launcher == "slurm":
            todo = sum(
                any(result.status.states[j.key] != "done" for j in c.jobs) for c in result.chains
            )
            echo(lau.sbatch_preview(max(todo, 1)))
        echo(result.status.format())
        return 0
    echo(f"grid {g.name!r} on {lau.describe()}")
    result = run_sweep(g, lau, out_p, root)
    for o in result.outcomes:
        if o.get("slurm_job"):
            echo(f"submitted {o['chain']}: slurm job {o['slurm_job']}")
        elif not o["ok"]:
            echo(f"FAILED {o['chain']}: {o['error']}")
    echo(result.status.format())
    return 1 if any(o.get("ok") is False for o in result.outcomes) else 0
