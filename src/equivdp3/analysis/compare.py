"""Our numbers beside the paper's, claim by claim, judged by one rule.

Every claim is turned into effects, each a measured quantity in the paper's direction with
its 95 % interval (success rates: the cells' Wilson half-widths, widened by the spread
between training seeds where a cell has several, combined in quadrature; latencies: the
medians' notches; parameter counts: exact). Then:

- a claim that something is larger (better, faster, above a threshold) is ``reproduced``
  when every effect's interval lies above zero, ``contradicted`` when any lies below zero,
  ``inconclusive`` otherwise; the evidence prints the smallest effect the data could have
  shown (the interval's half-width, the minimum detectable effect at this episode count);
- a claim of no difference is ``reproduced`` only when every difference's interval lies
  inside the stated margin, ``contradicted`` when one lies wholly outside it, and
  ``inconclusive`` otherwise: too few episodes cannot "reproduce" a null result;
- ``not measured`` when our logs lack the cells. Latency claims are judged only on
  latencies from ``paper``-preset planners, the sizes the paper's claims are about.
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
    is_sighted,
    order_encoders,
)
from equivdp3.analysis.results import Results
from equivdp3.analysis.stats import mean, wilson_interval
from equivdp3.spec import PAPER_TASKS

REPRODUCED = "reproduced"
CONTRADICTED = "contradicted"
INCONCLUSIVE = "inconclusive"
NOT_MEASURED = "not measured"
VERDICTS = (REPRODUCED, CONTRADICTED, INCONCLUSIVE, NOT_MEASURED)
OURS = "equivdp3"
CONVERGE_MARGIN = 12.0  # points: the paper's high-data range is 10.9
NO_BLIND_GAP_MARGIN = 10.0  # points: the paper's high-data blind gaps are -2 and +2
SG1_THRESHOLD = 90.0  # percent: the paper's 100 %, less what 50 episodes can resolve
MATCHED_LENGTH_MARGIN = 0.10  # of the mean successful-episode length
LATENCY_PRESET = "paper"

Interval = tuple[float, float]  # (low, high) of an effect, 95 %


def around(value: float, noise: float) -> Interval:
    return (value - noise, value + noise)


def directional(effects: list[Interval]) -> str:
    """The rule for "larger" claims: each effect's interval, in the paper's direction."""
    if not effects:
        return NOT_MEASURED
    if any(hi < 0 for _, hi in effects):
        return CONTRADICTED
    if all(lo > 0 for lo, _ in effects):
        return REPRODUCED
    return INCONCLUSIVE


def equivalent(differences: list[Interval], margin: float) -> str:
    """The rule for "no difference" claims: each difference's interval against +-margin."""
    if not differences:
        return NOT_MEASURED
    if any(lo > margin or hi < -margin for lo, hi in differences):
        return CONTRADICTED
    if all(-margin <= lo and hi <= margin for lo, hi in differences):
        return REPRODUCED
    return INCONCLUSIVE


def _detectable(noises: list[float], unit: str = "points") -> str:
    return f"; detectable here: effects beyond {max(noises):.1f} {unit}"


@dataclass
class Claim:
    claim: str
    paper: str
    criterion: str
    ours: str
    verdict: str


def _in_order(d: dict) -> dict:
    return {e: d[e] for e in order_encoders(d)}


def _sighted_trained(res: Results) -> list[str]:
    return [e for e in res.aggregates if is_sighted(e)]


def _regime_keys(budgets: tuple[int, ...]) -> list[tuple[str, int, str]]:
    return [(t, n, c) for t in PAPER_TASKS for n in budgets for c in AGGREGATE_CONDITIONS]


def _cell(res: Results, encoder: str, key):
    t, n, c = key
    return res.cells.get(CellKey(t, encoder, n, c))


def _have(res: Results, encoder: str, key) -> bool:
    return _cell(res, encoder, key) is not None


