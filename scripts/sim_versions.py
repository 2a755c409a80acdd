"""Which simulation each stamped result ran on, as this checkout's hash defines it.

    .venv/bin/python scripts/sim_versions.py [PATH ...]   (default: docs/results)

A stamp's ``sim`` is the hash its own code computed, and until 2026-12-21 that hash read the
sources' text, so a reworded comment or a new encoder name gave it a new value. This reads
every stamped JSON file under the paths (benchmark records, ``eval_info.json``, a trained
policy's ``config.json``), takes each stamp's code commit from git, and hashes that commit's
simulation sources with today's ``stamp.definition_hash`` (code tokens only): results whose
line says ``current`` ran on the simulation this checkout has (``dirty``: the run's sources
differed from that commit, so its line is only as good as the diff was small). Needs the git
history.
"""

from __future__ import annotations

import json
import subprocess
import sys
import tarfile
import tempfile
from collections import defaultdict
from io import BytesIO
from pathlib import Path

from equivdp3.stamp import definition_hash, sim_hash

ROOT = Path(__file__).resolve().parents[1]


def stamps(paths: list[Path]) -> dict[tuple[str, bool], list[Path]]:
    """{(code commit, dirty): the stamped files that name it}."""
    found: dict[tuple[str, bool], list[Path]] = defaultdict(list)
    for path in paths:
        for file in sorted(path.rglob("*.json")) if path.is_dir() else [path]:
            try:
                stamp = json.loads(file.read_text()).get("stamp")
            except (json.JSONDecodeError, UnicodeDecodeError, AttributeError):
                continue
            code = (stamp or {}).get("code") or {}
            if code.get("commit"):
                found[code["commit"], bool(code.get("dirty"))].append(file)
    return found


def hash_at(commit: str) -> str:
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", commit, "src/equivdp3"],
        capture_output=True,
        check=True,
    ).stdout
    with tempfile.TemporaryDirectory() as tmp:
        with tarfile.open(fileobj=BytesIO(archive)) as tar:
            tar.extractall(tmp, filter="data")
        return definition_hash(Path(tmp) / "src" / "equivdp3")


def main(argv: list[str]) -> int:
    paths = [Path(a) for a in argv] or [ROOT / "docs" / "results"]
    current = sim_hash()
    print(f"this checkout: {current}")
    for (commit, dirty), files in sorted(stamps(paths).items(), key=lambda kv: str(kv[1][0])):
        try:
            at = hash_at(commit)
        except subprocess.CalledProcessError:
            at = "commit not in this clone's history"
        mark = ("current" if at == current else "other") + (", dirty" if dirty else "")
        shown = ", ".join(
            str(f.relative_to(ROOT) if f.is_relative_to(ROOT) else f) for f in files[:3]
        )
        more = f" and {len(files) - 3} more" if len(files) > 3 else ""
        print(f"{commit[:7]}  {at}  {mark:14}  {shown}{more}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
