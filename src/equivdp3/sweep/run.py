"""``equivdp3 sweep``: plan the grid under ``out``, skip what is done, launch the rest.

``out`` receives ``runs/`` (the run-directory layout of docs/architecture.md, which
``equivdp3 report --runs OUT`` reads) and ``sweep/`` (the grid as run, job markers,
launcher logs). Starting the same sweep again is always safe: finished jobs are skipped,
interrupted ones resume.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from equivdp3.io import atomic_write_json
from equivdp3.sweep.grid import Grid
from equivdp3.sweep.jobs import Chain, TrainJob
from equivdp3.sweep.launchers.base import Launcher
from equivdp3.sweep.plan import check_datasets, plan
from equivdp3.sweep.status import SweepStatus, sweep_status


@dataclass
class SweepResult:
    chains: list[Chain]
    outcomes: list[dict[str, Any]]
    status: SweepStatus


def state_dir_of(out: Path) -> Path:
    return Path(out).resolve() / "sweep"


def run_sweep(
    grid: Grid,
    launcher: Launcher,
    out: Path,
    data_root: Path | None = None,
    dry_run: bool = False,
) -> SweepResult:
    out = Path(out).resolve()
    data_root = Path.cwd() if data_root is None else Path(data_root)
    num_cpus = getattr(launcher, "cpus_per_task", 1)
    num_gpus = getattr(launcher, "gpus_per_task", 0)
    chains = plan(grid, out, data_root, num_cpus=num_cpus, num_gpus=num_gpus)
    state = state_dir_of(out)
    if dry_run:
        return SweepResult(chains, [], sweep_status(chains, state))
    status = sweep_status(chains, state)
    training = {
        j.task
        for c in chains
        for j in c.jobs
        if isinstance(j, TrainJob) and status.states[j.key] != "done"
    }
    check_datasets(grid, data_root, training)
    atomic_write_json(state / "grid.json", grid.to_json())
    todo = [c for c in chains if any(status.states[j.key] != "done" for j in c.jobs)]
    outcomes = launcher.run(todo, str(state))
    return SweepResult(chains, outcomes, sweep_status(chains, state))
