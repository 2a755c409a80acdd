"""Our numbers beside the paper's, claim by claim.

Each claim carries the paper's statement, the criterion our logs must meet (stated in the
report), what our logs show, and a verdict: ``reproduced`` (our numbers meet the criterion),
``not reproduced`` (they are there and do not), or ``not measured`` (our logs lack the cells).
A verdict computed on only part of the cells the claim needs says so in its evidence.
"""

from __future__ import annotations

from dataclasses import dataclass

from equivdp3.analysis import paper
from equivdp3.analysis.aggregates import AGGREGATE_CONDITIONS, Drop
from equivdp3.analysis.cells import CellKey
from equivdp3.analysis.labels import (
    BLIND,
    HIGH_DATA,
    LATENCY_BUDGET_MS,
    LOW_DATA,
    encoder_label,
    order_encoders,
)
from equivdp3.analysis.results import Results
from equivdp3.analysis.stats import mean, wilson_interval
from equivdp3.analysis.tables import is_sighted
from equivdp3.spec import PAPER_TASKS

REPRODUCED = "reproduced"
NOT_REPRODUCED = "not reproduced"
NOT_MEASURED = "not measured"
OURS = "equivdp3"
SIGNIFICANCE = 0.05


@dataclass
class Claim:
    claim: str
    paper: str
    criterion: str
    ours: str
    verdict: str


def _in_order(d: dict[str, float]) -> dict[str, float]:
    return {e: d[e] for e in order_encoders(d)}


def _sighted_trained(res: Results) -> list[str]:
    return [e for e in res.aggregates if is_sighted(e)]


def _regime_keys(encoder: str, budgets: tuple[int, ...]) -> list[tuple[str, int, str]]:
    return [(t, n, c) for t in PAPER_TASKS for n in budgets for c in AGGREGATE_CONDITIONS]


def _mean_on(res: Results, encoder: str, keys) -> float | None:
    return mean([res.cells[CellKey(t, encoder, n, c)].pct for t, n, c in keys])


def _have(res: Results, encoder: str, key) -> bool:
    t, n, c = key
    return CellKey(t, encoder, n, c) in res.cells


def _regime_means_common(res: Results, budgets) -> tuple[dict[str, float], int]:
    """Each sighted encoder's regime mean over the cells every sighted encoder has."""
    encoders = _sighted_trained(res)
    keys = [k for k in _regime_keys(OURS, budgets) if all(_have(res, e, k) for e in encoders)]
    if not keys or not encoders:
        return {}, 0
    return {e: _mean_on(res, e, keys) for e in encoders}, len(keys)


def _low_data_lead(res: Results) -> Claim:
    paper_txt = (
        f"EquivDP3 {paper.LOW_DATA_AGGREGATE[OURS]} vs best baseline "
        f"{max(v for k, v in paper.LOW_DATA_AGGREGATE.items() if k != OURS)} (margin 14.7)"
    )
    crit = (
        "EquivDP3's low-data (n = 5, 10) mean is above every other sighted encoder's, each pair "
        "compared on the cells both have, by more than the combined aggregate half-width "
        "sqrt(h_a^2 + h_b^2) (a lead within that noise does not count)"
    )
    keys_all = _regime_keys(OURS, LOW_DATA)
    rivals = [e for e in _sighted_trained(res) if e != OURS]
    parts, lead, noisy, measured = [], True, False, False
    for rival in rivals:
        keys = [k for k in keys_all if _have(res, OURS, k) and _have(res, rival, k)]
        if not keys:
            continue
        measured = True
        a, b = _mean_on(res, OURS, keys), _mean_on(res, rival, keys)
        ha = _agg_hw(res, OURS, keys)
        hb = _agg_hw(res, rival, keys)
        lead &= a > b
        noisy |= (a - b) < (ha**2 + hb**2) ** 0.5
        parts.append(f"{encoder_label(rival)} {b:.1f} (vs {a:.1f}, {len(keys)}/8 cells)")
    if not measured:
        return Claim(
            "EquivDP3 leads the low-data aggregate",
            paper_txt,
            crit,
            "no low-data cells shared by EquivDP3 and a baseline",
            NOT_MEASURED,
        )
    ours = "; ".join(parts) + ("; a margin is within noise" if lead and noisy else "")
    return Claim(
        "EquivDP3 leads the low-data aggregate",
        paper_txt,
        crit,
        ours,
        REPRODUCED if lead and not noisy else NOT_REPRODUCED,
    )


def _agg_hw(res: Results, encoder: str, keys) -> float:
    hs = [res.cells[CellKey(t, encoder, n, c)].half_width_pct for t, n, c in keys]
    return (sum(h * h for h in hs)) ** 0.5 / len(hs)


