"""The evaluation's typed configuration (what ``equivdp3 eval`` parses into)."""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any

from equivdp3.eval.exceptions import EvalConfigError
from equivdp3.eval.probes import PROBES
from equivdp3.spec import CONDITIONS, PRECISIONS, TASKS

RUNNERS = ("sync", "threaded")


@dataclass
class EvalConfig:
    """``policy`` is ``expert``, a run directory from ``equivdp3 train`` or its ``policy/``
    subdirectory. ``task`` may be omitted for a run directory (its config.json names it).
    ``out`` defaults to ``<run>/eval/<condition>/`` for a run directory and to
    ``runs/<task>/expert/eval/<condition>/`` for the expert. ``max_steps`` caps episodes
    below the task's own limit (short smoke runs only; such records say so in length)."""

    policy: str
    condition: str = "id"
    episodes: int = 100
    seed: int = 0
    task: str | None = None
    out: str | None = None
    runner: str = "sync"
    workers: int = 1
    video: int = 0
    device: str = "cpu"
    precision: str = "auto"  # planner inference path, one of PRECISIONS (DP3Planner.set_inference)
    progress: bool = True
    max_steps: int | None = None
    allow_mixed_precision: bool = False  # resume a log written with another precision/device
    probe: str = "none"  # perception probe (eval.probes): the cloud the planner is fed

    def __post_init__(self) -> None:
        if not self.policy:
            raise EvalConfigError("policy is empty; give `expert` or a run/policy directory")
        if self.task is not None and self.task not in TASKS:
            raise EvalConfigError(f"task must be one of {TASKS}, got {self.task!r}")
        if self.condition not in CONDITIONS:
            raise EvalConfigError(f"condition must be one of {CONDITIONS}, got {self.condition!r}")
        if self.runner not in RUNNERS:
            raise EvalConfigError(f"runner must be one of {RUNNERS}, got {self.runner!r}")
        for name in ("episodes", "workers"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or v < 1:
                raise EvalConfigError(f"{name} must be a positive int, got {v!r}")
        if not isinstance(self.seed, int) or self.seed < 0:
            raise EvalConfigError(f"seed must be an int >= 0, got {self.seed!r}")
        if not isinstance(self.video, int) or self.video < 0:
            raise EvalConfigError(
                f"video must be an int >= 0 (episodes to record), got {self.video!r}"
            )
        if self.max_steps is not None and (
            not isinstance(self.max_steps, int) or self.max_steps < 1
        ):
            raise EvalConfigError(
                f"max_steps must be None or a positive int, got {self.max_steps!r}"
            )
        if self.precision not in PRECISIONS:
            raise EvalConfigError(
                f"precision must be one of {', '.join(PRECISIONS)}, got {self.precision!r}"
            )
        if self.policy == "expert" and self.task is None:
            raise EvalConfigError("--policy expert needs --task (pick_place or loco_manip)")
        if self.probe not in PROBES:
            raise EvalConfigError(f"probe must be one of {PROBES}, got {self.probe!r}")
        if self.probe != "none" and self.policy == "expert":
            raise EvalConfigError(
                "--probe needs a trained planner: the scripted expert reads the simulator's "
                "state, not the cloud"
            )

    def to_json(self) -> dict[str, Any]:
        return asdict(self)
