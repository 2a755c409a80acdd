"""The per-episode evaluation record: what eval writes and analysis reads (no torch, no mujoco)."""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from typing import Any


@dataclass
class EpisodeRecord:
    """One evaluated episode. ``subgoals`` maps a subgoal name to the control step at which it
    was first reached, or None if never reached (Task 1: sg1..sg4; Task 2: pick, place)."""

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

    def to_json(self) -> dict[str, Any]:
        return asdict(self)

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> EpisodeRecord:
        known = {f for f in cls.__dataclass_fields__}
        return cls(**{k: v for k, v in d.items() if k in known})
