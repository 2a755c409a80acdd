"""``equivdp3 report``: rebuild every table, figure and paper comparison from per-episode logs.

Reads a tree of run directories (see :mod:`equivdp3.analysis.collect`), never a hand-entered
number, and writes into ``out``: ``report.md`` (linking everything), ``tables/`` (Markdown and
LaTeX main table), ``figures/`` (PNG and PDF) and ``summary.json`` (the numbers, for scripts).
"""

from __future__ import annotations

from dataclasses import asdict
from pathlib import Path

from equivdp3.analysis import paper
from equivdp3.analysis.aggregates import mean_drop_per_encoder
from equivdp3.analysis.cells import CellKey
from equivdp3.analysis.collect import collect_runs, curve_cpu_hours, curve_sort_key
from equivdp3.analysis.compare import (
    REPRODUCED,
    VERDICTS,
    blind_comparison,
    cell_comparison,
    claims,
)
from equivdp3.analysis.exceptions import MixedSimulations
from equivdp3.analysis.labels import (
    BLIND,
    EXPERT,
    LATENCY_BUDGET_MS,
    SUBGOAL_LABELS,
    budgets_order,
    condition_label,
    encoder_label,
    is_sighted,
    order_conditions,
    order_encoders,
    order_tasks,
    task_label,
    task_title,
)
from equivdp3.analysis.results import Results, compute_results
from equivdp3.analysis.stats import fisher_p, wilson_interval
from equivdp3.analysis.tables import (
    cell_text,
    fmt,
    fmt_p,
    main_table,
    main_table_latex,
    markdown_table,
)
from equivdp3.io import atomic_write_json, atomic_write_text
from equivdp3.records import END_STAGES
from equivdp3.spec import PAPER_ENCODER_PARAMETERS


def _cell_name(k: CellKey) -> str:
    return f"{task_label(k.task)} {condition_label(k.condition)} n={k.n_demo}"


def _trained_encoders(res: Results) -> list[str]:
    return order_encoders({k.encoder for k in res.cells if k.n_demo is not None})


def _section_overview(res: Results) -> list[str]:
    col = res.collection
    episodes = sum(ev.trials for ev in col.evaluations)
    root = col.root.relative_to(Path.cwd()) if col.root.is_relative_to(Path.cwd()) else col.root
    lines = [
        "# EquivDP3 reproduction report",
        "",
        f"Built from `{root}`: {col.files_read} episodes.jsonl file(s), "
        f"{len(col.evaluations)} pooled evaluation(s), {episodes} episodes, "
        f"{len(res.cells)} cell(s). Every number below is computed from those per-episode "
        "records; none is entered by hand (the paper's numbers in the comparison section come "
        "from `equivdp3.analysis.paper`, a transcription of its tables).",
        "",
        "Conventions: success in %; `p ± h` is the point estimate and the half-width of the 95% "
        "Wilson score interval of the pooled episodes. Repeated evaluations of one checkpoint "
        "(same policy_id and condition, from any number of files or evaluation seeds) are "
        "pooled; different training seeds are separate runs, and a cell with several is the "
        "mean over seeds, with their sample standard deviation.",
        "",
    ]
    if col.warnings:
        lines += ["## Warnings (skipped or suspicious inputs)", ""]
        lines += [f"- {w}" for w in col.warnings] + [""]
    return lines


def _section_main(res: Results, tables_dir: Path) -> list[str]:
    headers, rows = main_table(res.cells)
    atomic_write_text(tables_dir / "main_results.md", markdown_table(headers, rows))
    atomic_write_text(tables_dir / "main_results.tex", main_table_latex(res.cells))
    lines = ["## Main results (success %, ID and OOD)", ""]
    if rows:
        lines += [markdown_table(headers, rows)]
    else:
        lines += ["No trained-policy cells.", ""]
    lines += [
        "Also as [Markdown](tables/main_results.md) and [LaTeX](tables/main_results.tex).",
        "",
    ]
    return lines


