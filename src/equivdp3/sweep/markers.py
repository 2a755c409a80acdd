"""Per-job status markers under ``<out>/sweep/jobs/``: running, done or failed.

The files on disk (a finished run directory, a complete ``eval_info.json``) are the truth
about *done*; markers add what artefacts cannot say: that a job is running now (host, pid)
or failed (with its traceback). A marker saying running whose process is gone on this host
is reported as ``stale`` (interrupted; the next sweep resumes it).
"""

from __future__ import annotations

import json
import os
import socket
import time
from pathlib import Path
from typing import Any

from equivdp3.io import atomic_write_json

STATES = ("done", "running", "failed", "stale", "pending")


def marker_path(state_dir: Path, key: str) -> Path:
    return state_dir / "jobs" / (key.replace("/", "__") + ".json")


def write_marker(state_dir: Path, key: str, state: str, **extra: Any) -> None:
    atomic_write_json(
        marker_path(state_dir, key),
        {
            "key": key,
            "state": state,
            "host": socket.gethostname(),
            "pid": os.getpid(),
            "time": time.time(),
            **extra,
        },
    )


def read_marker(state_dir: Path, key: str) -> dict[str, Any] | None:
    p = marker_path(state_dir, key)
    if not p.exists():
        return None
    try:
        return json.loads(p.read_text())
    except json.JSONDecodeError:
        return None


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def marker_state(marker: dict[str, Any] | None) -> str:
    """running / failed / stale / pending from a marker alone (done is decided by artefacts)."""
    if marker is None:
        return "pending"
    state = marker.get("state", "pending")
    if state == "running":
        if marker.get("host") == socket.gethostname() and not _alive(int(marker.get("pid", -1))):
            return "stale"
        return "running"
    if state == "failed":
        return "failed"
    return "pending"