def _converge(res: Results) -> Claim:
    paper_txt = "high-data (50, 100) aggregates 74.3-85.2 (range 10.9) vs low-data 38.2-67.1"
    crit = (
        "over the cells all sighted encoders share, the range of their high-data means is at "
        "most 12 points and (when the low-data regime is measured) below the low-data range"
    )
    high, n_high = _regime_means_common(res, HIGH_DATA)
    low, n_low = _regime_means_common(res, LOW_DATA)
    if len(high) < 2:
        return Claim(
            "all encoders converge at 50-100 demos",
            paper_txt,
            crit,
            "fewer than two sighted encoders with shared high-data cells",
            NOT_MEASURED,
        )
    hr = max(high.values()) - min(high.values())
    ok = hr <= 12.0
    ours = f"high-data range {hr:.1f} over {len(high)} encoders, {n_high}/8 shared cells"
    if len(low) >= 2:
        lr = max(low.values()) - min(low.values())
        ok &= hr < lr
        ours += f"; low-data range {lr:.1f} ({n_low}/8 cells)"
    return Claim(
        "all encoders converge at 50-100 demos",
        paper_txt,
        crit,
        ours,
        REPRODUCED if ok else NOT_REPRODUCED,
    )


def _blind(res: Results, budgets: tuple[int, ...], significant: bool) -> Claim:
    task, cond = "pick_place", "id"
    gaps = {
        g.n_demo: g
        for g in res.blind
        if g.task == task and g.condition == cond and g.encoder == OURS and g.n_demo in budgets
    }
    ns = ", ".join(str(n) for n in budgets)
    if significant:
        name = f"blind gap significant at n={ns} on Task 2 (ID)"
        paper_txt = "+29 (60 vs 31) and +21 (99 vs 78), Fisher p < 1e-4 each"
        crit = f"EquivDP3 above Blind with Fisher p < {SIGNIFICANCE} at every one of n = {ns}"
    else:
        name = f"no blind gap at n={ns} on Task 2 (ID): a ceiling"
        paper_txt = "-2 (90 vs 92, p = 0.81) and +2 (96 vs 94, p = 0.75)"
        crit = f"Fisher p >= {SIGNIFICANCE} at every one of n = {ns}"
    if not gaps:
        return Claim(
            name, paper_txt, crit, "no Task 2 ID cells for both EquivDP3 and Blind", NOT_MEASURED
        )
    ours = "; ".join(
        f"n={n}: {g.sighted_pct:.0f} vs {g.blind_pct:.0f} ({g.gap:+.0f}, p = {g.p_value:.2g})"
        for n, g in sorted(gaps.items())
    )
    if significant:
        ok = all(g.gap > 0 and g.p_value < SIGNIFICANCE for g in gaps.values())
    else:
        ok = all(g.p_value >= SIGNIFICANCE for g in gaps.values())
    if len(gaps) < len(budgets):
        ours += f" (only n = {', '.join(str(n) for n in sorted(gaps))} measured)"
    return Claim(name, paper_txt, crit, ours, REPRODUCED if ok else NOT_REPRODUCED)


def _latency_claims(res: Results) -> list[Claim]:
    lat = res.latency
    out = []
    paper_txt = f"EquivDP3 52.2 ms vs PointNet 51.4 ms: +{paper.LATENCY_OVERHEAD_MS} ms"
    name = "encoder latency overhead < 1 ms"
    crit = "median per-chunk latency (num_envs = 1) of EquivDP3 minus PointNet's below 1 ms"
    if OURS in lat and "pointnet" in lat:
        d = lat[OURS].median_ms - lat["pointnet"].median_ms
        out.append(
            Claim(
                name,
                paper_txt,
                crit,
                f"{lat[OURS].median_ms:.1f} - {lat['pointnet'].median_ms:.1f} = {d:+.2f} ms",
                REPRODUCED if d < 1.0 else NOT_REPRODUCED,
            )
        )
        frac = d / lat[OURS].median_ms
        out.append(
            Claim(
                "the encoder is not the slow part of a chunk",
                "the 10-step DDIM chain dominates; the encoder is negligible next to the backbone",
                "EquivDP3's overhead over PointNet is under 5% of EquivDP3's median chunk latency",
                f"overhead {100 * frac:+.1f}% of {lat[OURS].median_ms:.1f} ms",
                REPRODUCED if frac < 0.05 else NOT_REPRODUCED,
            )
        )
    else:
        for nm in (name, "the encoder is not the slow part of a chunk"):
            out.append(
                Claim(
                    nm,
                    paper_txt,
                    crit,
                    "no single-environment latency for EquivDP3 and PointNet",
                    NOT_MEASURED,
                )
            )
    name = "every encoder within the 160 ms chunk budget"
    crit = f"every encoder's median per-chunk latency below {LATENCY_BUDGET_MS:.0f} ms"
    sighted = {e: v for e, v in lat.items() if is_sighted(e)}
    if sighted:
        worst = max(sighted.values(), key=lambda v: v.median_ms)
        ok = worst.median_ms < LATENCY_BUDGET_MS
        out.append(
            Claim(
                name,
                "52-75 ms medians (GPU)",
                crit,
                f"slowest {encoder_label(worst.encoder)} {worst.median_ms:.1f} ms",
                REPRODUCED if ok else NOT_REPRODUCED,
            )
        )
    else:
        out.append(Claim(name, "52-75 ms medians (GPU)", crit, "no latency logged", NOT_MEASURED))
    return out