def _section_aggregates(res: Results) -> list[str]:
    lines = [
        "## Low-data and high-data aggregates",
        "",
        "Unweighted mean of an encoder's cells over 2 tasks x {ID, OOD} x 2 budgets "
        "(low: n = 5, 10; high: n = 50, 100), over the cells that exist. `± h` is "
        "sqrt(sum h_i^2)/m, the cells' Wilson half-widths combined as independent errors. "
        "With several training seeds, `seeds` gives the mean ± sd of per-seed aggregates "
        "(over seeds that have every used cell).",
        "",
    ]
    rows, missing_lines = [], []
    for enc, aggs in res.aggregates.items():
        row = [encoder_label(enc)]
        for regime in ("low", "high"):
            a = aggs[regime]
            if a.value is None:
                row += ["-", "0/8", "-"]
                continue
            row += [
                f"{a.value:.1f} ± {a.half_width:.1f}",
                f"{len(a.used)}/8",
                f"{fmt(a.seed_mean)} ± {fmt(a.seed_sd)} ({len(a.per_seed)})"
                if len(a.per_seed) > 1
                else "-",
            ]
            if a.missing:
                missing_lines.append(
                    f"- {encoder_label(enc)}, {regime}-data: missing "
                    + ", ".join(_cell_name(k) for k in a.missing)
                )
        rows.append(row)
    headers = ["Encoder", "low (5, 10)", "cells", "seeds", "high (50, 100)", "cells", "seeds"]
    lines += [markdown_table(headers, rows) if rows else "No trained cells.\n"]
    if missing_lines:
        lines += ["Missing cells:", ""] + missing_lines + [""]
    return lines


def _drop_table(drops, title: str) -> list[str]:
    if not drops:
        return [f"{title}: not measured (no pairs of cells).", ""]
    encoders = order_encoders({d.encoder for d in drops})
    by = {(d.task, d.n_demo, d.encoder): d for d in drops}
    rows = []
    for task in order_tasks({d.task for d in drops}):
        for n in budgets_order({d.n_demo for d in drops if d.task == task}):
            row = [f"{task_label(task)} n={n}"]
            for e in encoders:
                d = by.get((task, n, e))
                row.append("-" if d is None else f"{d.drop:+.1f} (p={fmt_p(d.p_value)})")
            rows.append(row)
    means = mean_drop_per_encoder(drops)
    rows.append(["mean"] + [f"{means[e][0]:+.1f} ({means[e][1]})" for e in encoders])
    return [markdown_table(["setting"] + [encoder_label(e) for e in encoders], rows)]


def _section_drops(res: Results) -> list[str]:
    return [
        "## ID -> OOD and ID -> camera drops",
        "",
        "Drop = ID success minus the other condition's, in points (positive = worse off the "
        "training distribution); p is Fisher's exact test on the two cells' pooled counts. "
        "The camera condition moves the camera, a global rigid transform of the cloud: the "
        "case the encoder's invariance covers, so it tests the invariance claim directly. "
        "`mean` row: mean drop over the settings listed (count in brackets).",
        "",
        "### ID -> OOD",
        "",
        *_drop_table(res.ood_drops, "ID -> OOD"),
        "### ID -> camera",
        "",
        *_drop_table(res.camera_drops, "ID -> camera"),
    ]


def _section_blind(res: Results) -> list[str]:
    lines = [
        "## Blind (proprioception only) vs sighted",
        "",
        "Gap = sighted minus blind success, in points, with Fisher's exact test (two-sided) "
        "on the pooled counts; **bold** when p < 0.05.",
        "",
    ]
    if not res.blind:
        return lines + ["Not measured: no blind cells beside sighted ones.", ""]
    for task in order_tasks({g.task for g in res.blind}):
        for cond in order_conditions({g.condition for g in res.blind if g.task == task}):
            gs = [g for g in res.blind if g.task == task and g.condition == cond]
            encoders = order_encoders({g.encoder for g in gs})
            by = {(g.n_demo, g.encoder): g for g in gs}
            rows = []
            for n in budgets_order({g.n_demo for g in gs}):
                blind = res.cells[CellKey(task, BLIND, n, cond)]
                row = [str(n), cell_text(blind, 1)]
                for e in encoders:
                    g = by.get((n, e))
                    if g is None:
                        row.append("-")
                        continue
                    txt = f"{g.gap:+.1f} (p={fmt_p(g.p_value)})"
                    row.append(f"**{txt}**" if g.p_value < 0.05 else txt)
                rows.append(row)
            lines += [f"### {task_title(task)}, {condition_label(cond)}", ""]
            lines += [
                markdown_table(["n_demo", "Blind"] + [encoder_label(e) for e in encoders], rows)
            ]
    return lines


