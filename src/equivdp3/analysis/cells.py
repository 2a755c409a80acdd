"""Cells of the results grid: (task, encoder, n_demo, condition), one evaluation per training run.

A cell with one training run reports that run's pooled success p and the Wilson half-width of
its pooled counts, exactly as the paper's table. With several training runs (seeds) the cell's
value is the unweighted mean of the runs' success rates, its spread the sample standard
deviation across runs, and its Wilson half-width that of all episodes pooled; comparisons use
``noise_pct``, which adds the between-seed spread to it.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from equivdp3.analysis.collect import Collection, Evaluation
from equivdp3.analysis.stats import mean, sample_sd, wilson_half_width
from equivdp3.records import EpisodeRecord


@dataclass(frozen=True, order=True)
class CellKey:
    task: str
    encoder: str
    n_demo: int | None
    condition: str


@dataclass
class Cell:
    key: CellKey
    evaluations: list[Evaluation] = field(default_factory=list)

    @property
    def replicates(self) -> int:
        return len(self.evaluations)

    @property
    def seeds(self) -> list[int | None]:
        return [ev.run.seed for ev in self.evaluations]

    @property
    def per_run_pct(self) -> list[float]:
        return [ev.success_pct for ev in self.evaluations]

    @property
    def pct(self) -> float:
        return mean(self.per_run_pct)

    @property
    def successes(self) -> int:
        return sum(ev.successes for ev in self.evaluations)

    @property
    def trials(self) -> int:
        return sum(ev.trials for ev in self.evaluations)

    @property
    def half_width_pct(self) -> float:
        return 100.0 * wilson_half_width(self.successes, self.trials)

    @property
    def sd_pct(self) -> float | None:
        return sample_sd(self.per_run_pct)

    @property
    def noise_pct(self) -> float:
        """The cell's 95 % half-width for comparisons: the pooled Wilson half-width, widened
        by the between-seed spread (1.96 sd / sqrt(runs)) where several runs trained it."""
        sd = self.sd_pct
        if sd is None:
            return self.half_width_pct
        return (self.half_width_pct**2 + (1.96 * sd / self.replicates**0.5) ** 2) ** 0.5

    @property
    def records(self) -> list[EpisodeRecord]:
        return [r for ev in self.evaluations for r in ev.records]

    def pct_for_seed(self, seed: int | None) -> float | None:
        vals = [ev.success_pct for ev in self.evaluations if ev.run.seed == seed]
        return mean(vals)


Cells = dict[CellKey, Cell]


def build_cells(collection: Collection) -> Cells:
    cells: Cells = {}
    for ev in collection.evaluations:
        key = CellKey(ev.run.task, ev.run.encoder, ev.run.n_demo, ev.condition)
        cells.setdefault(key, Cell(key)).evaluations.append(ev)
    for cell in cells.values():
        cell.evaluations.sort(key=lambda e: (e.run.seed is None, e.run.seed, e.policy_id))
    return dict(sorted(cells.items(), key=lambda kv: str(kv[0])))


def encoders_in(cells: Cells) -> set[str]:
    return {k.encoder for k in cells}


def budgets_in(cells: Cells) -> list[int]:
    return sorted({k.n_demo for k in cells if k.n_demo is not None})
