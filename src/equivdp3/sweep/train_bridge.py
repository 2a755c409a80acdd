"""How a sweep's TrainJob meets ``equivdp3.train``: build the config from the grid's preset
and overrides, train with ``resume=True`` (a fresh directory starts, an interrupted one
continues from its latest checkpoint, a finished one returns at once), and tell a finished
run from its latest checkpoint's ``finished`` flag plus the saved policy.

Grid ``train`` overrides are TrainConfig fields (``epochs``, ``max_steps``, ``batch_size``,
...); a nested ``policy`` mapping overrides PlannerConfig fields (``down_dims``, ...).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from equivdp3.sweep.exceptions import JobFailed

if TYPE_CHECKING:
    from equivdp3.sweep.jobs import TrainJob


def train_is_done(run_dir: Path) -> bool:
    if not (run_dir / "policy" / "model.safetensors").is_file():
        return False
    from equivdp3.train.checkpoint import latest_checkpoint

    latest = latest_checkpoint(run_dir / "checkpoints")
    return bool(latest and latest.get("finished"))


def run_train(job: TrainJob, stop_after_epochs: int | None = None, progress: bool = False) -> None:
    """Train (or resume) the job's run. ``stop_after_epochs`` leaves it unfinished after that
    many epochs (the trainer's own hook; used to test that a sweep resumes it)."""
    from equivdp3.data.store import ReplayDataset
    from equivdp3.train import make_config, train

    task = ReplayDataset.open(job.dataset).task
    if task != job.task:
        raise JobFailed(
            f"dataset {job.dataset} holds task {task!r} but the grid lists it under "
            f"{job.task!r}; fix tasks.{job.task}.dataset in the grid"
        )
    overrides = dict(job.overrides)
    policy_overrides = overrides.pop("policy", None)
    cfg = make_config(
        job.dataset,
        job.run_dir,
        encoder=job.encoder,
        preset=job.preset,
        policy_overrides=policy_overrides,
        n_demo=job.n_demo,
        seed=job.seed,
        device=job.device,
        **overrides,
    )
    train(cfg, resume=True, progress=progress, stop_after_epochs=stop_after_epochs)
