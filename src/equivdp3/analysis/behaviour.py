"""What the episodes did besides succeed: subgoal rates, planner latency, episode length.

- Subgoal rate: fraction of a cell's episodes whose record reached the subgoal (step not None),
  over the episodes that logged it.
- Latency: median per-chunk planner latency from single-environment episodes only
  (``num_envs == 1``); batched runners log the batch cost divided by the number of
  environments, which would make a batched encoder look cheaper than it is.
- Episode length: successes end on completion and failures run on, so mean length mostly
  restates success; it says something about speed only between encoders at matched success
  (success rates within ``tolerance`` points in one task/condition/budget setting), and the
  length of successful episodes alone is the fairer measure there.
"""

from __future__ import annotations

from dataclasses import dataclass

from equivdp3.analysis.cells import CellKey, Cells
from equivdp3.analysis.collect import Collection
from equivdp3.analysis.labels import SUBGOALS, is_sighted, order_encoders
from equivdp3.analysis.stats import mean, median, quantile, sample_sd


def subgoal_names(task: str, cells: Cells) -> list[str]:
    """The task's canonical subgoals, then any other names the records carry."""
    canonical = SUBGOALS.get(task, ())
    seen = {n for k, c in cells.items() if k.task == task for r in c.records for n in r.subgoals}
    return list(canonical) + sorted(seen - set(canonical))


def subgoal_rates(cells: Cells) -> dict[CellKey, dict[str, float | None]]:
    """{cell: {subgoal: percent reached, or None when no record logged it}}."""
    out = {}
    names = {task: subgoal_names(task, cells) for task in {k.task for k in cells}}
    for key, cell in cells.items():
        rates: dict[str, float | None] = {}
        for name in names[key.task]:
            logged = [r for r in cell.records if name in r.subgoals]
            rates[name] = (
                100.0 * sum(1 for r in logged if r.subgoals[name] is not None) / len(logged)
                if logged
                else None
            )
        out[key] = rates
    return out


@dataclass
class Latency:
    encoder: str
    median_ms: float
    p10_ms: float
    p90_ms: float
    chunks: int
    episodes: int
    excluded_episodes: int  # episodes from multi-environment runs, not used
    ci_ms: float  # 95 % half-width of the median: 1.57 IQR / sqrt(chunks) (McGill's notch)
    presets: tuple[str, ...]  # the planner presets the chunks came from


def latencies(collection: Collection) -> dict[str, Latency]:
    """Per encoder, over every single-environment episode of every task and condition."""
    chunks: dict[str, list[float]] = {}
    episodes: dict[str, int] = {}
    excluded: dict[str, int] = {}
    presets: dict[str, set[str]] = {}
    for ev in collection.evaluations:
        enc = ev.run.encoder
        for r in ev.records:
            if r.num_envs != 1:
                excluded[enc] = excluded.get(enc, 0) + 1
                continue
            if r.chunk_latency_ms:
                chunks.setdefault(enc, []).extend(float(x) for x in r.chunk_latency_ms)
                episodes[enc] = episodes.get(enc, 0) + 1
                presets.setdefault(enc, set()).add(ev.run.preset or "unknown")
    out = {}
    for enc in order_encoders(chunks):
        vals = chunks[enc]
        iqr = quantile(vals, 0.75) - quantile(vals, 0.25)
        out[enc] = Latency(
            enc,
            median(vals),
            quantile(vals, 0.1),
            quantile(vals, 0.9),
            len(vals),
            episodes[enc],
            excluded.get(enc, 0),
            1.57 * iqr / len(vals) ** 0.5,
            tuple(sorted(presets[enc])),
        )
    return out


def encoder_parameters(collection: Collection) -> dict[str, list[int]]:
    """{encoder: sorted distinct parameter counts its config.json files declare}."""
    out: dict[str, set[int]] = {}
    for ev in collection.evaluations:
        if ev.run.encoder_parameters is not None:
            out.setdefault(ev.run.encoder, set()).add(ev.run.encoder_parameters)
    return {e: sorted(out[e]) for e in order_encoders(out)}


@dataclass
class LengthStats:
    key: CellKey
    success_pct: float
    mean_length: float
    sd_length: float | None
    mean_success_length: float | None  # None when no episode succeeded
    sd_success_length: float | None
    mean_failure_length: float | None
    successes: int
    trials: int


def length_stats(cells: Cells) -> dict[CellKey, LengthStats]:
    out = {}
    for key, cell in cells.items():
        all_len = [float(r.length) for r in cell.records]
        ok = [float(r.length) for r in cell.records if r.success]
        bad = [float(r.length) for r in cell.records if not r.success]
        out[key] = LengthStats(
            key,
            cell.pct,
            mean(all_len),
            sample_sd(all_len),
            mean(ok),
            sample_sd(ok),
            mean(bad),
            len(ok),
            len(all_len),
        )
    return out


@dataclass
class MatchedSetting:
    task: str
    condition: str
    n_demo: int
    success_range: tuple[float, float]
    rows: list[LengthStats]

    @property
    def success_length_range(self) -> tuple[float, float] | None:
        vals = [r.mean_success_length for r in self.rows if r.mean_success_length is not None]
        return (min(vals), max(vals)) if vals else None


def matched_success(cells: Cells, tolerance: float = 5.0) -> list[MatchedSetting]:
    """Settings where at least two sighted encoders' success lies within ``tolerance`` points.

    Only settings where every evaluated sighted encoder is within the band count, so the
    comparison is between all of them, as in the paper (Task 1, n = 100, ID: 97-100%).
    """
    stats = length_stats(cells)
    groups: dict[tuple, list[LengthStats]] = {}
    for key, st in stats.items():
        if key.n_demo is None or not is_sighted(key.encoder):
            continue
        groups.setdefault((key.task, key.condition, key.n_demo), []).append(st)
    out = []
    for (task, cond, n), rows in sorted(groups.items()):
        if len(rows) < 2:
            continue
        lo = min(r.success_pct for r in rows)
        hi = max(r.success_pct for r in rows)
        if hi - lo <= tolerance:
            order = order_encoders(r.key.encoder for r in rows)
            rows = sorted(rows, key=lambda r: order.index(r.key.encoder))
            out.append(MatchedSetting(task, cond, n, (lo, hi), rows))
    return out
