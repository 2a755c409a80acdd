"""The invariance check's stamped results, set beside the paper's Table I in the report."""

from __future__ import annotations

import json

from equivdp3.analysis.report import build_report
from equivdp3.encoders.invariance import DEFAULT_ROWS, run_invariance_check, save_results
from equivdp3.layout import INVARIANCE


def test_the_report_sets_our_invariance_errors_beside_table_i(tree, tmp_path):
    tree.add_eval("pick_place", "equivdp3", 10, 42, "id", 18, 20)
    results = run_invariance_check(trials=2, num_points=64, rows=DEFAULT_ROWS)
    save_results(results, tree.root / INVARIANCE, "equivdp3 check-invariance --trials 2")
    saved = json.loads((tree.root / INVARIANCE).read_text())
    assert saved["stamp"]["code"] and len(saved["results"]) == len(DEFAULT_ROWS)
    assert saved["command"] == "equivdp3 check-invariance --trials 2"
    text = build_report(tree.root, tmp_path / "r", figures=False).read_text()
    section = text.split("## Invariance (the paper's Table I)")[1].split("\n## ")[0]
    ours = {r.label: r for r in results}
    equiv = ours["EquivDP3 (ours)"]
    assert f"| EquivDP3 (ours) | {equiv.rotation:.1e} (3.9e-07) |" in section
    assert "(5.2e+00) |" in section  # the no-LayerNorm row's scale error, the paper's 5.2
    aug = next(line for line in section.splitlines() if line.startswith("| PointNet+Aug |"))
    assert "(" not in aug  # the paper has no such row
    assert equiv.rotation < 1e-5 and ours["Ours, no LayerNorm"].scale > 0.1


def test_a_damaged_invariance_file_is_skipped_with_a_warning(tree, tmp_path):
    tree.add_eval("pick_place", "equivdp3", 10, 42, "id", 18, 20)
    (tree.root / INVARIANCE).write_text('{"results": [{"label": "x"}]}')
    text = build_report(tree.root, tmp_path / "r", figures=False).read_text()
    assert "## Invariance" not in text and "invariance.json" in text
