"""The stamp every result carries: the code, the simulation and the machine that made it.

``code``: the package version, and where it runs from a git checkout the commit and whether
the package sources differ from it (``dirty``). ``sim``: a hash of the simulation and task
definitions (the code of ``sim/``, ``robot/``, ``experts/``, ``perception/``, ``geometry.py``
and ``spec.py``; the robot model and the locomotion policy are pinned by the ``holosoma``
package versions), so results of two simulation versions are never mixed unnoticed. The
hash reads the code's tokens, not its text: comments, docstrings and blank lines, and the
names in ``spec.py`` that no simulation reads (``NOT_SIMULATION``: encoders, inference
paths), leave it as it was, so a new encoder or a reworded docstring does not part results
of one simulation. A result of
one task carries that task's hash (``sim_task``): the shared simulation code, the task's own
environment and expert modules and its ``TASK_SPECS`` entry, without the other tasks' modules
and entries, so a new task variant in a module of its own leaves every other task's results
current. ``machine``: CPU model and the flags that pick fast paths; ``packages``: versions of
the libraries whose numerics the results depend on.
"""

from __future__ import annotations

import ast
import hashlib
import importlib.util
import io
import os
import shlex
import subprocess
import sys
import tokenize
from functools import cache
from importlib import metadata
from pathlib import Path
from typing import Any

from equivdp3 import __version__
from equivdp3.machine import cpu_info
from equivdp3.spec import TASK_SPECS

PACKAGE = Path(__file__).resolve().parent
# perception/: the simulated camera's crop, sampling and depth noise
SIM_DEFINITION = ("sim", "robot", "experts", "perception", "geometry.py", "spec.py")
# spec.py's module-level names that the simulation, the tasks and the experts never read
NOT_SIMULATION = (
    "PLACE_GOAL_SUBTASK",
    "GRASP_SUBTASK",
    "SHIFT_SUBTASK",
    "PRECISIONS",
    "BEYOND_PAPER_ENCODERS",
    "SIGHTED_ENCODERS",
    "PAPER_SIGHTED_ENCODERS",
    "CLOUDLESS_ENCODERS",
    "ENCODERS",
    "PAPER_ENCODER_PARAMETERS",
)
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
def sim_hash(task: str | None = None) -> str:
    return definition_hash(PACKAGE, task)


def definition_hash(package: Path, task: str | None = None) -> str:
    """The simulation hash of the package sources under ``package``: of the whole simulation,
    or of what ``task`` runs (module doc). For this checkout: ``sim_hash``; scripts/
    sim_versions.py applies it to the sources of other commits."""
    paths = [package / name for name in SIM_DEFINITION]
    files = {
        q.relative_to(package).as_posix()
        for p in paths
        for q in ([p] if p.is_file() else p.rglob("*.py"))
    }
    others: set[str] = set()
    other_entries: tuple[str, ...] = ()
    if task is not None:
        modules = task_modules(package / "spec.py")
        if task not in modules:
            raise KeyError(f"{package / 'spec.py'} registers no task {task!r}")
        own = _imported_closure(package, modules[task])
        others = set().union(*(m for name, m in modules.items() if name != task)) - own
        other_entries = tuple(name for name in modules if name != task)
    h = hashlib.sha256()
    for path in (package / rel for rel in sorted(files - others)):
        entries = other_entries if path == package / "spec.py" else ()
        h.update(str(path.relative_to(package)).encode())
        h.update(definition_tokens(path.read_text(encoding="utf-8"), NOT_SIMULATION, entries))
    return "sha256:" + h.hexdigest()[:16]


def task_modules(spec_file: Path) -> dict[str, set[str]]:
    """{task: the package files of its environment and expert}, from the ``TASK_SPECS`` of
    that ``spec.py`` (loaded on its own: it is the bottom layer and imports only numpy).
    Empty where that ``spec.py`` predates ``TASK_SPECS``."""
    name = f"_equivdp3_spec_{hashlib.sha256(str(spec_file).encode()).hexdigest()[:12]}"
    loader_spec = importlib.util.spec_from_file_location(name, spec_file)
    module = importlib.util.module_from_spec(loader_spec)
    sys.modules[name] = module  # dataclasses look their module up while the class is made
    try:
        loader_spec.loader.exec_module(module)
    finally:
        del sys.modules[name]
    out = {}
    for task, entry in getattr(module, "TASK_SPECS", {}).items():
        targets = (getattr(entry, "env", None), getattr(entry, "expert", None))
        out[task] = {_module_file(t.split(":")[0]) for t in targets if t}
    return out