def _section_subgoals(res: Results) -> list[str]:
    lines = [
        "## Subgoals",
        "",
        "Share of episodes (%) reaching each subgoal. Task 1: SG1 approach, SG2 lift, SG3 "
        "carry to the bin (after SG2), SG4 success; Task 2: pick, place.",
        "",
    ]
    keys = [k for k in res.subgoals if k.n_demo is not None]
    for task in order_tasks({k.task for k in keys}):
        for cond in order_conditions({k.condition for k in keys if k.task == task}):
            ks = [k for k in keys if k.task == task and k.condition == cond]
            names = list(res.subgoals[ks[0]])
            rows = []
            for enc in order_encoders({k.encoder for k in ks}):
                for n in budgets_order({k.n_demo for k in ks if k.encoder == enc}):
                    k = CellKey(task, enc, n, cond)
                    r = res.subgoals[k]
                    rows.append(
                        [encoder_label(enc), str(n)]
                        + [fmt(r[nm], 0) for nm in names]
                        + [fmt(res.cells[k].pct, 0)]
                    )
            lines += [f"### {task_title(task)}, {condition_label(cond)}", ""]
            lines += [
                markdown_table(
                    ["Encoder", "n_demo"] + [SUBGOAL_LABELS.get(n, n) for n in names] + ["success"],
                    rows,
                )
            ]
    return lines


def _section_latency(res: Results) -> list[str]:
    lines = [
        "## Latency and encoder size",
        "",
        "Median per-chunk planner latency over every episode with num_envs == 1 (multi-env "
        "runs log the batch cost divided by the number of environments, so they are "
        f"excluded), against the {LATENCY_BUDGET_MS:.0f} ms budget (8 steps at 50 Hz). "
        "Parameter counts from the runs' config.json.",
        "",
    ]
    encoders = order_encoders(set(res.latency) | set(res.parameters))
    if not encoders:
        return lines + ["Not measured: no latency or parameter counts logged.", ""]
    rows = []
    for e in encoders:
        lat = res.latency.get(e)
        params = res.parameters.get(e, [])
        rows.append(
            [
                encoder_label(e),
                fmt(lat.median_ms, 1) if lat else "-",
                f"{lat.p10_ms:.1f}-{lat.p90_ms:.1f}" if lat else "-",
                ("yes" if lat.median_ms < LATENCY_BUDGET_MS else "**no**") if lat else "-",
                str(lat.chunks) if lat else "-",
                str(lat.excluded_episodes) if lat else "-",
                ", ".join(f"{p:,}" for p in params) or "-",
            ]
        )
    lines += [
        markdown_table(
            [
                "Encoder",
                "median ms",
                "p10-p90",
                "< 160 ms",
                "chunks",
                "multi-env episodes excluded",
                "parameters",
            ],
            rows,
        )
    ]
    return lines


def _section_lengths(res: Results) -> list[str]:
    lines = [
        "## Episode length",
        "",
        "Mean episode length in control steps: all episodes / successful episodes only "
        "(the paper could not compute the latter). Length mostly restates success "
        "(successes stop early), so speed is compared only at matched success: settings "
        f"where every sighted encoder's success lies within {res.match_tolerance:.0f} points.",
        "",
    ]
    if res.matched:
        lines += ["### At matched success", ""]
        for m in res.matched:
            rows = [
                [
                    encoder_label(r.key.encoder),
                    fmt(r.success_pct, 1),
                    f"{fmt(r.mean_length, 0)} ± {fmt(r.sd_length, 0)}",
                    f"{fmt(r.mean_success_length, 0)} ± {fmt(r.sd_success_length, 0)}",
                ]
                for r in m.rows
            ]
            lines += [
                f"{task_title(m.task)}, {condition_label(m.condition)}, n={m.n_demo} "
                f"(success {m.success_range[0]:.0f}-{m.success_range[1]:.0f}%):",
                "",
            ]
            lines += [
                markdown_table(["Encoder", "success", "length (all)", "length (successes)"], rows)
            ]
    else:
        lines += ["No matched-success setting in these logs.", ""]
    keys = [k for k in res.lengths if k.n_demo is not None]
    encoders = order_encoders({k.encoder for k in keys})
    rows = []
    for task in order_tasks({k.task for k in keys}):
        for cond in order_conditions({k.condition for k in keys if k.task == task}):
            for n in budgets_order({k.n_demo for k in keys if k.task == task}):
                row = [f"{task_label(task)} {condition_label(cond)} n={n}"]
                for e in encoders:
                    st = res.lengths.get(CellKey(task, e, n, cond))
                    row.append(
                        "-"
                        if st is None
                        else f"{fmt(st.mean_length, 0)} / {fmt(st.mean_success_length, 0)}"
                    )
                rows.append(row)
    if rows:
        lines += ["### All cells (all / successes)", ""]
        lines += [markdown_table(["setting"] + [encoder_label(e) for e in encoders], rows)]
    return lines


