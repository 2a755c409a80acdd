"""Table rendering (Markdown, LaTeX) and the main results table.

The main table mirrors the paper's: rows task x n_demo, columns encoder x {ID, OOD}, each cell
``p +- h`` (success percent and 95% Wilson half-width of the pooled episodes). A cell with
several training seeds shows the mean over seeds and, after it, the seed count and spread.
"""

from __future__ import annotations

from collections.abc import Sequence

from equivdp3.analysis.cells import Cell, CellKey, Cells
from equivdp3.analysis.labels import (
    EXPERT,
    budgets_order,
    condition_label,
    encoder_label,
    order_encoders,
    order_tasks,
    task_label,
)

MAIN_CONDITIONS: tuple[str, ...] = ("id", "ood")


def fmt(value: float | None, digits: int = 1, signed: bool = False) -> str:
    if value is None:
        return "-"
    return f"{value:+.{digits}f}" if signed else f"{value:.{digits}f}"


def fmt_p(p: float | None) -> str:
    if p is None:
        return "-"
    return f"{p:.1e}" if p < 1e-3 else f"{p:.3f}"


def cell_text(cell: Cell | None, digits: int = 2, pm: str = " ± ") -> str:
    if cell is None:
        return "-"
    text = f"{cell.pct:.{digits}f}{pm}{cell.half_width_pct:.{digits}f}"
    if cell.replicates > 1:
        text += f" ({cell.replicates} seeds, sd {fmt(cell.sd_pct)})"
    return text


def markdown_table(headers: Sequence[str], rows: Sequence[Sequence[str]], left: int = 1) -> str:
    """A GitHub-flavoured Markdown table; the first ``left`` columns left-aligned (text), the
    rest right-aligned (numbers)."""
    align = [":--"] * left + ["--:"] * (len(headers) - left)
    lines = ["| " + " | ".join(headers) + " |", "|" + "|".join(align) + "|"]
    lines += ["| " + " | ".join(str(c) for c in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


_LATEX_ESCAPES = {"&": r"\&", "%": r"\%", "_": r"\_", "#": r"\#", "±": r"$\pm$"}


def latex_escape(text: str) -> str:
    return "".join(_LATEX_ESCAPES.get(ch, ch) for ch in str(text))


def latex_table(
    headers: Sequence[str], rows: Sequence[Sequence[str]], caption: str, label: str
) -> str:
    """A booktabs table; cells are escaped (``±`` becomes ``$\\pm$``)."""
    spec = "l" + "c" * (len(headers) - 1)
    out = [
        r"\begin{table*}[t]",
        r"\centering",
        rf"\caption{{{latex_escape(caption)}}}",
        rf"\label{{{label}}}",
        r"\small",
        rf"\begin{{tabular}}{{{spec}}}",
        r"\toprule",
        " & ".join(latex_escape(h) for h in headers) + r" \\",
        r"\midrule",
    ]
    out += [" & ".join(latex_escape(c) for c in row) + r" \\" for row in rows]
    out += [r"\bottomrule", r"\end{tabular}", r"\end{table*}"]
    return "\n".join(out) + "\n"


def main_table_encoders(cells: Cells) -> list[str]:
    return order_encoders(
        {k.encoder for k in cells if k.condition in MAIN_CONDITIONS and k.encoder != EXPERT}
    )


def main_table(cells: Cells, digits: int = 2) -> tuple[list[str], list[list[str]]]:
    """(headers, rows) of the main table over every task, budget and encoder present."""
    encoders = main_table_encoders(cells)
    headers = ["Task", "n_demo"] + [
        f"{encoder_label(e)} {condition_label(c)}" for e in encoders for c in MAIN_CONDITIONS
    ]
    rows = []
    for task in order_tasks({k.task for k in cells if k.encoder != EXPERT}):
        for n in budgets_order({k.n_demo for k in cells if k.task == task}):
            rows.append(
                [task_label(task), str(n)]
                + [
                    cell_text(cells.get(CellKey(task, e, n, c)), digits)
                    for e in encoders
                    for c in MAIN_CONDITIONS
                ]
            )
    return headers, rows


def main_table_latex(cells: Cells) -> str:
    headers, rows = main_table(cells)
    return latex_table(
        headers,
        rows,
        caption=(
            "Success rate (%) by encoder, task and number of demonstrations, ID and OOD; "
            "each cell is p ± h, h the half-width of the 95% Wilson interval of the pooled "
            "per-episode outcomes (repeated evaluations of one checkpoint pooled)."
        ),
        label="tab:main-results-reproduced",
    )
