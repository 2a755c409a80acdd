"""Which policy produced a record: ``policy_id`` and a cheap file fingerprint.

``policy_id`` of a trained planner is ``sha256:`` + the first 16 hex digits of
SHA-256(model.safetensors bytes || canonical JSON of config.json), so any change of weights
or configuration changes it; a scripted expert's is ``expert:<task>``. The fingerprint
(size and mtime of both files) lets a finished evaluation be recognised without re-hashing
a large checkpoint.
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

POLICY_FILES = ("model.safetensors", "config.json")


def expert_policy_id(task: str) -> str:
    return f"expert:{task}"


def policy_id(policy_dir: Path) -> str:
    h = hashlib.sha256()
    with open(Path(policy_dir) / "model.safetensors", "rb") as f:
        for block in iter(lambda: f.read(1 << 22), b""):
            h.update(block)
    config = json.loads((Path(policy_dir) / "config.json").read_text())
    h.update(json.dumps(config, sort_keys=True, separators=(",", ":")).encode())
    return "sha256:" + h.hexdigest()[:16]


def policy_fingerprint(policy_dir: Path) -> dict[str, list[int]]:
    out = {}
    for name in POLICY_FILES:
        st = (Path(policy_dir) / name).stat()
        out[name] = [st.st_size, st.st_mtime_ns]
    return out
