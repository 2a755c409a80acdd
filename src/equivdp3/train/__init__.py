"""Behaviour-cloning training of the DP3 planner with exact resume."""

from equivdp3.train.config import TRAIN_PRESETS, TrainConfig, make_config, parse_overrides
from equivdp3.train.exceptions import (
    CheckpointCorrupt,
    ResumeMismatch,
    RunExists,
    RunLocked,
    TrainConfigError,
)
from equivdp3.train.loop import train

__all__ = [
    "TRAIN_PRESETS",
    "TrainConfig",
    "make_config",
    "parse_overrides",
    "ResumeMismatch",
    "RunExists",
    "RunLocked",
    "CheckpointCorrupt",
    "TrainConfigError",
    "train",
]
