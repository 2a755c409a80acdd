"""Figures as PNG and PDF, drawn with matplotlib's object API on the Agg canvas.

No pyplot and no global backend switch: each figure gets its own ``FigureCanvasAgg``, so a
report can be built in any process (a laptop, a headless node, a test) without side effects.
"""

from __future__ import annotations

from pathlib import Path

from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from equivdp3.analysis.aggregates import Drop
from equivdp3.analysis.behaviour import Latency
from equivdp3.analysis.cells import CellKey, Cells
from equivdp3.analysis.collect import CurvePoint, curve_cpu_hours
from equivdp3.analysis.labels import (
    EXPERT,
    LATENCY_BUDGET_MS,
    SUBGOAL_LABELS,
    budgets_order,
    condition_label,
    encoder_label,
    order_conditions,
    order_encoders,
    order_tasks,
    task_label,
    task_title,
)
from equivdp3.analysis.stats import wilson_interval

COLORS: dict[str, str] = {
    "equivdp3": "#1b9e9e",  # teal, as in the paper
    "equivdp3_chiral": "#0b5e5e",  # a darker teal
    "equivdp3_centroid": "#5fd3d3",  # a lighter teal
    "equivdp3_keypoints": "#2c7fb8",  # a blue teal
    "equivdp3_attention": "#253494",  # a dark blue
    "pointnet": "#d95f02",
    "pointnet_aug": "#7570b3",
    "dgcnn": "#e7298a",
    "pct": "#66a61e",
    "blind": "#666666",
    "expert": "#000000",
}


def _save(fig: Figure, out_dir: Path, stem: str) -> list[Path]:
    FigureCanvasAgg(fig)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = []
    for ext in ("png", "pdf"):
        path = out_dir / f"{stem}.{ext}"
        metadata = {"CreationDate": None} if ext == "pdf" else None  # same logs, same bytes
        fig.savefig(path, dpi=150, bbox_inches="tight", metadata=metadata)
        paths.append(path)
    return paths


def _legend_below(fig: Figure, axes, y: float) -> None:
    """One legend under several panels: each label once, in first-seen order."""
    handles, labels = [], []
    for ax in axes:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in labels:
                handles.append(h)
                labels.append(lab)
    fig.legend(
        handles,
        labels,
        loc="lower center",
        ncol=min(len(labels), 7),
        fontsize=8,
        bbox_to_anchor=(0.5, y),
    )


def _color(encoder: str, i: int) -> str:
    return COLORS.get(encoder, f"C{i % 10}")


def success_vs_demos(cells: Cells, out_dir: Path) -> list[Path]:
    """The paper's main figure: success vs n_demo, one panel per (condition, task)."""
    trained = {k: c for k, c in cells.items() if k.n_demo is not None}
    tasks = order_tasks({k.task for k in trained})
    conditions = order_conditions({k.condition for k in trained})
    encoders = order_encoders({k.encoder for k in trained})
    if not trained:
        return []
    fig = Figure(figsize=(4.2 * len(tasks), 3.2 * len(conditions)))
    axes = fig.subplots(len(conditions), len(tasks), squeeze=False, sharey=True)
    for r, cond in enumerate(conditions):
        for c, task in enumerate(tasks):
            ax = axes[r][c]
            budgets = budgets_order({k.n_demo for k in trained if k.task == task})
            for i, enc in enumerate(encoders):
                pts = [
                    (n, trained[CellKey(task, enc, n, cond)])
                    for n in budgets
                    if CellKey(task, enc, n, cond) in trained
                ]
                if not pts:
                    continue
                ax.errorbar(
                    [n for n, _ in pts],
                    [cell.pct for _, cell in pts],
                    yerr=[cell.half_width_pct for _, cell in pts],
                    marker="o",
                    capsize=3,
                    color=_color(enc, i),
                    linestyle="--" if enc == "blind" else "-",
                    label=encoder_label(enc),
                )
            expert = cells.get(CellKey(task, EXPERT, None, cond))
            if expert is not None:
                ax.axhline(expert.pct, color="black", linestyle=":", label=encoder_label(EXPERT))
            ax.set_xscale("log")
            if budgets:
                ax.set_xticks(budgets)
                ax.set_xticklabels([str(b) for b in budgets])
            ax.set_ylim(-3, 103)
            ax.set_title(f"{task_title(task)}, {condition_label(cond)}", fontsize=9)
            ax.grid(alpha=0.3)
            if r == len(conditions) - 1:
                ax.set_xlabel("demonstrations")
            if c == 0:
                ax.set_ylabel("success (%)")
    _legend_below(fig, [ax for row in axes for ax in row], -0.02)
    fig.subplots_adjust(bottom=0.18 if len(conditions) == 1 else 0.1)
    return _save(fig, out_dir, "success_vs_demos")


