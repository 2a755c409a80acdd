"""Discover evaluated runs under a directory and pool their episodes per checkpoint.

A run is found by its logs, ``**/eval/*/episodes.jsonl``; its identity (task, encoder,
n_demo, training seed) comes from the nearest ``config.json`` above the ``eval`` folder and
the records themselves, never from folder names. Scripted experts (``runs/<task>/expert``)
may have no config.json: a run without one counts as an expert only when its path has an
``expert`` folder, as in the documented layout.

Pooling: every record with the same (checkpoint = run identity + policy_id, condition) is one
evaluation, however many files or evaluation seeds it came from; different training seeds
stay separate evaluations. An episode logged twice (same policy_id, condition, seed and
episode index, e.g. a resumed evaluation that re-ran it) is counted once.

Training snapshots (``RUN/snapshots/step_<k>/eval/...``, see ``equivdp3.layout``) are not
cells: they are collected apart as learning-curve points (``Collection.curves``); so are
probed evaluations (``RUN/probes/<probe>/eval/...``, ``Collection.probes``).
"""

from __future__ import annotations

import json
import logging
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from equivdp3.analysis.exceptions import MalformedRun, RunsNotFound
from equivdp3.analysis.labels import EXPERT
from equivdp3.io import read_jsonl
from equivdp3.layout import INVARIANCE, PROBES, SENSITIVITY, SNAPSHOTS
from equivdp3.records import EpisodeRecord

log = logging.getLogger(__name__)

_REQUIRED_CONFIG = ("task", "encoder", "n_demo", "seed")
_REQUIRED_RECORD = ("episode", "seed", "task", "condition", "policy_id", "success", "length")


@dataclass(frozen=True)
class RunIdentity:
    """What was trained: the training-run coordinates of one checkpoint."""

    task: str
    encoder: str
    n_demo: int | None  # None for scripted experts
    seed: int | None  # training seed; None for scripted experts
    preset: str | None = None
    encoder_parameters: int | None = None


class _Tally:
    """Counts over ``self.records``, for anything that holds a list of episode records."""

    records: list[EpisodeRecord]

    @property
    def trials(self) -> int:
        return len(self.records)

    @property
    def successes(self) -> int:
        return sum(1 for r in self.records if r.success)

    @property
    def success_pct(self) -> float:
        return 100.0 * self.successes / self.trials


@dataclass
class Evaluation(_Tally):
    """All episodes of one checkpoint under one condition, pooled over files and eval seeds."""

    run: RunIdentity
    policy_id: str
    condition: str
    records: list[EpisodeRecord] = field(default_factory=list)
    sources: list[Path] = field(default_factory=list)
    stamps: list[dict | None] = field(default_factory=list)  # eval_info.json's, per source


@dataclass
class CurvePoint(_Tally):
    """One training snapshot of a run (``snapshots/step_<k>/``) under one condition: a point
    of a learning curve. ``train_s``: training wall seconds up to that step (as logged)."""

    run: RunIdentity
    step: int
    train_s: float | None
    threads: int | None
    condition: str
    records: list[EpisodeRecord] = field(default_factory=list)


@dataclass
class ProbePoint(_Tally):
    """A run's final policy evaluated under a perception probe (``eval --probe``)."""

    run: RunIdentity
    policy_id: str
    probe: str
    condition: str
    records: list[EpisodeRecord] = field(default_factory=list)


@dataclass(frozen=True)
class Sensitivity:
    """A run's offline sensitivity (``equivdp3 sensitivity``): chunk change per unit of
    cloud-latent and of state-feature spread; ``cloud`` is None without a cloud latent."""

    run: RunIdentity
    cloud: float | None
    cloud_se: float | None
    state: float
    state_se: float
    episodes: str


@dataclass(frozen=True)
class InvarianceRow:
    """One encoder's row of ``check-invariance --out``: mean relative latent errors."""

    label: str
    encoder: str
    layernorm: bool
    trials: int
    num_points: int
    rotation: float
    translation: float
    scale: float