def _section_experts(res: Results) -> list[str]:
    ks = [k for k in res.cells if k.encoder == EXPERT]
    if not ks:
        return []
    rows = [
        [
            task_title(k.task),
            condition_label(k.condition),
            cell_text(res.cells[k], 1),
            str(res.cells[k].trials),
        ]
        for k in ks
    ]
    return [
        "## Scripted experts (upper reference)",
        "",
        markdown_table(["Task", "condition", "success", "episodes"], rows),
    ]


def _section_figures(paths: list[Path], out: Path) -> list[str]:
    if not paths:
        return ["## Figures", "", "No figures (figures disabled, or no trained cells).", ""]
    lines = ["## Figures", ""]
    for p in paths:
        if p.suffix == ".png":
            rel = p.relative_to(out).as_posix()
            lines += [f"![{p.stem}]({rel}) ([PDF]({rel[:-4]}.pdf))", ""]
    return lines


def _section_comparison(res: Results) -> list[str]:
    cl = claims(res)
    lines = [
        "## Comparison with the paper",
        "",
        "One rule for every claim. Each becomes effects in the paper's direction, each with "
        "its 95 % interval (success: Wilson half-widths, widened by the spread between "
        "training seeds where a cell has several, combined in quadrature; latency: the "
        "medians' notches, 1.57 IQR / sqrt(n)). A claim that one thing is larger is "
        "**reproduced** when every interval lies above zero, *contradicted* when one lies "
        "below, *inconclusive* otherwise (the evidence gives the smallest effect the data "
        "could detect). A claim of no difference is reproduced only when every interval lies "
        "inside its margin, contradicted when one lies wholly outside it. *Not measured*: our "
        "logs lack the cells; where only some exist, the evidence says how many were used. "
        "Latency claims count only paper-preset planners, the sizes the paper's claims are "
        "about.",
        "",
    ]
    rows = [
        [
            c.claim,
            c.paper,
            c.criterion,
            c.ours,
            f"**{c.verdict}**" if c.verdict == REPRODUCED else c.verdict,
        ]
        for c in cl
    ]
    lines += [markdown_table(["claim", "paper", "criterion", "ours", "verdict"], rows, left=5)]
    counts = ", ".join(f"{sum(c.verdict == v for c in cl)} {v}" for v in VERDICTS)
    lines += [f"{len(cl)} claims: {counts}.", ""]
    agg_rows = []
    for enc in order_encoders(set(paper.LOW_DATA_AGGREGATE) | set(res.aggregates)):
        if not is_sighted(enc):
            continue
        ours = res.aggregates.get(enc, {})
        agg_rows.append(
            [
                encoder_label(enc),
                fmt(paper.LOW_DATA_AGGREGATE.get(enc)),
                fmt(ours["low"].value) if ours else "-",
                fmt(paper.HIGH_DATA_AGGREGATE.get(enc)),
                fmt(ours["high"].value) if ours else "-",
            ]
        )
    lines += ["### Aggregates, paper vs ours", ""]
    lines += [
        markdown_table(["Encoder", "paper low", "ours low", "paper high", "ours high"], agg_rows)
    ]
    comp = cell_comparison(res)
    measured = [c for c in comp if c.ours_pct is not None]
    lines += ["### Main-table cells, paper vs ours", ""]
    if measured:
        inside = sum(bool(c.inside) for c in measured)
        lines += [
            f"{len(measured)} of {len(comp)} paper cells measured; the paper's value "
            f"lies inside our 95% Wilson interval in {inside} of them.",
            "",
        ]
        rows = [
            [
                _cell_name(c.key),
                encoder_label(c.key.encoder),
                f"{c.paper_pct:.2f} ± {c.paper_hw:.2f}",
                f"{c.ours_pct:.2f} ± {c.ours_hw:.2f}",
                f"{c.ours_pct - c.paper_pct + 0.0:+.2f}".replace("-0.00", "+0.00"),
                "yes" if c.inside else "no",
            ]
            for c in measured
        ]
        lines += [
            markdown_table(
                ["cell", "encoder", "paper", "ours", "ours - paper", "paper inside our CI"], rows
            )
        ]
    else:
        lines += ["None of the paper's main-table cells is in our logs.", ""]
    b_rows = [
        [condition_label(cond), str(n), fmt(p, 0), fmt(o, 1)]
        for cond, n, p, o in blind_comparison(res)
    ]
    lines += ["### Blind control (Task 2), paper vs ours", ""]
    lines += [markdown_table(["condition", "n_demo", "paper", "ours"], b_rows)]
    lat_rows = [
        [
            encoder_label(e),
            fmt(v),
            fmt(res.latency[e].median_ms) if e in res.latency else "-",
            f"{PAPER_ENCODER_PARAMETERS[e] // 1000}k",
            ", ".join(f"{p / 1000:.0f}k" for p in res.parameters.get(e, [])) or "-",
        ]
        for e, v in paper.LATENCY_MS.items()
    ]
    lines += ["### Latency and parameters, paper (GPU) vs ours", ""]
    lines += [
        markdown_table(["Encoder", "paper ms", "ours ms", "paper params", "ours params"], lat_rows)
    ]
    sg_rows = []
    for enc, by_n in paper.SUBGOALS_TASK1_ID.items():
        for n, vals in by_n.items():
            r = res.subgoals.get(CellKey("loco_manip", enc, n, "id"))
            ours = " / ".join(fmt(r.get(s), 0) for s in ("sg1", "sg2", "sg3", "sg4")) if r else "-"
            sg_rows.append([encoder_label(enc), str(n), " / ".join(f"{v:.0f}" for v in vals), ours])
    lines += ["### Task 1 ID subgoals (SG1 / SG2 / SG3 / SG4), paper vs ours", ""]
    lines += [markdown_table(["Encoder", "n_demo", "paper", "ours"], sg_rows)]
    return lines


