"""The DP3 diffusion planner: 1-D FiLM U-Net, normalisers, presets, the policy API."""

from equivdp3.policy.config import PRESETS, PlannerConfig, preset
from equivdp3.policy.exceptions import CheckpointMismatch, InvalidObservation, PolicyConfigError
from equivdp3.policy.planner import DP3Planner, build_encoder

__all__ = [
    "PRESETS",
    "PlannerConfig",
    "preset",
    "CheckpointMismatch",
    "InvalidObservation",
    "PolicyConfigError",
    "DP3Planner",
    "build_encoder",
]