def _drop_compare(drops: list[Drop], rival: str) -> tuple[float, float, int] | None:
    ours = {(d.task, d.n_demo): d.drop for d in drops if d.encoder == OURS}
    theirs = {(d.task, d.n_demo): d.drop for d in drops if d.encoder == rival}
    common = sorted(set(ours) & set(theirs))
    if not common:
        return None
    return mean([ours[k] for k in common]), mean([theirs[k] for k in common]), len(common)


def _camera(res: Results) -> Claim:
    name = "camera-condition drop of EquivDP3 smaller than PointNet's"
    paper_txt = "not measured in the paper (proposed as future work; predicted by invariance)"
    crit = (
        "mean ID - camera success drop over the (task, n_demo) settings both have is "
        "smaller for EquivDP3 than for PointNet"
    )
    cmp_ = _drop_compare(res.camera_drops, "pointnet")
    if cmp_ is None:
        return Claim(name, paper_txt, crit, "no camera-condition cells for both", NOT_MEASURED)
    a, b, n = cmp_
    return Claim(
        name,
        paper_txt,
        crit,
        f"EquivDP3 {a:+.1f} vs PointNet {b:+.1f} points ({n} settings)",
        REPRODUCED if a < b else NOT_REPRODUCED,
    )


def _ood_drop_t1(res: Results) -> Claim:
    name = "EquivDP3 has the smallest ID -> OOD drop on Task 1 at n=100"
    paper_txt = "12 vs 15 (PointNet+Aug), 22 (PCT), 27 (PointNet), 29 (DGCNN)"
    crit = "EquivDP3's drop is the smallest among the sighted encoders evaluated there"
    ds = {
        d.encoder: d.drop
        for d in res.ood_drops
        if d.task == "loco_manip" and d.n_demo == 100 and is_sighted(d.encoder)
    }
    if OURS not in ds or len(ds) < 2:
        return Claim(name, paper_txt, crit, "Task 1 n=100 ID/OOD cells missing", NOT_MEASURED)
    ours = ", ".join(f"{encoder_label(e)} {v:.0f}" for e, v in ds.items())
    ok = all(ds[OURS] < v for e, v in ds.items() if e != OURS)
    return Claim(name, paper_txt, crit, ours, REPRODUCED if ok else NOT_REPRODUCED)


def _subgoal_claims(res: Results) -> list[Claim]:
    rates = {
        k.encoder: v
        for k, v in res.subgoals.items()
        if k.task == "loco_manip"
        and k.n_demo == 5
        and k.condition == "id"
        and is_sighted(k.encoder)
    }
    out = []
    name = "every encoder completes the approach (SG1) at n=5, Task 1 ID"
    crit = "SG1 reached on at least 95% of episodes for every sighted encoder"
    sg1 = _in_order({e: r.get("sg1") for e, r in rates.items() if r.get("sg1") is not None})
    if sg1:
        out.append(
            Claim(
                name,
                "SG1 = 100% for all five",
                crit,
                ", ".join(f"{encoder_label(e)} {v:.0f}" for e, v in sg1.items()),
                REPRODUCED if min(sg1.values()) >= 95 else NOT_REPRODUCED,
            )
        )
    else:
        out.append(
            Claim(name, "SG1 = 100% for all five", crit, "no Task 1 n=5 ID subgoals", NOT_MEASURED)
        )
    name = "the spread opens at the lift: EquivDP3 has the highest SG2 at n=5, Task 1 ID"
    crit = "EquivDP3's SG2 rate above every other sighted encoder's"
    sg2 = _in_order({e: r.get("sg2") for e, r in rates.items() if r.get("sg2") is not None})
    if OURS in sg2 and len(sg2) >= 2:
        ok = all(sg2[OURS] > v for e, v in sg2.items() if e != OURS)
        out.append(
            Claim(
                name,
                "90 vs 77, 42, 32, 18",
                crit,
                ", ".join(f"{encoder_label(e)} {v:.0f}" for e, v in sg2.items()),
                REPRODUCED if ok else NOT_REPRODUCED,
            )
        )
    else:
        out.append(
            Claim(name, "90 vs 77, 42, 32, 18", crit, "SG2 not logged for the cells", NOT_MEASURED)
        )
    return out


