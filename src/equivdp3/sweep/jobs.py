"""The two kinds of sweep job: train one run directory, evaluate one (policy, condition).

Jobs are small picklable dataclasses (they travel to process pools, Ray workers and SLURM
array tasks). Each knows how to tell from the files on disk whether it is finished, so a
sweep started twice skips finished work, and each resumes when interrupted: training with
the trainer's own resume, evaluation with the resumable episode log.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Protocol


class Job(Protocol):
    key: str

    def is_done(self) -> bool: ...

    def run(self, progress: bool = False) -> None: ...


def run_dir_of(out: Path, task: str, encoder: str, n_demo: int, seed: int) -> Path:
    """The run-directory layout of docs/architecture.md under a sweep's ``out``."""
    return out / "runs" / task / encoder / f"n{n_demo}" / f"seed{seed}"


def expert_dir_of(out: Path, task: str) -> Path:
    return out / "runs" / task / "expert"


@dataclass(frozen=True)
class TrainJob:
    """Train one cell into ``run_dir`` (resuming a partial run)."""

    run_dir: str
    task: str
    encoder: str
    n_demo: int
    seed: int
    dataset: str
    preset: str
    device: str = "cpu"
    overrides: dict[str, Any] = field(default_factory=dict, hash=False)

    @property
    def key(self) -> str:
        return f"train/{self.task}/{self.encoder}/n{self.n_demo}/seed{self.seed}"

    def is_done(self) -> bool:
        from equivdp3.sweep.train_bridge import train_is_done

        return train_is_done(Path(self.run_dir))

    def run(self, progress: bool = False) -> None:
        from equivdp3.sweep.train_bridge import run_train

        run_train(self, progress=progress)


@dataclass(frozen=True)
class EvalJob:
    """Evaluate ``policy`` (a run directory, or ``expert``) on one condition into ``out``."""

    policy: str
    task: str
    condition: str
    episodes: int
    seed: int
    out: str
    runner: str = "sync"
    workers: int = 1
    device: str = "cpu"
    max_steps: int | None = None
    label: str = ""
    probe: str = "none"
    variant: str = ""  # what sets it apart from the cell's plain evaluation: step_<k>, probe-<p>

    @property
    def key(self) -> str:
        variant = f"{self.variant}/" if self.variant else ""
        return f"eval/{self.label or self.task}/{variant}{self.condition}"

    def config(self, progress: bool = False):
        from equivdp3.eval.config import EvalConfig

        return EvalConfig(
            policy=self.policy,
            task=self.task,
            condition=self.condition,
            episodes=self.episodes,
            seed=self.seed,
            out=self.out,
            runner=self.runner,
            workers=self.workers,
            device=self.device,
            max_steps=self.max_steps,
            progress=progress,
            probe=self.probe,
        )

    def is_done(self) -> bool:
        from equivdp3.eval.evaluate import is_complete

        return is_complete(self.config())

    def run(self, progress: bool = False) -> None:
        from equivdp3.eval.evaluate import evaluate

        evaluate(self.config(progress))


@dataclass(frozen=True)
class GenerateJob:
    """Make a task's dataset as ``equivdp3 generate`` does (``mimicgen.generate.run_command``:
    a named recipe, recording its expert sources first when the source store is short),
    resuming a partial store; finished once the store holds ``n`` episodes."""

    task: str
    dataset: str
    sources: str
    n: int
    options: dict[str, Any] = field(default_factory=dict, hash=False)

    @property
    def key(self) -> str:
        return f"generate/{self.task}"

    def is_done(self) -> bool:
        if not Path(self.dataset).exists():
            return False
        from equivdp3.data.store import ReplayDataset

        return ReplayDataset.open(self.dataset).n_episodes >= self.n

    def run(self, progress: bool = False) -> None:
        from equivdp3.mimicgen.generate import run_command
        from equivdp3.sweep.exceptions import JobFailed

        options = dict(self.options)
        recipe = options.pop("recipe", None)
        report = run_command(
            sources=Path(self.sources),
            out=Path(self.dataset),
            task=None if recipe else self.task,
            n=self.n,
            recipe=recipe,
            resume=Path(self.dataset).exists(),
            progress=progress,
            **options,
        )
        if not report.complete:
            raise JobFailed(f"generation of {self.dataset} stopped short: {report.summary()}")


@dataclass(frozen=True)
class Chain:
    """Jobs that run in order on one worker: a cell's training, then its evaluations.

    ``num_cpus`` / ``num_gpus`` are what a launcher reserves for the chain."""

    key: str
    jobs: tuple[Any, ...]
    num_cpus: float = 1.0
    num_gpus: float = 0.0