def _imported_closure(package: Path, files: set[str]) -> set[str]:
    """``files`` and the package files they import, directly or not (imports inside
    functions count: the package imports lazily)."""
    seen, todo = set(), list(files)
    while todo:
        rel = todo.pop()
        if rel in seen or not (package / rel).is_file():
            continue
        seen.add(rel)
        for node in ast.walk(ast.parse((package / rel).read_text(encoding="utf-8"))):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("equivdp3"):
                todo.append(_module_file(node.module))
                todo += [_module_file(f"{node.module}.{a.name}") for a in node.names]
            elif isinstance(node, ast.Import):
                todo += [_module_file(a.name) for a in node.names if a.name.startswith("equivdp3")]
    return seen


def _module_file(dotted: str) -> str:
    """``equivdp3.sim.tasks.loco_manip`` -> ``sim/tasks/loco_manip.py``."""
    return "/".join(dotted.split(".")[1:]) + ".py"


def definition_tokens(
    source: str, skip_names: tuple[str, ...] = (), skip_entries: tuple[str, ...] = ()
) -> bytes:
    """The tokens of a module that decide what it does, one per line: no comments, blank
    lines or docstrings, no module-level assignment to a name in ``skip_names``, and no call
    whose first argument is a string in ``skip_entries`` (other tasks' TaskSpec entries). Tokens,
    not an AST dump, because ``ast.dump`` changes between Python versions; an f-string is
    one token, its source text, as Python 3.11 reads it (3.12 splits it into parts)."""
    tree = ast.parse(source)
    dropped = []  # statements whose tokens, and the NEWLINE that ends them, are left out
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            first = node.body[0] if node.body else None
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant):
                if isinstance(first.value.value, str):
                    dropped.append(first)
    for node in tree.body:
        targets = node.targets if isinstance(node, ast.Assign) else [getattr(node, "target", None)]
        if isinstance(node, ast.Assign | ast.AnnAssign) and any(
            isinstance(t, ast.Name) and t.id in skip_names for t in targets
        ):
            dropped.append(node)
    for node in ast.walk(tree):
        if isinstance(node, ast.Call) and node.args and isinstance(node.args[0], ast.Constant):
            if node.args[0].value in skip_entries:
                dropped.append(node)
    spans = [((n.lineno, n.col_offset), (n.end_lineno, n.end_col_offset)) for n in dropped]
    lines = source.splitlines(keepends=True)
    kept, after_dropped, fstring_depth, fstring_start = [], False, 0, None
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        name = tokenize.tok_name[tok.type]
        if name in ("COMMENT", "NL"):
            continue
        if any(a <= tok.start < b for a, b in spans):
            after_dropped = True
            continue
        if after_dropped and (name == "NEWLINE" or tok.string == ","):  # its end, or its comma
            after_dropped = False
            continue
        after_dropped = False
        if name == "FSTRING_START":
            fstring_depth += 1
            fstring_start = fstring_start or tok.start
            continue
        if fstring_depth:
            if name == "FSTRING_END":
                fstring_depth -= 1
                if not fstring_depth:
                    text = _source_between(lines, fstring_start, tok.end)
                    kept.append(f"STRING {text}")
                    fstring_start = None
            continue
        kept.append(f"{name} {tok.string}")
    return "\n".join(kept).encode()


def _source_between(lines: list[str], start: tuple[int, int], end: tuple[int, int]) -> str:
    (r0, c0), (r1, c1) = start, end
    if r0 == r1:
        return lines[r0 - 1][c0:c1]
    return lines[r0 - 1][c0:] + "".join(lines[r0 : r1 - 1]) + lines[r1 - 1][:c1]


@cache
def packages() -> dict[str, str | None]:
    out = {}
    for name in PACKAGES:
        try:
            out[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[name] = None
    return out


def stamp(task: str | None = None, **run: Any) -> dict[str, Any]:
    """The stamp, plus what the caller knows of this run (precision, device, threads). With
    a simulated ``task``, ``sim`` is that task's simulation hash and ``sim_task`` says so (a
    dataset of another task, e.g. a real robot's, gets the whole simulation's)."""
    task = task if task in TASK_SPECS else None
    info = cpu_info()
    return {
        "code": code(),
        "sim": sim_hash(task),
        **({"sim_task": task} if task is not None else {}),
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
