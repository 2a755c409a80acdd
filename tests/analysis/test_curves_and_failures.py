"""Learning curves from training snapshots and the failure taxonomy, in the report."""

from __future__ import annotations

import json

import pytest

from equivdp3.analysis.collect import collect_runs
from equivdp3.analysis.exceptions import MixedSimulations
from equivdp3.analysis.report import build_report
from equivdp3.io import atomic_write_json


def test_snapshot_evaluations_are_curve_points_not_cells(tree, tmp_path):
    tree.add_eval("pick_place", "equivdp3", 10, 42, "id", 18, 20)  # the final policy
    tree.add_eval("pick_place", "equivdp3", 10, 42, "id", 3, 20, snapshot=(500, 1800.0))
    tree.add_eval("pick_place", "equivdp3", 10, 42, "id", 11, 20, snapshot=(1500, 5400.0))
    run = tree.run_dir("pick_place", "equivdp3", 10, 42)
    atomic_write_json(run / "policy" / "config.json", {"step": 3000, "train_s": 10800.0})
    col = collect_runs(tree.root)
    assert [ev.successes for ev in col.evaluations] == [18]  # snapshots stay out of cells
    points = sorted(col.curves, key=lambda p: p.step)
    assert [(p.step, p.successes, p.trials, p.train_s) for p in points] == [
        (500, 3, 20, 1800.0),
        (1500, 11, 20, 5400.0),
        (3000, 18, 20, 10800.0),  # the final policy closes each curve
    ]
    assert points[0].run.encoder == "equivdp3" and points[0].run.n_demo == 10
    report = build_report(tree.root, tmp_path / "report")
    text = report.read_text()
    assert "## Learning curves" in text
    assert "| 500 | 0.50 | 3/20 | 15 [5, 36] |" in text  # Wilson 95 % of 3/20
    assert (tmp_path / "report" / "figures" / "learning_curves.png").read_bytes()[:4] == b"\x89PNG"
    summary = json.loads((tmp_path / "report" / "summary.json").read_text())
    assert summary  # the report still builds its summary with curves present


def test_failure_taxonomy_counts_end_stages(tree, tmp_path):
    tree.add_eval("pick_place", "pointnet", 10, 42, "id", 2, 5, failure_stage="held_over_bin")
    tree.add_eval("pick_place", "blind", 10, 42, "id", 4, 6, failure_stage="never_lifted")
    text = build_report(tree.root, tmp_path / "r", figures=False).read_text()
    section = text.split("## Failure taxonomy")[1].split("\n## ")[0]
    rows = [line for line in section.splitlines() if line.startswith("| Task 2")]
    assert len(rows) == 2
    pointnet = next(r for r in rows if "PointNet" in r).split("|")
    blind = next(r for r in rows if "Blind" in r).split("|")
    # columns: setting, policy, episodes, never lifted, dropped, held short, missed, held over, fell
    assert pointnet[3].strip() == "5" and pointnet[8].strip() == "3"
    assert blind[4].strip() == "2" and blind[8].strip() == ""


def test_probed_evaluations_are_compared_with_the_plain_one_never_pooled(tree, tmp_path):
    tree.add_eval("pick_place_wide", "equivdp3", 10, 42, "id", 45, 50)
    tree.add_eval("pick_place_wide", "equivdp3", 10, 42, "id", 3, 50, probe="zero")
    tree.add_eval("pick_place_wide", "equivdp3", 10, 42, "id", 44, 50, probe="freeze")
    col = collect_runs(tree.root)
    assert [(ev.successes, ev.trials) for ev in col.evaluations] == [(45, 50)]
    assert sorted((p.probe, p.successes) for p in col.probes) == [("freeze", 44), ("zero", 3)]
    text = build_report(tree.root, tmp_path / "r", figures=False).read_text()
    section = text.split("## Perception probes")[1].split("\n## ")[0]
    zero = next(line for line in section.splitlines() if "| zero |" in line)
    assert "45/50 (90 %)" in zero and "3/50 (6 %)" in zero and "drops" in zero
    freeze = next(line for line in section.splitlines() if "| freeze |" in line)
    assert "| 1.000 |" in freeze and "no significant change" in freeze
    assert "Task 2 wide ID" in zero


def test_sensitivities_sit_beside_the_probes_and_bad_ones_are_skipped(tree, tmp_path):
    tree.add_eval("pick_place_sides", "equivdp3", 10, 42, "id", 40, 50)
    tree.add_eval("pick_place_sides", "proprio", 10, 42, "id", 20, 50)
    result = {"cloud": 0.42, "cloud_se": 0.03, "state": 0.21, "state_se": 0.02}
    for encoder, cloud in (("equivdp3", result), ("proprio", {"cloud": None, "cloud_se": None})):
        path = tree.run_dir("pick_place_sides", encoder, 10, 42) / "sensitivity.json"
        atomic_write_json(path, {**result, **cloud, "episodes": "val"})
    col = collect_runs(tree.root)
    assert sorted((s.run.encoder, s.cloud) for s in col.sensitivities) == [
        ("equivdp3", 0.42),
        ("proprio", None),
    ]
    text = build_report(tree.root, tmp_path / "r", figures=False).read_text()
    section = text.split("## Cloud sensitivity (offline)")[1].split("\n## ")[0]
    assert "| 0.420 +- 0.030 | 0.210 +- 0.020 | 2.00 | val |" in section
    assert "| - | 0.210 +- 0.020 | - | val |" in section  # no cloud latent
    (tree.run_dir("pick_place_sides", "proprio", 10, 42) / "sensitivity.json").write_text("{")
    col = collect_runs(tree.root)
    assert len(col.sensitivities) == 1 and any("sensitivity" in w for w in col.warnings)


def test_report_prints_the_stamps_and_warns_on_two_simulations(tree, tmp_path):
    for encoder, sim in (("pointnet", "sha256:aaaa"), ("blind", "sha256:bbbb")):
        path = tree.add_eval("pick_place", encoder, 10, 42, "id", 3, 5)
        s = {
            "code": {"commit": "c" * 40, "dirty": False},
            "sim": sim,
            "machine": {"cpu": "Test CPU", "flags": ["avx2"]},
            "precision": "fp32",
        }
        (path.parent / "eval_info.json").write_text(json.dumps({"stamp": s}))
    tree.add_eval("pick_place", "equivdp3", 10, 42, "id", 4, 5)  # written before stamps
    with pytest.raises(MixedSimulations, match="2 simulation versions.*allow-mixed-sim"):
        build_report(tree.root, tmp_path / "r", figures=False)
    text = build_report(tree.root, tmp_path / "r", figures=False, allow_mixed_sim=True).read_text()
    section = text.split("## Provenance")[1].split("\n## ")[0]
    assert "2 simulation versions" in section and "sha256:aaaa" in section
    assert "Test CPU (avx2)" in section and "unstamped" in section


def test_two_tasks_each_on_its_own_simulation_hash_are_one_simulation(tree, tmp_path):
    for task, sim in (("pick_place", "sha256:aaaa"), ("pick_place_sides", "sha256:bbbb")):
        path = tree.add_eval(task, "pointnet", 10, 42, "id", 3, 5)
        s = {"code": {"commit": "c" * 40}, "sim": sim, "sim_task": task, "machine": {}}
        (path.parent / "eval_info.json").write_text(json.dumps({"stamp": s}))
    text = build_report(tree.root, tmp_path / "r", figures=False).read_text()
    assert "simulation versions" not in text and "sha256:bbbb" in text