def _section_evaluations(res: Results) -> list[str]:
    rows = []
    for ev in sorted(
        res.collection.evaluations,
        key=lambda e: (e.run.task, e.run.encoder, e.run.n_demo or 0, e.run.seed or 0, e.condition),
    ):
        rows.append(
            [
                task_label(ev.run.task),
                encoder_label(ev.run.encoder),
                fmt(ev.run.n_demo, 0) if ev.run.n_demo is not None else "-",
                str(ev.run.seed),
                condition_label(ev.condition),
                f"`{ev.policy_id}`",
                f"{ev.successes}/{ev.trials}",
                str(len(ev.sources)),
            ]
        )
    return [
        "## Appendix: pooled evaluations",
        "",
        markdown_table(
            ["task", "encoder", "n_demo", "seed", "condition", "policy_id", "successes", "files"],
            rows,
        ),
    ]


def _summary(res: Results) -> dict:
    def key(k: CellKey) -> str:
        return f"{k.task}/{k.encoder}/n{k.n_demo}/{k.condition}"

    return {
        "cells": {
            key(k): {
                "pct": c.pct,
                "half_width": c.half_width_pct,
                "successes": c.successes,
                "trials": c.trials,
                "seeds": c.seeds,
                "sd": c.sd_pct,
            }
            for k, c in res.cells.items()
        },
        "aggregates": {
            e: {
                r: {
                    "value": a.value,
                    "half_width": a.half_width,
                    "used": [key(k) for k in a.used],
                    "missing": [key(k) for k in a.missing],
                    "per_seed": a.per_seed,
                    "seed_sd": a.seed_sd,
                }
                for r, a in aggs.items()
            }
            for e, aggs in res.aggregates.items()
        },
        "ood_drops": [asdict(d) | {"drop": d.drop} for d in res.ood_drops],
        "camera_drops": [asdict(d) | {"drop": d.drop} for d in res.camera_drops],
        "blind": [asdict(g) | {"gap": g.gap} for g in res.blind],
        "subgoals": {key(k): v for k, v in res.subgoals.items()},
        "latency": {e: asdict(v) for e, v in res.latency.items()},
        "parameters": res.parameters,
        "lengths": {
            key(k): {
                "mean": s.mean_length,
                "mean_success": s.mean_success_length,
                "mean_failure": s.mean_failure_length,
            }
            for k, s in res.lengths.items()
        },
        "matched": [
            {
                "task": m.task,
                "condition": m.condition,
                "n_demo": m.n_demo,
                "encoders": [r.key.encoder for r in m.rows],
            }
            for m in res.matched
        ],
        "claims": [asdict(c) for c in claims(res)],
        "warnings": res.collection.warnings,
    }