def subgoal_bars(
    cells: Cells, rates: dict[CellKey, dict[str, float | None]], out_dir: Path
) -> list[Path]:
    """Per task, ID: grouped bars (subgoal x encoder), one panel per budget."""
    paths: list[Path] = []
    for task in order_tasks({k.task for k in cells if k.n_demo is not None}):
        keys = [k for k in cells if k.task == task and k.condition == "id" and k.n_demo]
        if not keys:
            continue
        budgets = budgets_order({k.n_demo for k in keys})
        encoders = order_encoders({k.encoder for k in keys})
        names = list(rates[keys[0]])
        fig = Figure(figsize=(3.6 * len(budgets), 3.0))
        axes = fig.subplots(1, len(budgets), squeeze=False, sharey=True)[0]
        width = 0.8 / max(len(encoders), 1)
        for ax, n in zip(axes, budgets, strict=True):
            for i, enc in enumerate(encoders):
                r = rates.get(CellKey(task, enc, n, "id"))
                if r is None:
                    continue
                xs = [j + (i - (len(encoders) - 1) / 2) * width for j in range(len(names))]
                ax.bar(
                    xs,
                    [r[nm] or 0.0 for nm in names],
                    width,
                    color=_color(enc, i),
                    label=encoder_label(enc),
                )
            ax.set_xticks(range(len(names)))
            ax.set_xticklabels([SUBGOAL_LABELS.get(nm, nm) for nm in names])
            ax.set_title(f"ID, n = {n}", fontsize=9)
            ax.set_ylim(0, 105)
            ax.grid(axis="y", alpha=0.3)
        axes[0].set_ylabel("reached (%)")
        fig.suptitle(f"{task_title(task)}: subgoals reached", fontsize=10, y=1.06)
        _legend_below(fig, axes, -0.08)
        paths += _save(fig, out_dir, f"subgoals_{task}")
    return paths


def drop_bars(drop_list: list[Drop], out_dir: Path) -> list[Path]:
    """The paper's OOD-drop figure: ID minus the other condition's success, in points, bars per
    encoder grouped by task, one panel per budget (the paper shows n = 100 and n = 10)."""
    if not drop_list:
        return []
    to_condition = drop_list[0].to_condition
    by = {(d.task, d.encoder, d.n_demo): d for d in drop_list}
    tasks = order_tasks({d.task for d in drop_list})
    encoders = order_encoders({d.encoder for d in drop_list})
    budgets = budgets_order({d.n_demo for d in drop_list})
    fig = Figure(figsize=(3.6 * len(budgets), 3.0))
    axes = fig.subplots(1, len(budgets), squeeze=False, sharey=True)[0]
    width = 0.8 / len(encoders)
    for ax, n in zip(axes, budgets, strict=True):
        for i, enc in enumerate(encoders):
            pts = [(j, by[(t, enc, n)]) for j, t in enumerate(tasks) if (t, enc, n) in by]
            if not pts:
                continue
            bars = ax.bar(
                [j + (i - (len(encoders) - 1) / 2) * width for j, _ in pts],
                [d.drop for _, d in pts],
                width,
                color=_color(enc, i),
                label=encoder_label(enc),
            )
            ax.bar_label(bars, fmt="%+.0f", fontsize=6)  # a zero drop has no visible bar
        ax.axhline(0.0, color="black", linewidth=0.8)
        ax.set_xticks(range(len(tasks)))
        ax.set_xticklabels([task_label(t) for t in tasks], fontsize=8)
        ax.set_title(f"n = {n}", fontsize=9)
        ax.grid(axis="y", alpha=0.3)
    values = [d.drop for d in drop_list]  # the panels share y: at least +-5 points, room for labels
    axes[0].set_ylim(min(-5.0, min(values) - 3.0), max(5.0, max(values) + 3.0))
    axes[0].set_ylabel(f"ID - {condition_label(to_condition)} (points)")
    fig.suptitle(f"ID -> {condition_label(to_condition)} success-rate drop", fontsize=10, y=1.04)
    _legend_below(fig, axes, -0.1)
    return _save(fig, out_dir, f"drop_{to_condition}")


