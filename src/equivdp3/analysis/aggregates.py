"""Success-rate summaries built from cells: regime aggregates, condition drops, blind gaps.

Regime aggregate (the paper's headline): for an encoder and budgets B (low 5, 10; high
50, 100), the unweighted mean of its cell values over 2 tasks x {ID, OOD} x B, i.e. 8 cells,
over whichever of those cells exist (the missing ones are named). With several training
seeds, the aggregate is also computed per seed over the cells that seed has completely, and
their mean and sample standard deviation are reported.

Drop: ID success minus another condition's success (OOD, or the camera condition, which moves
the camera: a global rigid transform of the cloud, the case an invariant encoder covers).
Fisher's exact test on the pooled counts says whether a drop or gap is more than sampling.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from equivdp3.analysis.cells import CellKey, Cells
from equivdp3.analysis.labels import (
    BLIND,
    HIGH_DATA,
    LOW_DATA,
    is_sighted,
    order_encoders,
)
from equivdp3.analysis.stats import fisher_p, mean, sample_sd
from equivdp3.spec import PAPER_TASKS, SIGHTED_ENCODERS

AGGREGATE_CONDITIONS: tuple[str, ...] = ("id", "ood")


@dataclass
class Aggregate:
    encoder: str
    regime: str  # "low" or "high"
    budgets: tuple[int, ...]
    value: float | None  # unweighted mean of the cells used, percent
    used: list[CellKey] = field(default_factory=list)
    missing: list[CellKey] = field(default_factory=list)
    half_width: float | None = None  # sqrt(sum h_i^2) / m, cells treated as independent
    per_seed: dict[int, float] = field(default_factory=dict)

    @property
    def seed_mean(self) -> float | None:
        return mean(list(self.per_seed.values()))

    @property
    def seed_sd(self) -> float | None:
        return sample_sd(list(self.per_seed.values()))

    @property
    def complete(self) -> bool:
        return not self.missing and bool(self.used)


def expected_cells(encoder: str, budgets: tuple[int, ...]) -> list[CellKey]:
    return [
        CellKey(task, encoder, n, cond)
        for task in PAPER_TASKS
        for n in budgets
        for cond in AGGREGATE_CONDITIONS
    ]


def regime_aggregate(cells: Cells, encoder: str, regime: str) -> Aggregate:
    budgets = {"low": LOW_DATA, "high": HIGH_DATA}[regime]
    expected = expected_cells(encoder, budgets)
    used = [k for k in expected if k in cells]
    missing = [k for k in expected if k not in cells]
    agg = Aggregate(encoder, regime, budgets, None, used, missing)
    if not used:
        return agg
    agg.value = mean([cells[k].pct for k in used])
    agg.half_width = math.sqrt(sum(cells[k].half_width_pct ** 2 for k in used)) / len(used)
    seed_sets = [set(cells[k].seeds) for k in used]
    for seed in sorted(set.intersection(*seed_sets) - {None}):
        agg.per_seed[seed] = mean([cells[k].pct_for_seed(seed) for k in used])
    return agg


def all_aggregates(cells: Cells) -> dict[str, dict[str, Aggregate]]:
    """{encoder: {"low": Aggregate, "high": Aggregate}} for every trained encoder present."""
    encoders = order_encoders({k.encoder for k in cells if k.n_demo is not None})
    return {e: {r: regime_aggregate(cells, e, r) for r in ("low", "high")} for e in encoders}


@dataclass
class Drop:
    task: str
    encoder: str
    n_demo: int
    to_condition: str
    id_pct: float
    to_pct: float
    p_value: float

    @property
    def drop(self) -> float:
        return self.id_pct - self.to_pct


def drops(cells: Cells, to_condition: str) -> list[Drop]:
    """ID -> ``to_condition`` drop for every (task, encoder, budget) having both cells."""
    out = []
    for key, cell in cells.items():
        if key.condition != "id" or key.n_demo is None:
            continue
        other = cells.get(CellKey(key.task, key.encoder, key.n_demo, to_condition))
        if other is None:
            continue
        p = fisher_p(cell.successes, cell.trials, other.successes, other.trials)
        out.append(Drop(key.task, key.encoder, key.n_demo, to_condition, cell.pct, other.pct, p))
    return out


def mean_drop_per_encoder(drop_list: list[Drop]) -> dict[str, tuple[float, int]]:
    """{encoder: (mean drop over its settings, number of settings)}."""
    by: dict[str, list[float]] = {}
    for d in drop_list:
        by.setdefault(d.encoder, []).append(d.drop)
    return {e: (mean(by[e]), len(by[e])) for e in order_encoders(by)}


@dataclass
class BlindGap:
    task: str
    condition: str
    n_demo: int
    encoder: str
    sighted_pct: float
    blind_pct: float
    p_value: float

    @property
    def gap(self) -> float:
        return self.sighted_pct - self.blind_pct


def blind_gaps(cells: Cells) -> list[BlindGap]:
    """Sighted minus blind success for every cell where the blind control was evaluated."""
    out = []
    for key, blind in cells.items():
        if key.encoder != BLIND:
            continue
        for enc in order_encoders(set(SIGHTED_ENCODERS) | {k.encoder for k in cells}):
            if not is_sighted(enc):
                continue
            seen = cells.get(CellKey(key.task, enc, key.n_demo, key.condition))
            if seen is None:
                continue
            p = fisher_p(seen.successes, seen.trials, blind.successes, blind.trials)
            out.append(BlindGap(key.task, key.condition, key.n_demo, enc, seen.pct, blind.pct, p))
    return out