def build_report(
    runs: str | Path,
    out: str | Path,
    *,
    strict: bool = False,
    figures: bool = True,
    match_tolerance: float = 5.0,
    allow_mixed_sim: bool = False,
) -> Path:
    """Write report.md, tables/, figures/ and summary.json under ``out``; return report.md.
    Refuses logs of several simulation versions (``MixedSimulations``) unless
    ``allow_mixed_sim``, which marks them in the Provenance section instead."""
    out = Path(out)
    res = compute_results(collect_runs(runs, strict=strict), match_tolerance)
    mixed = _mixed_sim_versions(res)
    if mixed and not allow_mixed_sim:
        listing = "; ".join(
            f"{v}: {', '.join(sorted(p))}" for by_hash in mixed.values() for v, p in by_hash.items()
        )
        n = max(len(by_hash) for by_hash in mixed.values())
        raise MixedSimulations(
            f"{runs} holds evaluations of {n} simulation versions of one task ({listing}); "
            "cells from different simulations are not comparable. Report each folder on its "
            "own, re-run the old evaluations, or pass --allow-mixed-sim to mark them instead"
        )
    fig_paths: list[Path] = []
    curve_figs: list[Path] = []
    if figures:
        from equivdp3.analysis import figures as fig

        fig_dir = out / "figures"
        fig_paths += fig.success_vs_demos(res.cells, fig_dir)
        fig_paths += fig.subgoal_bars(res.cells, res.subgoals, fig_dir)
        fig_paths += fig.drop_bars(res.ood_drops, fig_dir)
        fig_paths += fig.drop_bars(res.camera_drops, fig_dir)
        if res.latency:
            fig_paths += fig.latency_bars(res.latency, fig_dir)
        curve_figs = fig.learning_curves(res.collection.curves, fig_dir)
    lines = [
        *_section_overview(res),
        *_section_provenance(res),
        *_section_invariance(res),
        *_section_main(res, out / "tables"),
        *_section_aggregates(res),
        *_section_drops(res),
        *_section_blind(res),
        *_section_subgoals(res),
        *_section_failures(res),
        *_section_probes(res),
        *_section_sensitivity(res),
        *_section_curves(res, curve_figs, out),
        *_section_latency(res),
        *_section_lengths(res),
        *_section_experts(res),
        *_section_figures(fig_paths, out),
        *_section_comparison(res),
        *_section_evaluations(res),
    ]
    atomic_write_json(out / "summary.json", _summary(res))
    report = out / "report.md"
    atomic_write_text(report, "\n".join(lines).rstrip() + "\n")
    return report


def _section_failures(res: Results) -> list[str]:
    """Failure taxonomy: where each failed episode ended (``records.END_STAGES``)."""
    failed = [s for s in END_STAGES if s != "placed"]
    rows = []
    for key in sorted(res.cells, key=str):
        cell = res.cells[key]
        stages = [r.end_stage for r in cell.records if not r.success]
        if not stages:
            continue
        counts = [stages.count(s) for s in failed]
        unknown = len(stages) - sum(counts)
        name = encoder_label(key.encoder) + ("" if key.n_demo is None else f" n={key.n_demo}")
        rows.append(
            [f"{task_label(key.task)} {condition_label(key.condition)}", name, str(cell.trials)]
            + [str(c) if c else "" for c in counts]
            + [str(unknown) if unknown else ""]
        )
    lines = [
        "## Failure taxonomy",
        "",
        "Failed episodes by the stage they ended in: never lifted the box; dropped it outside "
        "the bin; still holding it short of the bin; put it down outside the bin; holding it "
        "in or over the bin without setting it down; fell. *unrecorded*: logs from before "
        "the stage was recorded.",
        "",
    ]
    if not rows:
        return lines + ["No failed episodes.", ""]
    headers = ["setting", "policy", "episodes", *(s.replace("_", " ") for s in failed)]
    return lines + [markdown_table([*headers, "unrecorded"], rows)]