def _regime(res: Results, encoder: str, keys) -> tuple[float, float]:
    """Mean success over ``keys`` and its 95 % half-width."""
    cells = [_cell(res, encoder, k) for k in keys]
    noise = sum(c.noise_pct**2 for c in cells) ** 0.5 / len(cells)
    return mean([c.pct for c in cells]), noise


def _low_data_lead(res: Results) -> Claim:
    name = "EquivDP3 leads the low-data aggregate"
    paper_txt = (
        f"EquivDP3 {paper.LOW_DATA_AGGREGATE[OURS]} vs best baseline "
        f"{max(v for k, v in paper.LOW_DATA_AGGREGATE.items() if k != OURS)} (margin 14.7)"
    )
    crit = (
        "EquivDP3's low-data (n = 5, 10) mean above every other sighted encoder's, each pair "
        "on the cells both have, beyond the pair's combined 95 % noise"
    )
    keys_all = _regime_keys(LOW_DATA)
    parts, effects, noises = [], [], []
    for rival in (e for e in _sighted_trained(res) if e != OURS):
        keys = [k for k in keys_all if _have(res, OURS, k) and _have(res, rival, k)]
        if not keys:
            continue
        (a, ha), (b, hb) = _regime(res, OURS, keys), _regime(res, rival, keys)
        noise = (ha**2 + hb**2) ** 0.5
        effects.append(around(a - b, noise))
        noises.append(noise)
        parts.append(
            f"{encoder_label(rival)} {b:.1f} (vs {a:.1f}: {a - b:+.1f} +- {noise:.1f}, "
            f"{len(keys)}/8 cells)"
        )
    if not effects:
        return Claim(
            name,
            paper_txt,
            crit,
            "no low-data cells shared by EquivDP3 and a baseline",
            NOT_MEASURED,
        )
    ours = "; ".join(parts) + _detectable(noises)
    return Claim(name, paper_txt, crit, ours, directional(effects))


def _converge(res: Results) -> Claim:
    name = "all encoders converge at 50-100 demos"
    paper_txt = "high-data (50, 100) aggregates 74.3-85.2 (range 10.9) vs low-data 38.2-67.1"
    crit = (
        "every pair of sighted encoders' high-data means, on the cells all share, differs by "
        f"less than {CONVERGE_MARGIN:.0f} points with 95 % confidence"
    )
    encoders = _sighted_trained(res)
    keys = [k for k in _regime_keys(HIGH_DATA) if all(_have(res, e, k) for e in encoders)]
    if len(encoders) < 2 or not keys:
        return Claim(
            name,
            paper_txt,
            crit,
            "fewer than two sighted encoders with shared high-data cells",
            NOT_MEASURED,
        )
    means = {e: _regime(res, e, keys) for e in encoders}
    diffs = []
    for i, a in enumerate(encoders):
        for b in encoders[i + 1 :]:
            diffs.append(
                around(means[a][0] - means[b][0], (means[a][1] ** 2 + means[b][1] ** 2) ** 0.5)
            )
    values = [m for m, _ in means.values()]
    ours = (
        f"high-data range {max(values) - min(values):.1f} over {len(encoders)} encoders, "
        f"{len(keys)}/8 shared cells; widest pair interval "
        f"[{min(lo for lo, _ in diffs):.1f}, {max(hi for _, hi in diffs):.1f}]"
    )
    return Claim(name, paper_txt, crit, ours, equivalent(diffs, CONVERGE_MARGIN))