@dataclass
class Collection:
    """Everything discovered: pooled evaluations plus the problems met on the way."""

    root: Path
    evaluations: list[Evaluation]
    warnings: list[str]
    files_read: int
    curves: list[CurvePoint] = field(default_factory=list)
    probes: list[ProbePoint] = field(default_factory=list)
    sensitivities: list[Sensitivity] = field(default_factory=list)
    invariance: list[InvarianceRow] = field(default_factory=list)


def _load_config(path: Path) -> dict[str, Any]:
    try:
        cfg = json.loads(path.read_text())
    except (OSError, json.JSONDecodeError) as err:
        raise MalformedRun(f"config.json is not readable JSON ({err}); re-write it", path) from None
    if not isinstance(cfg, dict):
        raise MalformedRun(f"config.json must hold an object, got {type(cfg).__name__}", path)
    return cfg


def _nearest_config(eval_dir: Path, root: Path) -> Path | None:
    """The first config.json in the run folder above ``eval/`` or its ancestors up to root."""
    here = eval_dir.parent
    while True:
        candidate = here / "config.json"
        if candidate.is_file():
            return candidate
        if here == root or root not in here.parents:
            return None
        here = here.parent


def _as_int(cfg: dict, key: str, path: Path) -> int:
    value = cfg[key]
    if isinstance(value, bool) or not isinstance(value, int):
        raise MalformedRun(f"{key!r} must be an integer, got {value!r}", path)
    return value


def _identity(cfg_path: Path | None, episodes_path: Path, root: Path) -> RunIdentity | None:
    """Run identity from config.json; None means 'expert, take the task from the records'."""
    is_expert_path = EXPERT in episodes_path.relative_to(root).parts
    if cfg_path is None:
        if is_expert_path:
            return None
        raise MalformedRun(
            "no config.json in the run folder or above it; expected "
            "runs/<task>/<encoder>/n<budget>/seed<seed>/config.json (train writes it)",
            episodes_path,
        )
    cfg = _load_config(cfg_path)
    if cfg.get("encoder") == EXPERT or (is_expert_path and "n_demo" not in cfg):
        task = cfg.get("task")
        if task is not None and not isinstance(task, str):
            raise MalformedRun(f"'task' must be a string, got {task!r}", cfg_path)
        return RunIdentity(task=task, encoder=EXPERT, n_demo=None, seed=None) if task else None
    missing = [k for k in _REQUIRED_CONFIG if k not in cfg]
    if missing:
        raise MalformedRun(
            f"config.json lacks {missing}; expected top-level keys {list(_REQUIRED_CONFIG)}",
            cfg_path,
        )
    for key in ("task", "encoder"):
        if not isinstance(cfg[key], str) or not cfg[key]:
            raise MalformedRun(f"{key!r} must be a non-empty string, got {cfg[key]!r}", cfg_path)
    n_demo = _as_int(cfg, "n_demo", cfg_path)
    if n_demo <= 0:
        raise MalformedRun(f"'n_demo' must be positive, got {n_demo}", cfg_path)
    params = cfg.get("encoder_parameters")
    if params is not None and (isinstance(params, bool) or not isinstance(params, int)):
        raise MalformedRun(f"'encoder_parameters' must be an integer, got {params!r}", cfg_path)
    preset = cfg.get("preset")
    return RunIdentity(
        task=cfg["task"],
        encoder=cfg["encoder"],
        n_demo=n_demo,
        seed=_as_int(cfg, "seed", cfg_path),
        preset=preset if isinstance(preset, str) else None,
        encoder_parameters=params,
    )