def _mixed_sim_versions(res: Results) -> dict[str, dict[str, set[str]]]:
    """{task: {simulation hash: the runs whose stamped evaluation logs carry it}} for the
    tasks whose logs carry more than one hash. Per task, since each task's results carry
    that task's hash (``stamp.sim_hash``)."""
    out: dict[str, dict[str, set[str]]] = {}
    for ev in res.collection.evaluations:
        for s in ev.stamps:
            if s is not None:
                run = f"{ev.run.task}/{ev.run.encoder}/n{ev.run.n_demo}"
                out.setdefault(ev.run.task, {}).setdefault(s.get("sim", "?"), set()).add(run)
    return {task: by_hash for task, by_hash in out.items() if len(by_hash) > 1}


def _section_provenance(res: Results) -> list[str]:
    """Which code, simulation and machine produced the evaluations (``equivdp3.stamp``)."""
    groups: dict[tuple, int] = {}
    for ev in res.collection.evaluations:
        for s in ev.stamps:
            if s is None:
                key = ("unstamped", "-", "-", "-")
            else:
                code = s.get("code", {})
                commit = (code.get("commit") or code.get("version") or "?")[:12]
                dirty = " (modified)" if code.get("dirty") else ""
                machine = s.get("machine", {})
                flags = " ".join(machine.get("flags", [])) or "no AVX-512/AMX"
                key = (
                    commit + dirty,
                    s.get("sim", "?"),
                    f"{machine.get('cpu')} ({flags})",
                    s.get("precision") or "-",
                )
            groups[key] = groups.get(key, 0) + 1
    lines = ["## Provenance", ""]
    for task, by_hash in sorted(_mixed_sim_versions(res).items()):
        lines += [
            f"**Warning: the {task} results come from {len(by_hash)} simulation versions** "
            f"({', '.join(sorted(by_hash))}); compare cells across them with care.",
            "",
        ]
    rows = [[*k, str(n)] for k, n in sorted(groups.items())]
    headers = ["code", "simulation", "machine", "precision", "evaluation logs"]
    lines += [markdown_table(headers, rows)]
    if ("unstamped", "-", "-", "-") in groups:
        lines += ["*unstamped*: logs written before evaluations carried a stamp.", ""]
    return lines


PROBE_ALPHA = 0.05


def _section_probes(res: Results) -> list[str]:
    """Perception probes: a run's success with its cloud doctored next to its plain success."""
    points = res.collection.probes
    if not points:
        return []
    plain = {(e.run, e.policy_id, e.condition): e for e in res.collection.evaluations}
    rows, unmatched = [], 0
    for p in sorted(points, key=lambda p: (str(p.run), p.condition, p.probe)):
        base = plain.get((p.run, p.policy_id, p.condition))
        if base is None:
            unmatched += 1
            continue
        pv = fisher_p(base.successes, base.trials, p.successes, p.trials)
        if pv >= PROBE_ALPHA:
            reading = "no significant change: the cloud's content was not needed"
        elif p.success_pct < base.success_pct:
            reading = "drops: the planner uses what the probe removed"
        else:
            reading = "rises"
        rows.append(
            [
                f"{task_label(p.run.task)} {condition_label(p.condition)}",
                f"{encoder_label(p.run.encoder)} n={p.run.n_demo} seed {p.run.seed}",
                p.probe,
                f"{base.successes}/{base.trials} ({base.success_pct:.0f} %)",
                f"{p.successes}/{p.trials} ({p.success_pct:.0f} %)",
                fmt_p(pv),
                reading,
            ]
        )
    lines = [
        "## Perception probes",
        "",
        "Each trained planner evaluated with its cloud replaced (`eval --probe`): *zero*, all "
        "zeros (the paper's blind input); *freeze*, the episode's first cloud throughout; "
        "*swap*, the cloud of another scene with the robot mirrored into its pose; *shuffle*, "
        "another scene at every planner call. Same seeded episodes as the plain evaluation; "
        f"two-sided Fisher test against it, alpha {PROBE_ALPHA}.",
        "",
    ]
    if rows:
        headers = ["setting", "policy", "probe", "plain", "probed", "Fisher p", "reading"]
        lines += [markdown_table(headers, rows)]
    if unmatched:
        lines += [f"{unmatched} probed evaluation(s) have no plain evaluation to compare with.", ""]
    return lines


