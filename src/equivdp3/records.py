"""The per-episode evaluation record: what eval writes and analysis reads (no torch, no mujoco)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any

# How an episode ended (the tasks' ``end_stage``), in task order: the failure taxonomy
END_STAGES = (
    "never_lifted",  # the box never rose off its support (not grasped, or not lifted)
    "dropped",  # lifted, then fell outside the bin
    "held_short_of_bin",  # still held, off its support, outside the bin's footprint
    "missed_bin",  # lifted, then put down (at rest) outside the bin
    "held_over_bin",  # in or over the bin's footprint, never set down on its floor
    "fell",  # the robot fell
    "placed",  # success
)


@dataclass
class EpisodeRecord:
    """One evaluated episode. ``subgoals`` maps a subgoal name to the control step at which it
        was first reached, or None if never reached (Task 1: sg1..sg4; Task 2: pick, place).
        ``end_stage``: where the episode ended (one of ``END_STAGES``); None in logs written
        before it was recorded. ``precision`` / ``device``: the planner's inference path and
        torch device (None for scripted experts and older logs). ``probe``: the doctored cloud it
    was fed (``eval.probes``), None for a plain evaluation."""

    episode: int
    seed: int
    task: str
    condition: str
    policy_id: str
    success: bool
    failure_reason: str | None
    length: int
    subgoals: dict[str, int | None] = field(default_factory=dict)
    chunk_latency_ms: list[float] = field(default_factory=list)
    stalls: int = 0
    clipped: int = 0
    num_envs: int = 1
    runner: str = "sync"
    end_stage: str | None = None
    precision: str | None = None
    device: str | None = None
    probe: str | None = None  # the perception probe (eval.probes) it ran under; None: plain

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> EpisodeRecord:
        known = {f for f in cls.__dataclass_fields__}
        return cls(**{k: v for k, v in d.items() if k in known})