def _matched(res: Results) -> Claim:
    name = "at matched success no encoder wins by moving faster"
    lo, hi = paper.MATCHED_LENGTH_RANGE_TASK1_N100_ID
    paper_txt = f"Task 1 n=100 ID: mean length {lo}-{hi} steps at 97-100% success"
    crit = (
        f"in every setting where all sighted encoders' success lies within "
        f"{res.match_tolerance:.0f} points, the range of their mean successful-episode "
        "lengths is at most 10% of its mean"
    )
    if not res.matched:
        return Claim(name, paper_txt, crit, "no matched-success setting in our logs", NOT_MEASURED)
    parts, ok = [], True
    for m in res.matched:
        vals = [r.mean_success_length for r in m.rows if r.mean_success_length is not None]
        if len(vals) < 2:
            continue
        spread = (max(vals) - min(vals)) / mean(vals)
        ok &= spread <= 0.10
        parts.append(
            f"{m.task} n={m.n_demo} {m.condition}: {min(vals):.0f}-{max(vals):.0f} "
            f"steps ({100 * spread:.0f}%)"
        )
    if not parts:
        return Claim(name, paper_txt, crit, "matched settings have too few successes", NOT_MEASURED)
    return Claim(name, paper_txt, crit, "; ".join(parts), REPRODUCED if ok else NOT_REPRODUCED)


def _params(res: Results) -> Claim:
    name = "EquivDP3's encoder is neither the largest nor the smallest"
    paper_txt = "127k vs 76k (PointNet), 117k (DGCNN), 282k (PCT)"
    crit = "EquivDP3's parameter count (config.json) strictly between the min and max"
    counts = _in_order(
        {e: v[0] for e, v in res.parameters.items() if is_sighted(e) and len(v) == 1}
    )
    if OURS not in counts or len(counts) < 3:
        return Claim(
            name,
            paper_txt,
            crit,
            "fewer than three sighted encoders with an encoder_parameters count in config.json",
            NOT_MEASURED,
        )
    others = [v for e, v in counts.items() if e != OURS]
    ok = min(others) < counts[OURS] < max(others)
    ours = ", ".join(f"{encoder_label(e)} {v / 1000:.0f}k" for e, v in counts.items())
    return Claim(name, paper_txt, crit, ours, REPRODUCED if ok else NOT_REPRODUCED)


def claims(res: Results) -> list[Claim]:
    return [
        _low_data_lead(res),
        _converge(res),
        _blind(res, LOW_DATA, significant=True),
        _blind(res, HIGH_DATA, significant=False),
        *_latency_claims(res),
        _camera(res),
        _ood_drop_t1(res),
        *_subgoal_claims(res),
        _matched(res),
        _params(res),
    ]


@dataclass
class CellComparison:
    key: CellKey
    paper_pct: float
    paper_hw: float
    ours_pct: float | None
    ours_hw: float | None
    inside: bool | None  # paper's p inside our 95% Wilson interval (pooled episodes)


def cell_comparison(res: Results) -> list[CellComparison]:
    out = []
    for (task, enc, n, cond), (p, h) in paper.MAIN_RESULTS.items():
        cell = res.cells.get(CellKey(task, enc, n, cond))
        if cell is None:
            out.append(CellComparison(CellKey(task, enc, n, cond), p, h, None, None, None))
            continue
        lo, hi = wilson_interval(cell.successes, cell.trials)
        out.append(
            CellComparison(cell.key, p, h, cell.pct, cell.half_width_pct, 100 * lo <= p <= 100 * hi)
        )
    return out


def blind_comparison(res: Results) -> list[tuple[str, int, float, float | None]]:
    """(condition, n, paper blind %, our blind % or None) for Task 2."""
    out = []
    for (cond, n), p in paper.BLIND_TASK2.items():
        cell = res.cells.get(CellKey("pick_place", BLIND, n, cond))
        out.append((cond, n, p, cell.pct if cell else None))
    return out