def latency_bars(latency: dict[str, Latency], out_dir: Path) -> list[Path]:
    """Median per-chunk latency per encoder (whiskers p10-p90) against the 160 ms budget."""
    encoders = list(latency)
    fig = Figure(figsize=(1.2 * len(encoders) + 2, 3.0))
    ax = fig.subplots()
    med = [latency[e].median_ms for e in encoders]
    lo = [latency[e].median_ms - latency[e].p10_ms for e in encoders]
    hi = [latency[e].p90_ms - latency[e].median_ms for e in encoders]
    ax.bar(
        range(len(encoders)),
        med,
        yerr=[lo, hi],
        capsize=3,
        color=[_color(e, i) for i, e in enumerate(encoders)],
    )
    ax.axhline(LATENCY_BUDGET_MS, color="black", linestyle="--", label="160 ms budget")
    ax.set_xticks(range(len(encoders)))
    ax.set_xticklabels([encoder_label(e) for e in encoders], rotation=20, fontsize=8)
    ax.set_ylabel("median ms per chunk")
    ax.set_title("Planner latency, single-environment runs", fontsize=9)
    ax.legend(fontsize=8)
    return _save(fig, out_dir, "latency")


def learning_curves(points: list[CurvePoint], out_dir: Path) -> list[Path]:
    """Success vs gradient steps (top row) and vs training CPU-hours (bottom row), one
    column per (task, condition), a line per (encoder, budget), 95 % Wilson bars."""
    if not points:
        return []
    panels = [
        (task, cond)
        for task in order_tasks({p.run.task for p in points})
        for cond in order_conditions({p.condition for p in points if p.run.task == task})
    ]
    fig = Figure(figsize=(4.2 * len(panels), 6.4))
    axes = fig.subplots(2, len(panels), squeeze=False, sharey=True)
    lines = sorted({(p.run.encoder, p.run.n_demo) for p in points}, key=str)
    for c, (task, cond) in enumerate(panels):
        for i, (enc, n) in enumerate(lines):
            pts = sorted(
                (
                    p
                    for p in points
                    if (p.run.task, p.condition, p.run.encoder, p.run.n_demo)
                    == (task, cond, enc, n)
                ),
                key=lambda p: p.step,
            )
            if not pts:
                continue
            pct = [p.success_pct for p in pts]
            ci = [wilson_interval(p.successes, p.trials) for p in pts]
            err = [
                [y - 100 * lo for y, (lo, _) in zip(pct, ci, strict=True)],
                [100 * hi - y for y, (_, hi) in zip(pct, ci, strict=True)],
            ]
            style = dict(
                marker="o",
                capsize=3,
                color=_color(enc, i),
                linestyle="--" if enc == "blind" else "-",
                label=f"{encoder_label(enc)}, n={n}",
            )
            axes[0][c].errorbar([p.step for p in pts], pct, yerr=err, **style)
            hours = [curve_cpu_hours(p) for p in pts]
            if all(h is not None for h in hours):
                axes[1][c].errorbar(hours, pct, yerr=err, **style)
        axes[0][c].set_title(f"{task_title(task)}, {condition_label(cond)}", fontsize=9)
        axes[0][c].set_xlabel("gradient steps")
        axes[1][c].set_xlabel("training CPU-hours")
        for ax in (axes[0][c], axes[1][c]):
            ax.set_ylim(-3, 103)
            ax.grid(alpha=0.3)
    axes[0][0].set_ylabel("success (%)")
    axes[1][0].set_ylabel("success (%)")
    _legend_below(fig, [ax for row in axes for ax in row], -0.02)
    fig.subplots_adjust(bottom=0.14, hspace=0.35)
    return _save(fig, out_dir, "learning_curves")
