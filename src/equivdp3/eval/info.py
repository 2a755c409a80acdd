"""``eval_info.json``, LeRobot-style: the per-episode records and their aggregate.

Written atomically after every evaluation (complete or resumed), over episodes
``0 .. episodes-1`` of the log, with the policy's fingerprint so a finished evaluation is
recognised without re-hashing its checkpoint.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from equivdp3.eval.stats import aggregate
from equivdp3.io import atomic_write_json
from equivdp3.records import EpisodeRecord

INFO_NAME = "eval_info.json"
LOG_NAME = "episodes.jsonl"


def write_eval_info(
    out: Path,
    records: list[EpisodeRecord],
    header: dict[str, Any],
    video_paths: list[str],
) -> dict[str, Any]:
    info = {
        **header,
        "per_episode": [r.to_json() for r in records],
        "aggregated": aggregate(records),
        "video_paths": video_paths,
    }
    atomic_write_json(Path(out) / INFO_NAME, info)
    return info


def read_eval_info(out: Path) -> dict[str, Any] | None:
    p = Path(out) / INFO_NAME
    if not p.is_file():
        return None
    try:
        return json.loads(p.read_text())
    except json.JSONDecodeError:
        return None
