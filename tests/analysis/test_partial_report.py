"""The report on a tree with only some cells: missing cells named, claims 'not measured'."""

import json

import pytest

from equivdp3.analysis.report import build_report


def test_report_on_partial_tree_with_figures(tree, tmp_path):
    lat = {"equivdp3": [1200.0, 1210.0, 1190.0], "pointnet": [1195.0, 1205.0, 1185.0]}
    for enc, (k_id, k_cam) in {"equivdp3": (80, 78), "pointnet": (70, 40)}.items():
        tree.add_eval(
            "pick_place", enc, 5, 0, "id", k_id, 100, latency_ms=lat[enc], encoder_parameters=1000
        )
        tree.add_eval("pick_place", enc, 5, 0, "camera", k_cam, 100, latency_ms=lat[enc])
    out = tmp_path / "out"
    report = build_report(tree.root, out)
    summary = json.loads((out / "summary.json").read_text())
    text = report.read_text()

    agg = summary["aggregates"]["equivdp3"]["low"]
    assert agg["value"] == pytest.approx(80.0) and len(agg["missing"]) == 7
    assert summary["aggregates"]["equivdp3"]["high"]["value"] is None
    assert "EquivDP3 (ours), low-data: missing Task 1 ID n=5" in text

    verdict = {c["claim"]: c for c in summary["claims"]}
    cam = verdict["camera-condition drop of EquivDP3 smaller than PointNet's"]
    assert cam["verdict"] == "reproduced" and "+2.0 vs PointNet +30.0" in cam["ours"]
    lead = verdict["EquivDP3 leads the low-data aggregate"]
    # 80 vs 70 of 100 episodes: a lead, but within the combined Wilson half-widths (~12)
    assert lead["verdict"] == "inconclusive" and "1/8 cells" in lead["ours"]
    assert "+10.0 +- 11.8" in lead["ours"] and "effects beyond 11.8 points" in lead["ours"]
    assert verdict["all encoders converge at 50-100 demos"]["verdict"] == "not measured"
    assert verdict["blind gap significant at n=5, 10 on Task 2 (ID)"]["verdict"] == "not measured"
    # overhead +5 ms over 300 chunks each (notch +-1.3 ms): clearly over 1 ms, and 1.2 s
    # clearly over the 160 ms budget
    assert verdict["encoder latency overhead < 1 ms"]["verdict"] == "contradicted"
    assert verdict["every encoder within the 160 ms chunk budget"]["verdict"] == "contradicted"

    for stem in ("success_vs_demos", "subgoals_pick_place", "drop_camera", "latency"):
        for ext in ("png", "pdf"):
            path = out / "figures" / f"{stem}.{ext}"
            assert path.stat().st_size > 1000
            assert f"figures/{stem}.png" in text
    assert (out / "figures" / "success_vs_demos.png").read_bytes()[:4] == b"\x89PNG"
    assert (out / "figures" / "latency.pdf").read_bytes()[:4] == b"%PDF"
    assert not (out / "figures" / "drop_ood.png").exists()  # no OOD cells: no OOD figure
    tex = (out / "tables" / "main_results.tex").read_text()
    assert r"80.00 $\pm$ 7.77" in tex and r"\begin{tabular}" in tex
    assert "(tables/main_results.tex)" in text


def test_matched_success_lengths(tree, tmp_path):
    # Task 1, n=100, ID: success 96-100% (matched); successes take 900 vs 1000 steps.
    tree.add_eval(
        "loco_manip", "equivdp3", 100, 0, "id", 96, 100, length_success=900, length_failure=1800
    )
    tree.add_eval("loco_manip", "pct", 100, 0, "id", 100, 100, length_success=1000)
    # Not matched: 50 vs 90.
    tree.add_eval("loco_manip", "equivdp3", 10, 0, "id", 50, 100)
    tree.add_eval("loco_manip", "pct", 10, 0, "id", 90, 100)
    out = tmp_path / "out"
    build_report(tree.root, out, figures=False)
    summary = json.loads((out / "summary.json").read_text())
    assert summary["matched"] == [
        {"task": "loco_manip", "condition": "id", "n_demo": 100, "encoders": ["equivdp3", "pct"]}
    ]
    ours = summary["lengths"]["loco_manip/equivdp3/n100/id"]
    assert ours["mean"] == pytest.approx(0.96 * 900 + 0.04 * 1800)
    assert ours["mean_success"] == pytest.approx(900) and ours["mean_failure"] == 1800
    claim = next(c for c in summary["claims"] if c["claim"].startswith("at matched success"))
    # 900 vs 1000 exactly (no spread): 10.5% of the mean, outside the 10% margin.
    assert claim["verdict"] == "contradicted" and "900-1000 steps" in claim["ours"]
    wider = tmp_path / "wide"
    build_report(tree.root, wider, figures=False, match_tolerance=50)
    summary = json.loads((wider / "summary.json").read_text())
    assert [m["n_demo"] for m in summary["matched"]] == [10, 100]


def test_several_training_seeds_give_mean_and_spread(tree, tmp_path):
    # Two seeds on two low-data cells; seed 3 only on one cell (not a complete seed).
    for seed, (a, b) in {1: (60, 40), 2: (80, 60)}.items():
        tree.add_eval("pick_place", "equivdp3", 5, seed, "id", a, 100)
        tree.add_eval("pick_place", "equivdp3", 10, seed, "id", b, 100)
    tree.add_eval("pick_place", "equivdp3", 5, 3, "id", 100, 100)
    out = tmp_path / "out"
    report = build_report(tree.root, out, figures=False).read_text()
    agg = json.loads((out / "summary.json").read_text())["aggregates"]["equivdp3"]["low"]
    # Cells: n=5 mean(60, 80, 100) = 80, n=10 mean(40, 60) = 50 -> 65.
    assert agg["value"] == pytest.approx(65.0)
    assert agg["per_seed"] == {"1": 50.0, "2": 70.0}
    assert agg["seed_sd"] == pytest.approx(2**0.5 * 10)
    assert "80.00 ± 4.51 (3 seeds, sd 20.0)" in report
    assert "60.0 ± 14.1 (2)" in report