def _blind(res: Results, budgets: tuple[int, ...], gap: bool) -> Claim:
    task, cond = "pick_place", "id"
    gaps = {
        g.n_demo: g
        for g in res.blind
        if g.task == task and g.condition == cond and g.encoder == OURS and g.n_demo in budgets
    }
    ns = ", ".join(str(n) for n in budgets)
    if gap:
        name = f"blind gap significant at n={ns} on Task 2 (ID)"
        paper_txt = "+29 (60 vs 31) and +21 (99 vs 78), Fisher p < 1e-4 each"
        crit = f"EquivDP3 above Blind beyond their combined 95 % noise at every one of n = {ns}"
    else:
        name = f"no blind gap at n={ns} on Task 2 (ID): a ceiling"
        paper_txt = "-2 (90 vs 92, p = 0.81) and +2 (96 vs 94, p = 0.75)"
        crit = (
            f"EquivDP3 - Blind within +-{NO_BLIND_GAP_MARGIN:.0f} points with 95 % confidence "
            f"at every one of n = {ns}"
        )
    if not gaps:
        return Claim(
            name, paper_txt, crit, "no Task 2 ID cells for both EquivDP3 and Blind", NOT_MEASURED
        )
    intervals, noises, parts = [], [], []
    for n, g in sorted(gaps.items()):
        noise = (
            res.cells[CellKey(task, OURS, n, cond)].noise_pct ** 2
            + res.cells[CellKey(task, BLIND, n, cond)].noise_pct ** 2
        ) ** 0.5
        intervals.append(around(g.gap, noise))
        noises.append(noise)
        parts.append(
            f"n={n}: {g.sighted_pct:.0f} vs {g.blind_pct:.0f} ({g.gap:+.0f} +- {noise:.0f})"
        )
    ours = "; ".join(parts)
    if len(gaps) < len(budgets):
        ours += f" (only n = {', '.join(str(n) for n in sorted(gaps))} measured)"
    if gap:
        return Claim(name, paper_txt, crit, ours + _detectable(noises), directional(intervals))
    return Claim(name, paper_txt, crit, ours, equivalent(intervals, NO_BLIND_GAP_MARGIN))


def _latency_claims(res: Results) -> list[Claim]:
    lat = {e: v for e, v in res.latency.items() if v.presets == (LATENCY_PRESET,)}
    planners = [v for e, v in res.latency.items() if is_sighted(e)]
    other = sorted({p for v in planners for p in v.presets} - {LATENCY_PRESET})
    absent = f"no single-environment latency from {LATENCY_PRESET}-preset planners" + (
        f" (only {', '.join(other)} preset)" if other else ""
    )
    out = []
    overhead = "encoder latency overhead < 1 ms"
    slow = "the encoder is not the slow part of a chunk"
    paper_txt = f"EquivDP3 52.2 ms vs PointNet 51.4 ms: +{paper.LATENCY_OVERHEAD_MS} ms"
    slow_paper = "the 10-step DDIM chain dominates; the encoder is negligible next to the backbone"
    crit = "median chunk latency (num_envs = 1) of EquivDP3 minus PointNet's below 1 ms, 95 %"
    slow_crit = "EquivDP3's overhead over PointNet below 5 % of its median chunk latency, 95 %"
    if OURS in lat and "pointnet" in lat:
        a, b = lat[OURS], lat["pointnet"]
        d, noise = a.median_ms - b.median_ms, (a.ci_ms**2 + b.ci_ms**2) ** 0.5
        evidence = f"{a.median_ms:.1f} - {b.median_ms:.1f} = {d:+.2f} +- {noise:.2f} ms"
        out.append(
            Claim(overhead, paper_txt, crit, evidence, directional([around(1.0 - d, noise)]))
        )
        share = f"overhead {100 * d / a.median_ms:+.1f} % of {a.median_ms:.1f} ms"
        verdict = directional([around(0.05 * a.median_ms - d, noise)])
        out.append(Claim(slow, slow_paper, slow_crit, share, verdict))
    else:
        out.append(Claim(overhead, paper_txt, crit, absent, NOT_MEASURED))
        out.append(Claim(slow, slow_paper, slow_crit, absent, NOT_MEASURED))
    name = "every encoder within the 160 ms chunk budget"
    crit = f"every sighted encoder's median chunk latency below {LATENCY_BUDGET_MS:.0f} ms, 95 %"
    sighted = {e: v for e, v in lat.items() if is_sighted(e)}
    if not sighted:
        return [*out, Claim(name, "52-75 ms medians (GPU)", crit, absent, NOT_MEASURED)]
    worst = max(sighted.values(), key=lambda v: v.median_ms)
    effects = [around(LATENCY_BUDGET_MS - v.median_ms, v.ci_ms) for v in sighted.values()]
    evidence = (
        f"slowest {encoder_label(worst.encoder)} {worst.median_ms:.1f} +- {worst.ci_ms:.1f} ms"
    )
    return [*out, Claim(name, "52-75 ms medians (GPU)", crit, evidence, directional(effects))]


