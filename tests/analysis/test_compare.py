"""The one verdict rule: each claim's effects against their 95 % intervals."""

from __future__ import annotations

import json

import pytest

from equivdp3.analysis.collect import collect_runs
from equivdp3.analysis.compare import (
    CONTRADICTED,
    INCONCLUSIVE,
    NOT_MEASURED,
    REPRODUCED,
    claims,
    directional,
    equivalent,
)
from equivdp3.analysis.results import compute_results


def test_directional_needs_every_interval_clear_of_zero():
    assert directional([(1.0, 5.0), (0.1, 2.0)]) == REPRODUCED
    assert directional([(1.0, 5.0), (-0.5, 2.0)]) == INCONCLUSIVE
    assert directional([(1.0, 5.0), (-3.0, -0.1)]) == CONTRADICTED
    assert directional([]) == NOT_MEASURED


def test_no_difference_needs_a_narrow_interval_not_just_a_small_difference():
    assert equivalent([(-4.0, 4.0)], margin=10) == REPRODUCED
    assert equivalent([(-12.0, 12.0)], margin=10) == INCONCLUSIVE  # 0 +- 12: cannot tell
    assert equivalent([(11.0, 30.0)], margin=10) == CONTRADICTED
    assert equivalent([], margin=10) == NOT_MEASURED


def _verdicts(root):
    return {c.claim: c for c in claims(compute_results(collect_runs(root)))}


def test_underpowered_zeros_do_not_reproduce_a_null_result(run_tree_class, tmp_path):
    name = "no blind gap at n=50, 100 on Task 2 (ID): a ceiling"
    for folder, (ours, blind, trials) in {"few": (0, 0, 5), "many": (384, 380, 400)}.items():
        tree = run_tree_class(tmp_path / folder)
        for n in (50, 100):
            tree.add_eval("pick_place", "equivdp3", n, 0, "id", ours, trials)
            tree.add_eval("pick_place", "blind", n, 0, "id", blind, trials)
        verdict = _verdicts(tree.root)[name].verdict
        # 0 of 5 against 0 of 5: no gap seen, and none could have been; 96 vs 95 % of 400
        # each: an interval narrow enough to say there is none
        assert verdict == (INCONCLUSIVE if folder == "few" else REPRODUCED), folder


def test_seed_spread_widens_the_noise_and_can_turn_a_lead_inconclusive(tree):
    # one seed each: 70 vs 50 of 100 clears the combined noise (~13)
    tree.add_eval("pick_place", "equivdp3", 5, 0, "id", 70, 100)
    tree.add_eval("pick_place", "pointnet", 5, 0, "id", 50, 100)
    before = _verdicts(tree.root)["EquivDP3 leads the low-data aggregate"]
    assert before.verdict == REPRODUCED
    # a second EquivDP3 seed far away: same pooled count scale, but seeds disagree
    tree.add_eval("pick_place", "equivdp3", 5, 1, "id", 100, 100)
    tree.add_eval("pick_place", "equivdp3", 5, 2, "id", 40, 100)
    cells = compute_results(collect_runs(tree.root)).cells
    cell = next(c for k, c in cells.items() if k.encoder == "equivdp3")
    assert cell.noise_pct > 2 * cell.half_width_pct
    after = _verdicts(tree.root)["EquivDP3 leads the low-data aggregate"]
    assert after.verdict == INCONCLUSIVE


def test_latency_claims_count_only_paper_preset_planners(tree):
    for enc in ("equivdp3", "pointnet"):
        path = tree.add_eval("pick_place", enc, 5, 0, "id", 5, 10, latency_ms=[40.0, 41.0, 42.0])
        cfg_path = path.parents[2] / "config.json"
        cfg = json.loads(cfg_path.read_text())
        cfg_path.write_text(json.dumps({**cfg, "preset": "cpu"}))
    verdict = _verdicts(tree.root)
    for name in ("encoder latency overhead < 1 ms", "every encoder within the 160 ms chunk budget"):
        assert verdict[name].verdict == NOT_MEASURED
        assert "only cpu preset" in verdict[name].ours


@pytest.mark.parametrize("ours, theirs, expected", [(95, 60, REPRODUCED), (60, 95, CONTRADICTED)])
def test_the_camera_claim_follows_the_same_rule(tree, ours, theirs, expected):
    for enc, cam in (("equivdp3", ours), ("pointnet", theirs)):
        tree.add_eval("pick_place", enc, 10, 0, "id", 100, 100)
        tree.add_eval("pick_place", enc, 10, 0, "camera", cam, 100)
    claim = _verdicts(tree.root)["camera-condition drop of EquivDP3 smaller than PointNet's"]
    assert claim.verdict == expected
