"""Every number the report shows, computed once from a :class:`Collection` of run logs."""

from __future__ import annotations

from dataclasses import dataclass

from equivdp3.analysis.aggregates import (
    Aggregate,
    BlindGap,
    Drop,
    all_aggregates,
    blind_gaps,
    drops,
)
from equivdp3.analysis.behaviour import (
    Latency,
    LengthStats,
    MatchedSetting,
    encoder_parameters,
    latencies,
    length_stats,
    matched_success,
    subgoal_rates,
)
from equivdp3.analysis.cells import CellKey, Cells, build_cells
from equivdp3.analysis.collect import Collection


@dataclass
class Results:
    collection: Collection
    cells: Cells
    aggregates: dict[str, dict[str, Aggregate]]
    ood_drops: list[Drop]
    camera_drops: list[Drop]
    blind: list[BlindGap]
    subgoals: dict[CellKey, dict[str, float | None]]
    latency: dict[str, Latency]
    parameters: dict[str, list[int]]
    lengths: dict[CellKey, LengthStats]
    matched: list[MatchedSetting]
    match_tolerance: float


def compute_results(collection: Collection, match_tolerance: float = 5.0) -> Results:
    cells = build_cells(collection)
    return Results(
        collection=collection,
        cells=cells,
        aggregates=all_aggregates(cells),
        ood_drops=drops(cells, "ood"),
        camera_drops=drops(cells, "camera"),
        blind=blind_gaps(cells),
        subgoals=subgoal_rates(cells),
        latency=latencies(collection),
        parameters=encoder_parameters(collection),
        lengths=length_stats(cells),
        matched=matched_success(cells, match_tolerance),
        match_tolerance=match_tolerance,
    )