def _drop_noise(res: Results, d: Drop) -> float:
    a = res.cells[CellKey(d.task, d.encoder, d.n_demo, "id")].noise_pct
    b = res.cells[CellKey(d.task, d.encoder, d.n_demo, d.to_condition)].noise_pct
    return (a**2 + b**2) ** 0.5


def _camera(res: Results) -> Claim:
    name = "camera-condition drop of EquivDP3 smaller than PointNet's"
    paper_txt = "not measured in the paper (proposed as future work; predicted by invariance)"
    crit = (
        "PointNet's mean ID - camera drop minus EquivDP3's, over the (task, n_demo) settings "
        "both have, above zero beyond the combined 95 % noise"
    )
    ours = {(d.task, d.n_demo): d for d in res.camera_drops if d.encoder == OURS}
    theirs = {(d.task, d.n_demo): d for d in res.camera_drops if d.encoder == "pointnet"}
    common = sorted(set(ours) & set(theirs))
    if not common:
        return Claim(name, paper_txt, crit, "no camera-condition cells for both", NOT_MEASURED)
    a = mean([ours[k].drop for k in common])
    b = mean([theirs[k].drop for k in common])
    squares = [_drop_noise(res, ours[k]) ** 2 + _drop_noise(res, theirs[k]) ** 2 for k in common]
    noise = sum(squares) ** 0.5 / len(common)
    evidence = (
        f"EquivDP3 {a:+.1f} vs PointNet {b:+.1f} points ({len(common)} settings; "
        f"difference {b - a:+.1f} +- {noise:.1f})"
    )
    return Claim(name, paper_txt, crit, evidence, directional([around(b - a, noise)]))


def _ood_drop_t1(res: Results) -> Claim:
    name = "EquivDP3 has the smallest ID -> OOD drop on Task 1 at n=100"
    paper_txt = "12 vs 15 (PointNet+Aug), 22 (PCT), 27 (PointNet), 29 (DGCNN)"
    crit = "every other sighted encoder's drop minus EquivDP3's above zero beyond the 95 % noise"
    ds = {
        d.encoder: d
        for d in res.ood_drops
        if d.task == "loco_manip" and d.n_demo == 100 and is_sighted(d.encoder)
    }
    if OURS not in ds or len(ds) < 2:
        return Claim(name, paper_txt, crit, "Task 1 n=100 ID/OOD cells missing", NOT_MEASURED)
    mine = ds[OURS]
    effects, noises = [], []
    for e, d in ds.items():
        if e != OURS:
            noise = (_drop_noise(res, d) ** 2 + _drop_noise(res, mine) ** 2) ** 0.5
            effects.append(around(d.drop - mine.drop, noise))
            noises.append(noise)
    ours = ", ".join(f"{encoder_label(e)} {d.drop:.0f}" for e, d in ds.items())
    return Claim(name, paper_txt, crit, ours + _detectable(noises), directional(effects))


def _subgoal_interval(res: Results, key: CellKey, name: str) -> tuple[float, Interval] | None:
    logged = [r for r in res.cells[key].records if name in r.subgoals]
    if not logged:
        return None
    reached = sum(1 for r in logged if r.subgoals[name] is not None)
    lo, hi = wilson_interval(reached, len(logged))
    return 100.0 * reached / len(logged), (100.0 * lo, 100.0 * hi)