def _parse_record(raw: Any, path: Path, line: int) -> EpisodeRecord:
    if not isinstance(raw, dict):
        raise MalformedRun(f"line {line}: expected a JSON object, got {type(raw).__name__}", path)
    missing = [k for k in _REQUIRED_RECORD if k not in raw]
    if missing:
        raise MalformedRun(
            f"line {line}: record lacks {missing}; expected an equivdp3.records.EpisodeRecord",
            path,
        )
    rec = EpisodeRecord.from_json(raw)
    if not isinstance(rec.success, bool):
        raise MalformedRun(f"line {line}: 'success' must be true/false, got {rec.success!r}", path)
    if isinstance(rec.length, bool) or not isinstance(rec.length, int) or rec.length < 0:
        raise MalformedRun(f"line {line}: 'length' must be a non-negative int", path)
    if not isinstance(rec.subgoals, dict):
        raise MalformedRun(f"line {line}: 'subgoals' must be an object", path)
    if not isinstance(rec.chunk_latency_ms, list):
        raise MalformedRun(f"line {line}: 'chunk_latency_ms' must be a list", path)
    return rec


def _stamp(episodes_path: Path) -> dict | None:
    """The stamp in the eval_info.json beside a log (``equivdp3.stamp``), None if absent."""
    try:
        info = json.loads((episodes_path.parent / "eval_info.json").read_text())
    except (OSError, json.JSONDecodeError):
        return None
    stamp = info.get("stamp") if isinstance(info, dict) else None
    return stamp if isinstance(stamp, dict) else None


def _read_records(path: Path) -> list[EpisodeRecord]:
    try:
        raw = read_jsonl(path)
    except (OSError, ValueError) as err:
        raise MalformedRun(f"unreadable episodes.jsonl ({err})", path) from None
    if not raw:
        raise MalformedRun("episodes.jsonl holds no records; re-run the evaluation", path)
    return [_parse_record(r, path, i + 1) for i, r in enumerate(raw)]


def collect_runs(root: str | Path, strict: bool = False) -> Collection:
    """Find and pool every evaluation under ``root``.

    A malformed run (unreadable or incomplete config.json, bad records, task mismatch) is
    skipped and described in ``Collection.warnings``; with ``strict=True`` it raises
    :class:`MalformedRun` instead. Raises :class:`RunsNotFound` when nothing usable is found.
    """
    root = Path(root).resolve()
    if not root.is_dir():
        raise RunsNotFound(f"runs directory {root} does not exist; pass the folder train wrote")
    files = [
        p
        for p in sorted(root.glob("**/eval/*/episodes.jsonl"))
        if not {SNAPSHOTS, PROBES} & set(p.relative_to(root).parts)
    ]
    warnings: list[str] = []
    pooled: dict[tuple, Evaluation] = {}
    seen: dict[tuple, set[tuple[int, int]]] = {}
    duplicates: dict[tuple, int] = {}
    for path in files:
        try:
            identity = _identity(_nearest_config(path.parent.parent, root), path, root)
            records = _read_records(path)
            tasks = {r.task for r in records}
            if identity is None:
                if len(tasks) != 1:
                    raise MalformedRun(f"expert records mix tasks {sorted(tasks)}", path)
                identity = RunIdentity(task=tasks.pop(), encoder=EXPERT, n_demo=None, seed=None)
            elif tasks != {identity.task}:
                raise MalformedRun(
                    f"records are for task(s) {sorted(tasks)} but config.json says "
                    f"{identity.task!r}; the logs belong to another run",
                    path,
                )
        except MalformedRun as err:
            if strict:
                raise
            warnings.append(f"skipped {path.relative_to(root)}: {err}")
            log.warning("skipped %s: %s", path, err)
            continue
        for rec in records:
            key = (identity, rec.policy_id, rec.condition)
            if key not in pooled:
                pooled[key] = Evaluation(
                    run=identity, policy_id=rec.policy_id, condition=rec.condition
                )
                seen[key] = set()
            ev = pooled[key]
            if (rec.seed, rec.episode) in seen[key]:
                duplicates[key] = duplicates.get(key, 0) + 1
                continue
            seen[key].add((rec.seed, rec.episode))
            ev.records.append(rec)
            if path not in ev.sources:
                ev.sources.append(path)
                ev.stamps.append(_stamp(path))
    for (_run, pid, cond), n in sorted(duplicates.items(), key=str):
        warnings.append(
            f"{n} duplicate episode(s) of {pid!r} under {cond!r} (same eval seed and episode "
            "index logged twice) counted once"
        )
    evaluations = list(pooled.values())
    if not evaluations:
        detail = f" ({len(warnings)} skipped: {warnings[0]})" if warnings else ""
        raise RunsNotFound(
            f"no usable eval/<condition>/episodes.jsonl under {root}{detail}; run the evaluation first"
        )
    _warn_ambiguous(evaluations, warnings)
    return Collection(
        root=root,
        evaluations=evaluations,
        warnings=warnings,
        files_read=len(files),
        curves=_collect_curves(root, warnings, strict),
        probes=_collect_probes(root, warnings, strict),
        sensitivities=_collect_sensitivities(root, warnings, strict),
        invariance=_collect_invariance(root, warnings, strict),
    )


