"""Typed settings for generation: how one episode is built, and how a run is organised."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

from equivdp3.mimicgen.exceptions import MimicGenError
from equivdp3.sim.record import SUBTASKS
from equivdp3.spec import CONDITIONS, TASKS


@dataclass(frozen=True)
class EpisodeConfig:
    """How one new episode is stitched from re-targeted source segments.

    ``noise``: std of the Gaussian noise added to the commanded wrist positions (metres) and
    to the wrist quaternion entries before renormalising (IsaacLab Mimic's action noise 0.003).
    ``interpolation_steps``: control steps from the last target into each new segment's first
    target. ``nn_k``: the source is drawn uniformly among the k nearest by object pose
    (1 = the nearest). ``tail_steps``: steps holding the last command after the final subtask,
    waiting for the success check. ``whole_task``: run every attempt through the sources'
    whole plan (release and retreat included) and judge it at the end, instead of ending at
    the first step the success check passes (which cut every demo off before the release).
    ``correction`` (beyond the paper; DART-style corrective demonstrations): std (metres) of
    a horizontal offset drawn per ``correction_subtasks`` subtask and added to both wrist
    positions sent, weighted by a half sine over the subtask's steps (zero at its first and
    last), while the stored action is the command without it. Held box and hands drift off
    the demonstration and the labels bring them back, so a planner learns to correct from
    what it sees rather than to extrapolate its own motion. 0 (the default) draws nothing:
    the random stream and the episodes are those without the option.
    """

    noise: float = 0.003
    interpolation_steps: int = 10
    nn_k: int = 1
    rot_weight: float = 1.0  # metres per radian in the nearest-source metric
    tail_steps: int = 60
    noise_during_interpolation: bool = False
    whole_task: bool = True
    correction: float = 0.0
    correction_subtasks: tuple[str, ...] = ("approach", "carry")

    def __post_init__(self) -> None:
        if self.noise < 0:
            raise MimicGenError(f"EpisodeConfig.noise must be >= 0, got {self.noise}")
        if self.correction < 0:
            raise MimicGenError(f"EpisodeConfig.correction must be >= 0, got {self.correction}")
        object.__setattr__(self, "correction_subtasks", tuple(self.correction_subtasks))
        unknown = set(self.correction_subtasks) - set(SUBTASKS)
        if unknown:
            raise MimicGenError(
                f"EpisodeConfig.correction_subtasks: unknown {sorted(unknown)}; "
                f"subtasks are {SUBTASKS}"
            )
        if self.interpolation_steps < 0:
            raise MimicGenError(
                f"EpisodeConfig.interpolation_steps must be >= 0, got {self.interpolation_steps}"
            )
        if self.nn_k < 1:
            raise MimicGenError(f"EpisodeConfig.nn_k must be >= 1, got {self.nn_k}")
        if self.rot_weight < 0 or self.tail_steps < 0:
            raise MimicGenError("EpisodeConfig.rot_weight and tail_steps must be >= 0")

    def identity(self) -> dict[str, Any]:
        """The settings a resumed run must match; without corrections, those of stores made
        before the option existed (so they still resume)."""
        d = asdict(self)
        if not self.correction:
            del d["correction"], d["correction_subtasks"]
        return d


@dataclass(frozen=True)
class GenerateConfig:
    """One generation run: ``n`` successful episodes of ``task`` from ``sources`` into ``out``.

    Attempt ``a`` uses seeds derived from ``SeedSequence([seed, a])``, so the same seed gives
    the same sequence of attempts whatever the worker count or interruptions. ``max_attempts``
    bounds the run (default ``4 n + 20``).
    """

    task: str
    sources: Path
    out: Path
    n: int
    condition: str = "id"
    seed: int = 0
    workers: int = 1
    resume: bool = False
    max_attempts: int | None = None
    episode: EpisodeConfig = field(default_factory=EpisodeConfig)
    env_options: dict[str, Any] = field(default_factory=dict)
    progress: bool = True

    def __post_init__(self) -> None:
        if self.task not in TASKS:
            raise MimicGenError(f"task must be one of {TASKS}, got {self.task!r}")
        if self.condition not in CONDITIONS:
            raise MimicGenError(f"condition must be one of {CONDITIONS}, got {self.condition!r}")
        if self.n < 1:
            raise MimicGenError(f"n must be >= 1 episode, got {self.n}")
        if self.workers < 1:
            raise MimicGenError(f"workers must be >= 1, got {self.workers}")
        if self.max_attempts is not None and self.max_attempts < 1:
            raise MimicGenError(f"max_attempts must be >= 1, got {self.max_attempts}")
        object.__setattr__(self, "sources", Path(self.sources))
        object.__setattr__(self, "out", Path(self.out))

    @property
    def attempt_budget(self) -> int:
        return self.max_attempts if self.max_attempts is not None else 4 * self.n + 20

    def identity(self) -> dict[str, Any]:
        """What must match for a resumed run to continue the same sequence of attempts."""
        return {
            "task": self.task,
            "condition": self.condition,
            "seed": self.seed,
            "episode": self.episode.identity(),
            "env_options": dict(self.env_options),
        }