def _subgoal_claims(res: Results) -> list[Claim]:
    keys = {
        k.encoder: k
        for k in res.subgoals
        if k.task == "loco_manip"
        and k.n_demo == 5
        and k.condition == "id"
        and is_sighted(k.encoder)
    }

    def rates(name):
        found = {e: _subgoal_interval(res, k, name) for e, k in keys.items()}
        return _in_order({e: v for e, v in found.items() if v is not None})

    out = []
    name = "every encoder completes the approach (SG1) at n=5, Task 1 ID"
    crit = f"SG1's 95 % Wilson interval above {SG1_THRESHOLD:.0f} % for every sighted encoder"
    sg1 = rates("sg1")
    if sg1:
        effects = [(lo - SG1_THRESHOLD, hi - SG1_THRESHOLD) for _, (lo, hi) in sg1.values()]
        evidence = ", ".join(
            f"{encoder_label(e)} {v:.0f} [{lo:.0f}, {hi:.0f}]" for e, (v, (lo, hi)) in sg1.items()
        )
        out.append(Claim(name, "SG1 = 100% for all five", crit, evidence, directional(effects)))
    else:
        out.append(
            Claim(name, "SG1 = 100% for all five", crit, "no Task 1 n=5 ID subgoals", NOT_MEASURED)
        )
    name = "the spread opens at the lift: EquivDP3 has the highest SG2 at n=5, Task 1 ID"
    crit = "EquivDP3's SG2 rate above every other sighted encoder's beyond the combined 95 % noise"
    sg2 = rates("sg2")
    if OURS in sg2 and len(sg2) >= 2:
        v0, (lo0, hi0) = sg2[OURS]
        effects = []
        for e, (v, (lo, hi)) in sg2.items():
            if e != OURS:
                noise = (((hi0 - lo0) / 2) ** 2 + ((hi - lo) / 2) ** 2) ** 0.5
                effects.append(around(v0 - v, noise))
        evidence = ", ".join(f"{encoder_label(e)} {v:.0f}" for e, (v, _) in sg2.items())
        out.append(Claim(name, "90 vs 77, 42, 32, 18", crit, evidence, directional(effects)))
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
        f"{res.match_tolerance:.0f} points, every pair's mean successful-episode lengths differ "
        f"by less than {100 * MATCHED_LENGTH_MARGIN:.0f} % of their mean, with 95 % confidence"
    )
    if not res.matched:
        return Claim(name, paper_txt, crit, "no matched-success setting in our logs", NOT_MEASURED)
    parts, ratios = [], []
    for m in res.matched:
        rows = [r for r in m.rows if r.mean_success_length is not None and r.successes >= 2]
        if len(rows) < 2:
            continue
        scale = mean([r.mean_success_length for r in rows])
        for i, a in enumerate(rows):
            for b in rows[i + 1 :]:
                se = a.sd_success_length**2 / a.successes + b.sd_success_length**2 / b.successes
                d = (a.mean_success_length - b.mean_success_length) / scale
                ratios.append(around(d, 1.96 * se**0.5 / scale))
        vals = [r.mean_success_length for r in rows]
        parts.append(
            f"{m.task} n={m.n_demo} {m.condition}: {min(vals):.0f}-{max(vals):.0f} "
            f"steps ({100 * (max(vals) - min(vals)) / scale:.0f}%)"
        )
    if not parts:
        return Claim(name, paper_txt, crit, "matched settings have too few successes", NOT_MEASURED)
    verdict = equivalent(ratios, MATCHED_LENGTH_MARGIN)
    return Claim(name, paper_txt, crit, "; ".join(parts), verdict)


def _params(res: Results) -> Claim:
    name = "EquivDP3's encoder is neither the largest nor the smallest"
    paper_txt = "127k vs 76k (PointNet), 117k (DGCNN), 282k (PCT)"
    crit = "EquivDP3's parameter count (config.json, exact) strictly between the min and max"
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
    mine = counts[OURS]
    effects = [(mine - min(others),) * 2, (max(others) - mine,) * 2]
    ours = ", ".join(f"{encoder_label(e)} {v / 1000:.0f}k" for e, v in counts.items())
    return Claim(name, paper_txt, crit, ours, directional(effects))


def claims(res: Results) -> list[Claim]:
    return [
        _low_data_lead(res),
        _converge(res),
        _blind(res, LOW_DATA, gap=True),
        _blind(res, HIGH_DATA, gap=False),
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
