import json

import pytest

from equivdp3.analysis.cells import CellKey, build_cells
from equivdp3.analysis.collect import collect_runs
from equivdp3.analysis.exceptions import MalformedRun, RunsNotFound
from equivdp3.analysis.report import build_report


def test_repeated_evaluations_of_one_checkpoint_pool(tree):
    # Same checkpoint, condition "id": one file with two eval seeds appended, and a second
    # folder whose name says nothing about the condition (the records do).
    tree.add_eval("pick_place", "equivdp3", 5, 42, "id", 30, 50, eval_seed=0)
    tree.add_eval("pick_place", "equivdp3", 5, 42, "id", 20, 50, eval_seed=1)
    tree.add_eval("pick_place", "equivdp3", 5, 42, "id", 10, 100, eval_seed=2, folder="rerun")
    cells = build_cells(collect_runs(tree.root))
    cell = cells[CellKey("pick_place", "equivdp3", 5, "id")]
    assert (cell.successes, cell.trials, cell.replicates) == (60, 200, 1)
    assert cell.pct == pytest.approx(30.0)
    assert len(cell.evaluations[0].sources) == 2


def test_training_seeds_stay_separate_and_duplicates_count_once(tree):
    tree.add_eval("loco_manip", "pointnet", 10, 1, "ood", 40, 100)
    tree.add_eval("loco_manip", "pointnet", 10, 2, "ood", 60, 100)
    # The same episodes logged again (resumed run): same eval seed, same episode indices.
    tree.add_eval("loco_manip", "pointnet", 10, 2, "ood", 60, 100, folder="copy")
    col = collect_runs(tree.root)
    cell = build_cells(col)[CellKey("loco_manip", "pointnet", 10, "ood")]
    assert cell.seeds == [1, 2] and cell.per_run_pct == [40.0, 60.0]
    assert cell.pct == pytest.approx(50.0)
    assert cell.sd_pct == pytest.approx(2**0.5 * 10)
    assert cell.trials == 200
    assert any("100 duplicate episode(s)" in w for w in col.warnings)


def test_identity_comes_from_config_not_path(tree):
    path = tree.add_eval("pick_place", "dgcnn", 50, 7, "id", 9, 10)
    run = path.parent.parent.parent
    moved = tree.root / "somewhere" / "else"
    moved.parent.mkdir(parents=True)
    run.rename(moved)
    cells = build_cells(collect_runs(tree.root))
    assert list(cells) == [CellKey("pick_place", "dgcnn", 50, "id")]
    assert cells[CellKey("pick_place", "dgcnn", 50, "id")].seeds == [7]


def test_expert_without_config(tree, tmp_path):
    tree.add_eval("loco_manip", "expert", None, None, "id", 19, 20)
    cells = build_cells(collect_runs(tree.root))
    assert cells[CellKey("loco_manip", "expert", None, "id")].pct == pytest.approx(95.0)
    report = build_report(tree.root, tmp_path / "out").read_text()
    assert "| Task 1 (loco-manipulation) | ID | 95.0 ± 11.4 | 20 |" in report


def _break_runs(tree):
    good = tree.add_eval("pick_place", "equivdp3", 5, 42, "id", 6, 10)
    bad_json = tree.add_eval("pick_place", "pointnet", 5, 42, "id", 1, 10)
    (bad_json.parents[2] / "config.json").write_text("{not json")
    missing = tree.add_eval("pick_place", "pct", 5, 42, "id", 1, 10)
    (missing.parents[2] / "config.json").write_text(json.dumps({"task": "pick_place"}))
    wrong_task = tree.add_eval("pick_place", "dgcnn", 5, 42, "id", 1, 10)
    cfg = json.loads((wrong_task.parents[2] / "config.json").read_text())
    (wrong_task.parents[2] / "config.json").write_text(json.dumps(cfg | {"task": "loco_manip"}))
    torn = tree.add_eval("pick_place", "pointnet_aug", 5, 42, "id", 1, 10)
    lines = torn.read_text().splitlines()
    torn.write_text("\n".join([lines[0], "{torn", *lines[1:]]) + "\n")
    orphan = tree.root / "stray" / "eval" / "id" / "episodes.jsonl"
    orphan.parent.mkdir(parents=True)
    orphan.write_text(good.read_text())
    return good


def test_malformed_runs_are_skipped_with_warnings_in_the_report(tree, tmp_path):
    _break_runs(tree)
    col = collect_runs(tree.root)
    assert [ev.run.encoder for ev in col.evaluations] == ["equivdp3"]
    text = "\n".join(col.warnings)
    assert "not readable JSON" in text
    assert "lacks ['encoder', 'n_demo', 'seed']" in text
    assert "config.json says 'loco_manip'" in text
    assert "line 2 is not valid JSON" in text
    assert "no config.json" in text
    report = build_report(tree.root, tmp_path / "out", figures=False).read_text()
    assert "## Warnings (skipped or suspicious inputs)" in report
    assert report.count("- skipped ") == 5


def test_strict_mode_and_empty_trees_raise(tree, tmp_path):
    _break_runs(tree)
    with pytest.raises(MalformedRun, match="config.json"):
        collect_runs(tree.root, strict=True)
    with pytest.raises(RunsNotFound, match="does not exist"):
        collect_runs(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(RunsNotFound, match="no usable"):
        collect_runs(tmp_path / "empty")