def curve_cpu_hours(point: CurvePoint) -> float | None:
    """Training CPU-hours up to a snapshot: logged wall seconds times the run's threads."""
    if point.train_s is None:
        return None
    return point.train_s * (point.threads or 1) / 3600.0


def curve_sort_key(point: CurvePoint) -> tuple:
    r = point.run
    return (r.task, point.condition, r.encoder, r.n_demo or 0, r.seed or 0, point.step)


def _collect_curves(root: Path, warnings: list[str], strict: bool) -> list[CurvePoint]:
    """Evaluations of training snapshots, ``RUN/snapshots/step_<k>/eval/<cond>/``, with the
    run's identity from ``RUN/config.json`` and the step from the snapshot's own config;
    a run with snapshot points also contributes its final policy's evaluations (the last
    point of its curves, at the step its ``policy/config.json`` records)."""
    points, runs = [], set()
    for path in sorted(root.glob(f"**/{SNAPSHOTS}/step_*/eval/*/episodes.jsonl")):
        point = _curve_point(path, path.parents[2], path.parents[4], root, warnings, strict)
        if point is not None:
            points.append(point)
            runs.add(path.parents[4])
    for run_dir in sorted(runs):
        for path in sorted(run_dir.glob("eval/*/episodes.jsonl")):
            point = _curve_point(path, run_dir / "policy", run_dir, root, warnings, strict)
            if point is not None:
                points.append(point)
    return points


def _curve_point(
    path: Path, policy_dir: Path, run_dir: Path, root: Path, warnings: list[str], strict: bool
) -> CurvePoint | None:
    try:
        identity = _identity(run_dir / "config.json", path, root)
        if identity is None:
            raise MalformedRun("a learning-curve point needs its run's config.json", path)
        meta = _load_config(policy_dir / "config.json")
        if not isinstance(meta.get("step"), int):
            raise MalformedRun("the policy's config.json has no integer 'step'", policy_dir)
        records = _read_records(path)
        if {r.task for r in records} != {identity.task}:
            raise MalformedRun(f"records are not all for task {identity.task!r}", path)
    except MalformedRun as err:
        if strict:
            raise
        warnings.append(f"skipped {path.relative_to(root)}: {err}")
        return None
    unique = {(r.seed, r.episode): r for r in records}
    train_cfg = _load_config(run_dir / "config.json").get("train", {})
    return CurvePoint(
        run=identity,
        step=meta["step"],
        train_s=meta.get("train_s"),
        threads=train_cfg.get("num_threads"),
        condition=records[0].condition if records else path.parent.name,
        records=list(unique.values()),
    )