def _section_sensitivity(res: Results) -> list[str]:
    """The offline measure beside the probes: does the plan move with the cloud at all?"""
    found = res.collection.sensitivities
    if not found:
        return []

    def fmt(v, se):
        return "-" if v is None else f"{v:.3f} +- {se:.3f}"

    rows = [
        [
            task_label(s.run.task),
            f"{encoder_label(s.run.encoder)} n={s.run.n_demo} seed {s.run.seed}",
            fmt(s.cloud, s.cloud_se),
            fmt(s.state, s.state_se),
            "-" if s.cloud is None or not s.state else f"{s.cloud / s.state:.2f}",
            s.episodes,
        ]
        for s in sorted(found, key=lambda s: str(s.run))
    ]
    headers = ["task", "policy", "cloud", "state", "cloud / state", "windows from"]
    return [
        "## Cloud sensitivity (offline)",
        "",
        "`equivdp3 sensitivity`: on logged observation windows, the change of the executed "
        "chunk (RMS, normalised command units) per unit step of the cloud latent and of the "
        "state features, each step a fixed fraction of every dimension's spread, with the "
        "DDIM noise held fixed (mean +- standard error over windows). A planner that ignores "
        "its cloud has a cloud sensitivity near zero; the blind control's latent is a constant "
        "(exactly zero) and the proprio-only control has no cloud latent (-).",
        "",
        markdown_table(headers, rows),
    ]


def _section_invariance(res: Results) -> list[str]:
    """Our invariance check beside the paper's Table I, where ``invariance.json`` was written."""
    found = res.collection.invariance
    if not found:
        return []

    def cell(value: float, paper_value: float | None) -> str:
        return f"{value:.1e}" + ("" if paper_value is None else f" ({paper_value:.1e})")

    rows = []
    for r in found:
        ref = paper.INVARIANCE_TABLE_I.get((r.encoder, r.layernorm))
        rows.append(
            [r.label]
            + [
                cell(v, None if ref is None else ref[i])
                for i, v in enumerate((r.rotation, r.translation, r.scale))
            ]
        )
    first = found[0]
    return [
        "## Invariance (the paper's Table I)",
        "",
        "Mean relative latent error ||f(gP) - f(P)|| / ||f(P)|| over "
        f"{first.trials} random transforms of structured clouds of {first.num_points} points, "
        "float32, encoders fresh from the seed (`equivdp3 check-invariance --out`); the "
        "paper's value in brackets where it has the row.",
        "",
        markdown_table(["encoder", "rotation", "translation", "scale"], rows),
    ]


def _section_curves(res: Results, figures: list[Path], out: Path) -> list[str]:
    """Learning curves: success of training snapshots vs gradient steps and CPU hours."""
    points = res.collection.curves
    if not points:
        return []
    lines = [
        "## Learning curves",
        "",
        "Success of the EMA policy saved at each snapshot step (`train --set "
        "snapshot_steps=[...]`), with 95 % Wilson intervals. Training hours are the run's "
        "logged wall time up to the snapshot times its torch threads (CPU-hours on a "
        "machine the run had to itself).",
        "",
    ]
    rows = []
    for p in sorted(points, key=curve_sort_key):
        lo, hi = wilson_interval(p.successes, p.trials)
        rows.append(
            [
                task_label(p.run.task),
                condition_label(p.condition),
                encoder_label(p.run.encoder),
                str(p.run.n_demo),
                str(p.run.seed),
                str(p.step),
                fmt(curve_cpu_hours(p), 2),
                f"{p.successes}/{p.trials}",
                f"{p.success_pct:.0f} [{100 * lo:.0f}, {100 * hi:.0f}]",
            ]
        )
    headers = [
        "task",
        "condition",
        "encoder",
        "n",
        "seed",
        "step",
        "CPU-h",
        "successes",
        "% [95% CI]",
    ]
    lines += [markdown_table(headers, rows)]
    for path in figures:
        if path.suffix == ".png":
            lines += [f"![{path.stem}]({path.relative_to(out).as_posix()})", ""]
    return lines
