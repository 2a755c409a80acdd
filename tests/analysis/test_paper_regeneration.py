"""The report regenerates the paper's own aggregates from a synthetic log shaped like its table."""

import json
from collections import Counter

import pytest

from equivdp3.analysis import paper
from equivdp3.analysis.report import build_report
from equivdp3.analysis.stats import wilson_half_width

PARAMS = {
    "equivdp3": 127_000,
    "pointnet": 75_648,
    "pointnet_aug": 75_648,
    "dgcnn": 117_000,
    "pct": 282_000,
}
SUCCESS_LENGTH = {"equivdp3": 953, "pointnet": 930, "pointnet_aug": 900, "dgcnn": 891, "pct": 963}


def counts_for(p: float, h: float) -> tuple[int, int]:
    """The (k, n), n in the paper's episode counts, whose rate and Wilson half-width print as
    the paper's cell."""
    fits = []
    for n in (100, 150, 200, 300):
        k = round(p * n / 100)
        if round(100 * k / n, 2) == p and round(100 * wilson_half_width(k, n), 2) == h:
            fits.append((k, n))
    assert len(fits) == 1, (p, h, fits)
    return fits[0]


def write_paper_tree(tree):
    ns = Counter()
    for (task, enc, n_demo, cond), (p, h) in paper.MAIN_RESULTS.items():
        k, n = counts_for(p, h)
        ns[n] += 1
        sub = None
        if task == "loco_manip" and cond == "id" and n_demo in (5, 10):
            assert n == 100
            sub = dict(
                zip(("sg1", "sg2", "sg3", "sg4"), paper.SUBGOALS_TASK1_ID[enc][n_demo], strict=True)
            )
        common = dict(
            encoder_parameters=PARAMS[enc],
            subgoal_counts=sub,
            latency_ms=[paper.LATENCY_MS[enc] + d for d in (-1.0, 0.0, 1.0)],
            length_success=SUCCESS_LENGTH[enc],
        )
        # Repeated evaluations of one checkpoint in separate folders (records say the
        # condition) and with other eval seeds: the report must pool them back to (k, n).
        parts = [(k, n)] if n == 100 else [(k // 2, n // 2), (k - k // 2, n - n // 2)]
        for rep, (kk, nn) in enumerate(parts):
            folder = cond if rep == 0 else f"{cond}_repeat{rep}"
            extra = dict(common)
            if enc == "pct" and rep == 1:
                # A batched repeat: its per-env latency (batch cost / 4) must not count.
                extra.update(num_envs=4, latency_ms=[20.0, 20.0, 20.0])
            tree.add_eval(
                task, enc, n_demo, 42, cond, kk, nn, eval_seed=rep, folder=folder, **extra
            )
    for (cond, n_demo), p in paper.BLIND_TASK2.items():
        tree.add_eval("pick_place", "blind", n_demo, 42, cond, int(p), 100)
    return ns


@pytest.fixture(scope="module")
def paper_report(tmp_path_factory, run_tree_class):
    root = tmp_path_factory.mktemp("paper")
    tree = run_tree_class(root / "runs")
    ns = write_paper_tree(tree)
    report = build_report(tree.root, root / "out", figures=False)
    return ns, report, json.loads((root / "out" / "summary.json").read_text())


def test_episode_counts_match_caption(paper_report):
    ns, _, _ = paper_report
    assert dict(ns) == paper.MAIN_RESULTS_EPISODE_COUNTS


def test_cells_and_half_widths_match_paper(paper_report):
    _, _, summary = paper_report
    for (task, enc, n, cond), (p, h) in paper.MAIN_RESULTS.items():
        cell = summary["cells"][f"{task}/{enc}/n{n}/{cond}"]
        assert round(cell["pct"], 2) == p
        assert round(cell["half_width"], 2) == h
    assert summary["cells"]["loco_manip/equivdp3/n5/id"]["trials"] == 100
    assert summary["cells"]["pick_place/pct/n5/id"]["trials"] == 300  # pooled 150 + 150


def test_aggregates_match_paper(paper_report):
    _, report, summary = paper_report
    aggs = summary["aggregates"]
    low = [
        round(aggs[e]["low"]["value"], 1)
        for e in ("equivdp3", "pointnet_aug", "pointnet", "pct", "dgcnn")
    ]
    high = [
        round(aggs[e]["high"]["value"], 1)
        for e in ("equivdp3", "pointnet_aug", "pointnet", "pct", "dgcnn")
    ]
    assert low == [67.1, 52.4, 42.4, 39.5, 38.2]
    assert high == [82.6, 85.2, 81.2, 74.3, 81.2]
    for e, v in paper.LOW_DATA_AGGREGATE.items():
        assert round(aggs[e]["low"]["value"], 1) == v and not aggs[e]["low"]["missing"]
    text = report.read_text()
    assert "| EquivDP3 (ours) | 67.1 ± " in text
    assert "79.00 ± 7.91" in text and "42.33 ± 5.56" in text


def test_claims_on_paper_numbers(paper_report):
    _, report, summary = paper_report
    verdict = {c["claim"]: c["verdict"] for c in summary["claims"]}
    assert verdict["EquivDP3 leads the low-data aggregate"] == "reproduced"
    assert verdict["blind gap significant at n=5, 10 on Task 2 (ID)"] == "reproduced"
    assert verdict["encoder latency overhead < 1 ms"] == "reproduced"
    assert verdict["every encoder within the 160 ms chunk budget"] == "reproduced"
    # Under the one rule the paper's own numbers leave three claims within their noise: a
    # high-data pair interval reaches 14.2 (margin 12), the n = 50 blind gap -2 +- 8 may be
    # 10, and the Task 1 OOD drop 12 vs PointNet+Aug's 15 is inside +-11.7.
    assert verdict["all encoders converge at 50-100 demos"] == "inconclusive"
    assert verdict["no blind gap at n=50, 100 on Task 2 (ID): a ceiling"] == "inconclusive"
    assert verdict["EquivDP3 has the smallest ID -> OOD drop on Task 1 at n=100"] == "inconclusive"
    assert verdict["EquivDP3's encoder is neither the largest nor the smallest"] == "reproduced"
    assert verdict["at matched success no encoder wins by moving faster"] == "reproduced"
    sg = [v for k, v in verdict.items() if "SG1" in k or "SG2" in k]
    assert sg == ["reproduced", "reproduced"]
    # The paper never evaluated a moved camera: our logs here lack it too.
    assert verdict["camera-condition drop of EquivDP3 smaller than PointNet's"] == "not measured"
    assert "paper's value lies inside our 95% Wilson interval in 80 of them" in report.read_text()


def test_blind_fisher_and_latency(paper_report):
    _, _, summary = paper_report
    gaps = {
        (g["condition"], g["n_demo"]): g for g in summary["blind"] if g["encoder"] == "equivdp3"
    }
    assert gaps[("id", 5)]["gap"] == pytest.approx(29) and gaps[("id", 5)]["p_value"] < 1e-4
    assert round(gaps[("id", 50)]["p_value"], 2) == 0.81
    assert gaps[("ood", 10)]["p_value"] < 0.05 and gaps[("ood", 5)]["p_value"] > 0.05
    lat = summary["latency"]
    assert lat["equivdp3"]["median_ms"] == pytest.approx(52.2)
    assert lat["pct"]["median_ms"] == pytest.approx(75.0)  # 74.0 if batched chunks counted
    assert lat["pct"]["excluded_episodes"] == 850 and lat["equivdp3"]["excluded_episodes"] == 0
    sub = summary["subgoals"]["loco_manip/dgcnn/n10/id"]
    assert sub == {"sg1": 100.0, "sg2": 100.0, "sg3": 100.0, "sg4": 4.0}
