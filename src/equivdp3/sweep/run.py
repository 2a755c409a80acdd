"""``equivdp3 sweep``: plan the grid under ``out``, skip what is done, launch the rest.

``out`` receives ``runs/`` (the run-directory layout of docs/architecture.md, which
``equivdp3 report --runs OUT`` reads) and ``sweep/`` (the grid as run, job markers,
launcher logs). Two stages: datasets first (only tasks whose grid entry has a ``generate``
recipe and whose store is short of it; the launcher waits for them), then one chain per cell.
Starting the same sweep again is always safe: finished jobs are skipped, interrupted ones
resume.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from equivdp3.io import atomic_write_json, exclusive_lock
from equivdp3.sweep.exceptions import SweepLocked
from equivdp3.sweep.grid import Grid
from equivdp3.sweep.jobs import Chain, TrainJob
from equivdp3.sweep.launchers.base import Launcher
from equivdp3.sweep.plan import check_datasets, missing_datasets, plan, plan_generation
from equivdp3.sweep.status import SweepStatus, sweep_status


@dataclass
class SweepResult:
    chains: list[Chain]
    outcomes: list[dict[str, Any]]
    status: SweepStatus


def state_dir_of(out: Path) -> Path:
    return Path(out).resolve() / "sweep"


def plan_all(grid: Grid, launcher: Launcher, out: Path, data_root: Path) -> list[Chain]:
    cpus, gpus = launcher.cpus_per_task, launcher.gpus_per_task
    return plan_generation(grid, data_root, cpus) + plan(grid, out, data_root, cpus, gpus)


def _pending(chains: list[Chain], status: SweepStatus) -> list[Chain]:
    return [c for c in chains if any(status.states[j.key] != "done" for j in c.jobs)]


def run_sweep(
    grid: Grid,
    launcher: Launcher,
    out: Path,
    data_root: Path | None = None,
    dry_run: bool = False,
) -> SweepResult:
    out = Path(out).resolve()
    data_root = Path.cwd() if data_root is None else Path(data_root)
    chains = plan_all(grid, launcher, out, data_root)
    state = state_dir_of(out)
    status = sweep_status(chains, state)
    if dry_run:
        return SweepResult(chains, [], status)

    def busy() -> SweepLocked:
        return SweepLocked(
            f"another sweep is running on {out} right now (lock {state / '.lock'}); wait for "
            "it, or stop it and run this one again (it skips what is done)"
        )

    with exclusive_lock(state / ".lock", busy):
        return _run(grid, launcher, out, data_root, chains, state, status)


def _run(grid, launcher, out, data_root, chains, state, status) -> SweepResult:
    training = {
        j.task
        for c in chains
        for j in c.jobs
        if isinstance(j, TrainJob) and status.states[j.key] != "done"
    }
    check_datasets(grid, data_root, training)
    atomic_write_json(state / "grid.json", grid.to_json())
    generation = [c for c in chains if c.key.startswith("generate/")]
    outcomes = launcher.run(_pending(generation, status), str(state), wait=True)
    absent = set(missing_datasets(grid, data_root))
    cells = []
    for chain in _pending([c for c in chains if c not in generation], status):
        tasks = {j.task for j in chain.jobs if isinstance(j, TrainJob)}
        if tasks & absent:
            outcomes.append(
                {
                    "chain": chain.key,
                    "ok": False,
                    "jobs": {},
                    "error": f"dataset for {sorted(tasks)} was not generated; see generate/ jobs",
                }
            )
        else:
            cells.append(chain)
    outcomes += launcher.run(cells, str(state))
    return SweepResult(chains, outcomes, sweep_status(chains, state))
