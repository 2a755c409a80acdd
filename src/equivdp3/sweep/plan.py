"""Expand a grid into chains of jobs: one chain per training cell (train, then one eval per
condition, per learning-curve snapshot and per perception probe) and, with ``experts:
true``, one eval-only chain per task for the scripted expert.

All evaluations of a grid share ``eval_seed``, so every encoder, budget and seed meets the
same episode seeds, and ID / OOD / camera share both the checkpoint (the final one) and
the scenes wherever the condition allows.
"""

from __future__ import annotations

from pathlib import Path

from equivdp3.layout import eval_dir, snapshot_dir
from equivdp3.spec import CLOUDLESS_ENCODERS
from equivdp3.sweep.exceptions import DatasetMissing, GridError
from equivdp3.sweep.grid import Grid
from equivdp3.sweep.jobs import (
    Chain,
    EvalJob,
    GenerateJob,
    TrainJob,
    expert_dir_of,
    run_dir_of,
)


def plan(
    grid: Grid,
    out: Path,
    data_root: Path,
    num_cpus: float = 1.0,
    num_gpus: float = 0.0,
) -> list[Chain]:
    out = Path(out).resolve()
    chains: list[Chain] = []
    for task, data in grid.tasks.items():
        dataset = str(data.dataset_path(Path(data_root)))
        for encoder in grid.encoders:
            for n_demo in grid.budgets:
                for seed in grid.seeds_for(n_demo):
                    run_dir = run_dir_of(out, task, encoder, n_demo, seed)
                    train = TrainJob(
                        run_dir=str(run_dir),
                        task=task,
                        encoder=encoder,
                        n_demo=n_demo,
                        seed=seed,
                        dataset=dataset,
                        preset=grid.preset,
                        device=grid.device,
                        overrides=_train_overrides(grid),
                    )
                    label = f"{task}/{encoder}/n{n_demo}/seed{seed}"
                    evals = _eval_jobs(grid, str(run_dir), task, run_dir, label)
                    for step in grid.curve_steps:
                        snap = snapshot_dir(run_dir, step)
                        evals += _eval_jobs(
                            grid, str(snap), task, snap, label, grid.curve_conditions, snap.name
                        )
                    for probe in grid.probes if encoder not in CLOUDLESS_ENCODERS else ():
                        evals += _eval_jobs(
                            grid,
                            str(run_dir),
                            task,
                            run_dir,
                            label,
                            grid.probe_conditions,
                            f"probe-{probe}",
                            probe,
                        )
                    chains.append(Chain(label, (train, *evals), num_cpus, num_gpus))
        if grid.experts:
            label = f"{task}/expert"
            evals = _eval_jobs(grid, "expert", task, expert_dir_of(out, task), label)
            chains.append(Chain(f"{task}/expert", evals, num_cpus, 0.0))
    return chains


def _train_overrides(grid: Grid) -> dict:
    overrides = dict(grid.train)
    if grid.curve_steps:
        overrides["snapshot_steps"] = list(grid.curve_steps)
    return overrides


def _eval_jobs(
    grid: Grid,
    policy: str,
    task: str,
    run_dir: Path,
    label: str,
    conditions: list[str] | None = None,
    variant: str = "",
    probe: str = "none",
) -> tuple:
    """One evaluation of ``policy`` per condition (default: the grid's), into
    ``layout.eval_dir(run_dir, condition, probe)``."""
    return tuple(
        EvalJob(
            policy=policy,
            task=task,
            condition=c,
            episodes=grid.episodes,
            seed=grid.eval_seed,
            out=str(eval_dir(run_dir, c, probe)),
            runner=grid.runner,
            workers=grid.eval_workers,
            device=grid.device,
            max_steps=grid.eval_max_steps,
            label=label,
            probe=probe,
            variant=variant,
        )
        for c in (grid.conditions if conditions is None else conditions)
    )


def plan_generation(grid: Grid, data_root: Path, num_cpus: float = 1.0) -> list[Chain]:
    """One chain per task whose grid entry carries a ``generate`` recipe; it is done as soon
    as the store holds the recipe's ``n`` episodes, so a present dataset costs nothing."""
    chains = []
    for task, data in grid.tasks.items():
        if not data.generate:
            continue
        recipe = data.generate.get("recipe")
        if recipe is not None:
            from equivdp3.mimicgen.recipes import get_recipe

            if get_recipe(recipe).task != task:
                raise GridError(
                    f"tasks.{task}.generate names recipe {recipe!r}, which makes "
                    f"{get_recipe(recipe).task!r} data; use the {task!r} recipe"
                )
        options = {k: v for k, v in data.generate.items() if k not in ("sources", "n")}
        job = GenerateJob(
            task=task,
            dataset=str(data.dataset_path(Path(data_root))),
            sources=str(data.sources_path(Path(data_root))),
            n=data.episodes_to_generate(),
            options=options,
        )
        chains.append(Chain(f"generate/{task}", (job,), num_cpus, 0.0))
    return chains


def missing_datasets(grid: Grid, data_root: Path) -> dict[str, Path]:
    """Tasks whose dataset is absent (training needs it; expert evaluation does not)."""
    return {
        task: p
        for task, d in grid.tasks.items()
        if not (p := d.dataset_path(Path(data_root))).exists()
    }


def check_datasets(grid: Grid, data_root: Path, tasks: set[str]) -> None:
    """Raise DatasetMissing for the ``tasks`` (those with training still to do) whose
    dataset is absent and has no generate recipe."""
    missing = {
        t: p
        for t, p in missing_datasets(grid, data_root).items()
        if t in tasks and not grid.tasks[t].generate
    }
    if missing:
        lines = "; ".join(f"{t}: {p}" for t, p in missing.items())
        raise DatasetMissing(
            f"grid {grid.name!r} needs datasets that do not exist ({lines}). Make them with "
            "`equivdp3 generate` (see README 'Evaluation and sweeps'), point the grid's "
            "tasks.<task>.dataset at them, or add a tasks.<task>.generate recipe."
        )
