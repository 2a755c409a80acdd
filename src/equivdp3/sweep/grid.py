"""The experiment grid: tasks x encoders x budgets x training seeds x conditions.

A grid is a YAML file (the built-in ones live in ``sweep/grids/``). Every cell
``(task, encoder, n_demo, seed)`` is one training run, evaluated under every condition with
``episodes`` seeded episodes from ``eval_seed``; scripted experts add one eval-only cell per
task as an upper reference. Relative dataset paths resolve against ``data_root`` (the
directory the sweep is started from unless given), so a grid file travels between machines.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field
from importlib import resources
from pathlib import Path
from typing import Any

import yaml

from equivdp3.eval.probes import PROBES
from equivdp3.spec import CONDITIONS, ENCODERS, TASKS
from equivdp3.sweep.exceptions import GridError

RUNNERS = ("sync", "threaded")
BUILTIN_GRIDS = tuple(  # every grid shipped in sweep/grids/, by file name
    sorted(
        f.name[: -len(".yaml")]
        for f in resources.files("equivdp3.sweep").joinpath("grids").iterdir()
        if f.name.endswith(".yaml")
    )
)
# options of equivdp3.mimicgen.generate.run_command (what `equivdp3 generate` takes) a
# recipe may set; the task's dataset path is its --out
GENERATE_KEYS = {
    "recipe",
    "sources",
    "n",
    "make_sources",
    "source_seed",
    "condition",
    "seed",
    "workers",
    "max_attempts",
    "correction",
}


@dataclass
class TaskData:
    """Where a task's demonstrations live, and optionally how to make them if missing.

    ``generate`` holds keyword arguments for the dataset generator (``equivdp3 generate``);
    without it a missing dataset is an error naming the command to run."""

    dataset: str
    generate: dict[str, Any] | None = None

    def __post_init__(self) -> None:
        if not isinstance(self.dataset, str) or not self.dataset:
            raise GridError(f"task dataset must be a non-empty path string, got {self.dataset!r}")
        if self.generate is not None:
            g = self.generate
            if not isinstance(g, dict) or not isinstance(g.get("sources"), str):
                raise GridError(
                    "task 'generate' must be a mapping with 'sources' (the source-demo store, "
                    f"recorded first if short) and 'recipe' or 'n', got {g!r}"
                )
            unknown = set(g) - GENERATE_KEYS
            if unknown:
                raise GridError(
                    f"task 'generate': unknown keys {sorted(unknown)}; known: {sorted(GENERATE_KEYS)}"
                )
            if "n" in g and not _posint(g["n"]):
                raise GridError(f"task 'generate': 'n' must be a positive int, got {g['n']!r}")
            if "n" not in g and "recipe" not in g:
                raise GridError("task 'generate' needs 'recipe' (pick_place, loco_manip) or 'n'")

    def episodes_to_generate(self) -> int:
        """The recipe's episode count (``n`` overrides the named recipe's)."""
        if "n" in self.generate:
            return int(self.generate["n"])
        from equivdp3.mimicgen.recipes import get_recipe

        try:
            return get_recipe(self.generate["recipe"]).n_episodes
        except ValueError as e:
            raise GridError(f"task 'generate': {e}") from None

    def sources_path(self, data_root: Path) -> Path:
        p = Path(self.generate["sources"]).expanduser()
        return p if p.is_absolute() else (data_root / p).resolve()

    def dataset_path(self, data_root: Path) -> Path:
        p = Path(self.dataset).expanduser()
        return p if p.is_absolute() else (data_root / p).resolve()


@dataclass
class Grid:
    """One experiment grid. ``seeds_per_budget`` overrides ``seeds`` for the budgets it names
    (the default grids train three seeds at the low-data budgets 5 and 10)."""

    name: str
    tasks: dict[str, TaskData]
    encoders: list[str]
    budgets: list[int]
    seeds: list[int]
    conditions: list[str]
    seeds_per_budget: dict[int, list[int]] = field(default_factory=dict)
    episodes: int = 100
    eval_seed: int = 0
    preset: str = "paper"
    runner: str = "sync"
    eval_workers: int = 1
    eval_max_steps: int | None = None  # cap episodes below the task limit (smoke sweeps only)
    experts: bool = True
    device: str = "cpu"
    train: dict[str, Any] = field(default_factory=dict)
    # learning curves: gradient steps whose EMA snapshot (train's snapshot_steps) is also
    # evaluated, under curve_conditions (default: every condition), as the final policy is
    curve_steps: list[int] = field(default_factory=list)
    curve_conditions: list[str] | None = None
    # perception probes (eval --probe) each trained cell's final policy is also evaluated
    # under, on probe_conditions (default: id only)
    probes: list[str] = field(default_factory=list)
    probe_conditions: list[str] = field(default_factory=lambda: ["id"])

    def __post_init__(self) -> None:
        if not self.tasks:
            raise GridError("grid 'tasks' is empty; expected at least one of " + ", ".join(TASKS))
        self.tasks = {k: _task_data(k, v) for k, v in self.tasks.items()}
        _subset("tasks", list(self.tasks), TASKS)
        if self.encoders or not self.experts:  # an expert-only grid may list no encoder
            _subset("encoders", self.encoders, ENCODERS)
        _subset("conditions", self.conditions, CONDITIONS)
        if not self.budgets or any(not _posint(b) for b in self.budgets):
            raise GridError(f"grid 'budgets' must be positive integers, got {self.budgets!r}")
        if not self.seeds or any(not isinstance(s, int) for s in self.seeds):
            raise GridError(f"grid 'seeds' must be a non-empty list of ints, got {self.seeds!r}")
        self.seeds_per_budget = {int(k): list(v) for k, v in self.seeds_per_budget.items()}
        for b, seeds in self.seeds_per_budget.items():
            if b not in self.budgets:
                raise GridError(
                    f"seeds_per_budget names budget {b}, which is not in budgets {self.budgets}"
                )
            if not seeds or any(not isinstance(s, int) for s in seeds):
                raise GridError(f"seeds_per_budget[{b}] must be a non-empty list of ints")
        if not _posint(self.episodes):
            raise GridError(f"grid 'episodes' must be a positive int, got {self.episodes!r}")
        if not isinstance(self.eval_seed, int):
            raise GridError(f"grid 'eval_seed' must be an int, got {self.eval_seed!r}")
        if self.runner not in RUNNERS:
            raise GridError(f"grid 'runner' must be one of {RUNNERS}, got {self.runner!r}")
        if not _posint(self.eval_workers):
            raise GridError(
                f"grid 'eval_workers' must be a positive int, got {self.eval_workers!r}"
            )
        if self.eval_max_steps is not None and not _posint(self.eval_max_steps):
            raise GridError(
                f"grid 'eval_max_steps' must be null or a positive int, got {self.eval_max_steps!r}"
            )
        if not isinstance(self.train, dict):
            raise GridError(f"grid 'train' must be a mapping of overrides, got {self.train!r}")
        if any(not _posint(k) for k in self.curve_steps):
            raise GridError(f"grid 'curve_steps' must be positive ints, got {self.curve_steps!r}")
        if "snapshot_steps" in self.train:
            raise GridError(
                "set learning-curve steps with grid 'curve_steps', not train.snapshot_steps"
            )
        if self.curve_conditions is not None:
            _subset("curve_conditions", self.curve_conditions, CONDITIONS)
        if self.probes:
            _subset("probes", self.probes, PROBES[1:])
            _subset("probe_conditions", self.probe_conditions, CONDITIONS)
        for name in ("encoders", "budgets", "seeds", "conditions", "curve_steps", "probes"):
            values = getattr(self, name)
            if len(set(values)) != len(values):
                raise GridError(f"grid {name!r} has duplicates: {values}")

    def seeds_for(self, budget: int) -> list[int]:
        return self.seeds_per_budget.get(budget, self.seeds)

    def to_json(self) -> dict[str, Any]:
        return asdict(self)


def _task_data(name: str, v: Any) -> TaskData:
    if isinstance(v, TaskData):
        return v
    if isinstance(v, str):
        return TaskData(dataset=v)
    if isinstance(v, dict):
        unknown = set(v) - {"dataset", "generate"}
        if unknown:
            raise GridError(
                f"task {name!r}: unknown keys {sorted(unknown)}; expected dataset, generate"
            )
        if "dataset" not in v:
            raise GridError(f"task {name!r}: missing 'dataset' (path of its zarr store)")
        return TaskData(**v)
    raise GridError(f"task {name!r}: expected a dataset path or a mapping, got {v!r}")


def _subset(what: str, values: list, allowed: tuple) -> None:
    if not values:
        raise GridError(f"grid {what!r} is empty; expected some of {', '.join(allowed)}")
    bad = [v for v in values if v not in allowed]
    if bad:
        raise GridError(f"grid {what!r}: unknown {bad}; allowed: {', '.join(allowed)}")


def _posint(x: Any) -> bool:
    return isinstance(x, int) and not isinstance(x, bool) and x > 0


def load_grid(spec: str | Path) -> Grid:
    """Load a grid by built-in name (``paper``, ``cpu``) or from a YAML file."""
    if str(spec) in BUILTIN_GRIDS:
        text = resources.files("equivdp3.sweep").joinpath(f"grids/{spec}.yaml").read_text()
        source = f"built-in grid {spec!r}"
    else:
        path = Path(spec)
        if not path.is_file():
            raise GridError(
                f"grid {str(spec)!r} is neither a built-in grid ({', '.join(BUILTIN_GRIDS)}) "
                "nor an existing YAML file"
            )
        text = path.read_text()
        source = str(path)
    try:
        raw = yaml.safe_load(text)
    except yaml.YAMLError as e:
        raise GridError(f"{source}: not valid YAML ({e})") from None
    if not isinstance(raw, dict):
        raise GridError(f"{source}: expected a mapping at the top level, got {type(raw).__name__}")
    raw.setdefault("name", Path(str(spec)).stem)
    known = set(Grid.__dataclass_fields__)
    unknown = set(raw) - known
    if unknown:
        raise GridError(f"{source}: unknown keys {sorted(unknown)}; known: {sorted(known)}")
    try:
        return Grid(**raw)
    except TypeError as e:
        raise GridError(f"{source}: {e}") from None
