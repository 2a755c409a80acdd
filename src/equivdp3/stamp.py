"""The stamp every result carries: the code, the simulation and the machine that made it.

``code``: the package version, and where it runs from a git checkout the commit and whether
the package sources differ from it (``dirty``). ``sim``: a hash of the simulation and task
definitions (the sources of ``sim/``, ``robot/``, ``experts/``, ``geometry.py`` and
``spec.py``; the robot model and the locomotion policy are pinned by the ``holosoma``
package versions), so results of two simulation versions are never mixed unnoticed. ``machine``: CPU model and the flags that
pick fast paths; ``packages``: versions of the libraries whose numerics the results depend
on.
"""

from __future__ import annotations

import hashlib
import os
import shlex
import subprocess
import sys
from functools import cache
from importlib import metadata
from pathlib import Path
from typing import Any

from equivdp3 import __version__
from equivdp3.machine import cpu_info

PACKAGE = Path(__file__).resolve().parent
SIM_DEFINITION = ("sim", "robot", "experts", "geometry.py", "spec.py")
PACKAGES = (
    "torch",
    "mujoco",
    "numpy",
    "scipy",
    "onnxruntime",
    "pin-pink",
    "pin",
    "diffusers",
    "fpsample",
    "holosoma",
    "holosoma-inference",
)


@cache
def code() -> dict[str, Any]:
    out: dict[str, Any] = {"version": __version__, "commit": None, "dirty": None}
    repo = PACKAGE.parents[1]
    try:
        head = subprocess.run(
            ["git", "-C", str(repo), "rev-parse", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        status = subprocess.run(
            ["git", "-C", str(repo), "status", "--porcelain", "--", str(PACKAGE)],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout
    except (OSError, subprocess.SubprocessError):
        return out  # not a git checkout (an installed wheel): the version says it
    out.update(commit=head, dirty=bool(status.strip()))
    return out


@cache
def sim_hash() -> str:
    h = hashlib.sha256()
    paths = [PACKAGE / name for name in SIM_DEFINITION]
    files = sorted(q for p in paths for q in ([p] if p.is_file() else p.rglob("*.py")))
    for path in files:
        h.update(str(path.relative_to(PACKAGE)).encode())
        h.update(path.read_bytes())
    return "sha256:" + h.hexdigest()[:16]


@cache
def packages() -> dict[str, str | None]:
    out = {}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def stamp(**run: Any) -> dict[str, Any]:
    """The stamp, plus what the caller knows of this run (precision, device, threads)."""
    info = cpu_info()
    return {
        "code": code(),
        "sim": sim_hash(),
        "machine": {"cpu": info["model"], "flags": info["flags"], "cpus": info["cpus"]},
        "packages": packages(),
        **{k: v for k, v in run.items() if v is not None},
    }


def benchmark_record(results: Any, command: str | None = None, **run: Any) -> dict[str, Any]:
    """A benchmark's machine-readable output: the command that ran (by default this
    script's), its stamp, its numbers (``benchmarks/*.py --json``, ``equivdp3 expert-rate
    --json``; the README's speed figures and expert rates are read from these files)."""
    script = os.path.relpath(sys.argv[0]) if sys.argv and sys.argv[0] else "?"
    return {
        "command": command or shlex.join(["python", script, *sys.argv[1:]]),
        "stamp": stamp(**run),
        "results": results,
    }
