"""Which simulation each stamped result ran on, as this checkout's hash defines it.

    .venv/bin/python scripts/sim_versions.py [PATH ...]   (default: docs/results)

A stamp's ``sim`` is the hash its own code computed, and until 2026-12-21 that hash read the
sources' text, so a reworded comment or a new encoder name gave it a new value. This reads
every stamped JSON file under the paths (benchmark records, ``eval_info.json``, a trained
policy's ``config.json``), takes each stamp's code commit from git, and hashes that commit's
simulation sources with today's ``stamp.definition_hash`` (code tokens only), of the task
the result names where that commit registers it, else of the whole simulation: results whose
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

from equivdp3.spec import TASKS
from equivdp3.stamp import definition_hash, sim_hash, task_modules

ROOT = Path(__file__).resolve().parents[1]


def stamps(paths: list[Path]) -> dict[tuple[str, bool, str | None], list[Path]]:
    """{(code commit, dirty, task or None): the stamped files that name it}. The task is the
    stamp's ``sim_task``, else the file's own ``task`` (evaluations, trainings, benchmark
    results); None where neither names one (then the whole simulation is compared)."""
    found: dict[tuple[str, bool, str | None], list[Path]] = defaultdict(list)
    for path in paths:
        for file in sorted(path.rglob("*.json")) if path.is_dir() else [path]:
            try:
                record = json.loads(file.read_text())
                stamp = record.get("stamp")
            except (json.JSONDecodeError, UnicodeDecodeError, AttributeError):
                continue
            code = (stamp or {}).get("code") or {}
            if code.get("commit"):
                results = record.get("results")
                task = (
                    stamp.get("sim_task")
                    or record.get("task")
                    or (results.get("task") if isinstance(results, dict) else None)
                )
                found[code["commit"], bool(code.get("dirty")), task].append(file)
    return found


def hash_at(commit: str, task: str | None) -> tuple[str, str | None]:
    """That commit's simulation hash, and the task it is of: ``task`` where both that commit
    and this checkout register it, else None (the whole simulation)."""
    archive = subprocess.run(
        ["git", "-C", str(ROOT), "archive", commit, "src/equivdp3"],
        capture_output=True,
        check=True,
    ).stdout
    with tempfile.TemporaryDirectory() as tmp:
        with tarfile.open(fileobj=BytesIO(archive)) as tar:
            tar.extractall(tmp, filter="data")
        package = Path(tmp) / "src" / "equivdp3"
        if task not in TASKS or task not in task_modules(package / "spec.py"):
            task = None
        return definition_hash(package, task), task


def main(argv: list[str]) -> int:
    paths = [Path(a) for a in argv] or [ROOT / "docs" / "results"]
    print(f"this checkout: {sim_hash()} (whole simulation)")
    rows = sorted(stamps(paths).items(), key=lambda kv: str(kv[1][0]))
    for (commit, dirty, task), files in rows:
        try:
            at, of = hash_at(commit, task)
            mark = "current" if at == sim_hash(of) else "other"
        except subprocess.CalledProcessError:
            at, of, mark = "commit not in this clone's history", task, "other"
        shown = ", ".join(
            str(f.relative_to(ROOT) if f.is_relative_to(ROOT) else f) for f in files[:3]
        )
        more = f" and {len(files) - 3} more" if len(files) > 3 else ""
        mark += ", dirty" if dirty else ""
        print(f"{commit[:7]}  {of or 'all tasks':17} {at}  {mark:14}  {shown}{more}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
