"""Seeded, resumable evaluation: episodes.jsonl (one EpisodeRecord per episode) and
eval_info.json, for trained planners and the scripted experts alike."""

from equivdp3.eval.config import EvalConfig
from equivdp3.eval.evaluate import evaluate, is_complete
from equivdp3.eval.exceptions import (
    EvalConfigError,
    EvalError,
    EvalLocked,
    EvalWorkerError,
    PolicyNotFound,
    RecordMismatch,
)
from equivdp3.eval.seeds import EpisodeSeeds, episode_seeds

__all__ = [
    "EvalConfig",
    "evaluate",
    "is_complete",
    "episode_seeds",
    "EpisodeSeeds",
    "EvalError",
    "EvalConfigError",
    "EvalLocked",
    "EvalWorkerError",
    "PolicyNotFound",
    "RecordMismatch",
]
