"""Grids: built-ins load and hold what the issue asks; user files are validated."""

from __future__ import annotations

from pathlib import Path

import pytest

from equivdp3.spec import PAPER_SIGHTED_ENCODERS, TASK_SPECS
from equivdp3.sweep.exceptions import GridError
from equivdp3.sweep.grid import BUILTIN_GRIDS, load_grid
from equivdp3.sweep.plan import plan


@pytest.mark.parametrize("name", ["paper", "cpu"])
def test_builtin_grids_have_blind_on_task1_and_camera_everywhere(name):
    grid = load_grid(name)
    assert "loco_manip" in grid.tasks and "blind" in grid.encoders
    assert "camera" in grid.conditions
    chains = plan(grid, Path("/tmp/unused"), Path("."))
    evals = [j for c in chains for j in c.jobs if j.key.startswith("eval/")]
    cells = {(j.task, j.policy) for j in evals}
    for task, policy in cells:  # every trained cell and the experts see every condition
        conds = {j.condition for j in evals if (j.task, j.policy) == (task, policy)}
        assert conds == set(grid.conditions)
    assert any(j.policy.endswith("/blind/n5/seed42") for j in evals if j.task == "loco_manip")


@pytest.mark.parametrize("name", BUILTIN_GRIDS)
def test_every_builtin_grid_plans_a_train_and_eval_per_cell(name):
    grid = load_grid(name)
    assert all(task in TASK_SPECS for task in grid.tasks)
    chains = plan(grid, Path("/tmp/unused"), Path("."))
    trained = [c for c in chains if c.jobs and c.jobs[0].key.startswith("train/")]
    assert trained and all(any(j.key.startswith("eval/") for j in c.jobs) for c in trained)


def test_paper_grid_is_the_papers_with_three_low_data_seeds():
    grid = load_grid("paper")
    assert grid.encoders == [*PAPER_SIGHTED_ENCODERS, "blind"]  # the paper's six
    assert grid.budgets == [5, 10, 50, 100]
    assert grid.episodes == 100 and grid.preset == "paper"
    assert grid.seeds_for(5) == grid.seeds_for(10) == [42, 43, 44]
    assert grid.seeds_for(50) == grid.seeds_for(100) == [42]
    chains = plan(grid, Path("/tmp/unused"), Path("."))
    trains = [j for c in chains for j in c.jobs if j.key.startswith("train/")]
    assert len(trains) == 2 * 6 * (3 + 3 + 1 + 1)
    assert len({j.run_dir for j in trains}) == len(trains)
    assert all("/runs/" in j.run_dir for j in trains)


def test_user_grid_file_and_its_errors(tmp_path):
    good = tmp_path / "g.yaml"
    good.write_text(
        "tasks: {pick_place: {dataset: d.zarr}}\nencoders: [pointnet]\nbudgets: [5]\n"
        "seeds: [0, 1]\nconditions: [id]\nepisodes: 2\n"
    )
    grid = load_grid(good)
    assert grid.name == "g" and grid.seeds_for(5) == [0, 1]
    assert grid.tasks["pick_place"].dataset_path(tmp_path) == tmp_path / "d.zarr"
    for bad, needle in [
        ("encoders: [pointnett]", "pointnett"),
        ("budgets: [0]", "budgets"),
        ("conditions: [dark]", "dark"),
        ("colour: red", "colour"),
        ("seeds_per_budget: {7: [1]}", "budget 7"),
    ]:
        f = tmp_path / "bad.yaml"
        f.write_text(good.read_text() + bad + "\n")
        with pytest.raises(GridError, match=needle):
            load_grid(f)
    with pytest.raises(GridError, match="neither a built-in"):
        load_grid(tmp_path / "absent.yaml")


def test_curve_steps_train_snapshots_and_evaluate_each(tmp_path):
    """The curves grid: each cell trains with snapshot_steps and evaluates every snapshot
    (into its own eval/) besides the final policy, under every condition."""
    grid = load_grid("curves")
    chains = plan(grid, Path("/tmp/unused"), Path("."))
    cell = next(c for c in chains if c.key == "pick_place/equivdp3/n10/seed42")
    train, *evals = cell.jobs
    assert train.overrides["snapshot_steps"] == grid.curve_steps == [750, 1500, 2250]
    outs = sorted(j.out for j in evals)
    assert len(outs) == (1 + len(grid.curve_steps)) * len(grid.conditions)
    assert f"{train.run_dir}/snapshots/step_0000750/eval/camera" in outs
    assert f"{train.run_dir}/eval/id" in outs
    base = "tasks: {pick_place: {dataset: d.zarr}}\nencoders: [pointnet]\nbudgets: [5]\n"
    base += "seeds: [42]\nconditions: [id]\n"
    for extra, message in (
        ("curve_steps: [0]", "curve_steps"),
        ("train: {snapshot_steps: [5]}", "snapshot_steps"),
    ):
        (tmp_path / "g.yaml").write_text(base + extra + "\n")
        with pytest.raises(GridError, match=message):
            load_grid(tmp_path / "g.yaml")


def test_probes_add_probed_evaluations_with_their_own_keys(tmp_path):
    grid = load_grid("wide")
    assert grid.probes == ["zero", "swap"] and grid.probe_conditions == ["id"]
    chains = plan(grid, Path("/tmp/unused"), Path("."))
    cell = next(c for c in chains if c.key == "pick_place_wide/equivdp3/n10/seed42")
    train, *evals = cell.jobs
    probed = [j for j in evals if j.probe != "none"]
    assert [(j.probe, j.condition) for j in probed] == [("zero", "id"), ("swap", "id")]
    assert probed[0].out == f"{train.run_dir}/probes/zero/eval/id"
    assert probed[0].config().probe == "zero"
    keys = [j.key for j in evals]
    assert len(set(keys)) == len(keys)  # snapshot, probed and plain evaluations apart
    bad = tmp_path / "g.yaml"
    bad.write_text(
        "tasks: {pick_place: {dataset: d.zarr}}\nencoders: [pointnet]\nbudgets: [5]\n"
        "seeds: [42]\nconditions: [id]\nprobes: [blur]\n"
    )
    with pytest.raises(GridError, match="probes"):
        load_grid(bad)


def test_the_blind_control_gets_no_probes():
    chains = plan(load_grid("wide"), Path("/tmp/unused"), Path("."))
    cell = next(c for c in chains if c.key == "pick_place_wide/blind/n10/seed42")
    assert all(j.probe == "none" for j in cell.jobs[1:])