def _collect_probes(root: Path, warnings: list[str], strict: bool) -> list[ProbePoint]:
    """Probed evaluations of runs' final policies, ``RUN/probes/<probe>/eval/<cond>/``."""
    points = []
    for path in sorted(root.glob(f"**/{PROBES}/*/eval/*/episodes.jsonl")):
        if SNAPSHOTS in path.relative_to(root).parts:
            continue
        probe, run_dir = path.parents[2].name, path.parents[4]
        try:
            identity = _identity(run_dir / "config.json", path, root)
            if identity is None:
                raise MalformedRun("a probed evaluation needs its run's config.json", path)
            records = _read_records(path)
            if {(r.task, r.probe) for r in records} != {(identity.task, probe)}:
                raise MalformedRun(
                    f"records are not all for task {identity.task!r} under probe {probe!r}", path
                )
        except MalformedRun as err:
            if strict:
                raise
            warnings.append(f"skipped {path.relative_to(root)}: {err}")
            continue
        unique = {(r.seed, r.episode): r for r in records}
        first = records[0]
        points.append(
            ProbePoint(identity, first.policy_id, probe, first.condition, list(unique.values()))
        )
    return points


def _collect_sensitivities(root: Path, warnings: list[str], strict: bool) -> list[Sensitivity]:
    """``RUN/sensitivity.json`` of trained runs."""
    out = []
    for path in sorted(root.glob(f"**/{SENSITIVITY}")):
        try:
            if not (path.parent / "config.json").is_file():
                raise MalformedRun("a sensitivity needs its run's config.json beside it", path)
            identity = _identity(path.parent / "config.json", path, root)
            try:
                d = json.loads(path.read_text())
                out.append(
                    Sensitivity(
                        identity,
                        d["cloud"],
                        d["cloud_se"],
                        float(d["state"]),
                        float(d["state_se"]),
                        d["episodes"],
                    )
                )
            except (OSError, json.JSONDecodeError, KeyError, TypeError, ValueError) as err:
                raise MalformedRun(f"not a sensitivity result ({err!r})", path) from None
        except MalformedRun as err:
            if strict:
                raise
            warnings.append(f"skipped {path.relative_to(root)}: {err}")
    return out


def _collect_invariance(root: Path, warnings: list[str], strict: bool) -> list[InvarianceRow]:
    """``<runs>/invariance.json`` (``equivdp3 check-invariance --out``), where present."""
    path = root / INVARIANCE
    if not path.is_file():
        return []
    try:
        return [
            InvarianceRow(
                r["label"],
                r["encoder"],
                bool(r["config"].get("layernorm", True)),
                int(r["trials"]),
                int(r["num_points"]),
                float(r["rotation"]),
                float(r["translation"]),
                float(r["scale"]),
            )
            for r in json.loads(path.read_text())["results"]
        ]
    except (OSError, json.JSONDecodeError, KeyError, TypeError, ValueError, AttributeError) as e:
        err = MalformedRun(f"not a check-invariance result ({e!r})", path)
        if strict:
            raise err from None
        warnings.append(f"skipped {INVARIANCE}: {err}")
        return []


def _warn_ambiguous(evaluations: list[Evaluation], warnings: list[str]) -> None:
    """Two checkpoints claiming the same training run, or one policy_id under two runs."""
    by_run: dict[tuple, set[str]] = {}
    by_policy: dict[str, set[RunIdentity]] = {}
    for ev in evaluations:
        by_run.setdefault((ev.run.task, ev.run.encoder, ev.run.n_demo, ev.run.seed), set()).add(
            ev.policy_id
        )
        by_policy.setdefault(ev.policy_id, set()).add(ev.run)
    for (task, enc, n, seed), pids in sorted(by_run.items(), key=str):
        if len(pids) > 1 and enc != EXPERT:
            warnings.append(
                f"{task}/{enc}/n{n}/seed{seed} has {len(pids)} policy_ids {sorted(pids)}: "
                "kept as separate replicates (expected one checkpoint per training run)"
            )
    for pid, runs in sorted(by_policy.items()):
        if len(runs) > 1:
            warnings.append(
                f"policy_id {pid!r} appears under {len(runs)} different run configs; "
                "kept apart (policy ids should be unique per checkpoint)"
            )
