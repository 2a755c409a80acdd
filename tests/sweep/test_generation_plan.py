"""A grid's dataset recipe becomes a generate job, done once the store holds its n episodes;
a missing dataset without a recipe stops the sweep before anything launches."""

from __future__ import annotations

import pytest

from equivdp3.sweep.exceptions import DatasetMissing, GridError
from equivdp3.sweep.grid import load_grid
from equivdp3.sweep.launchers import make_launcher
from equivdp3.sweep.run import plan_all, run_sweep, state_dir_of
from equivdp3.sweep.status import sweep_status


def test_generate_recipe_planned_and_done_by_episode_count(tmp_path, tiny_grid, expert_dataset):
    lau = make_launcher("local")
    for n, state in ((4, "done"), (5, "pending")):
        recipe = {"sources": "sources.zarr", "n": n, "seed": 3}
        grid = load_grid(
            tiny_grid(
                tmp_path / "g.yaml",
                expert_dataset,
                encoders=["pointnet"],
                tasks={"pick_place": {"dataset": str(expert_dataset), "generate": recipe}},
            )
        )
        chains = plan_all(grid, lau, tmp_path / "out", tmp_path)
        assert chains[0].key == "generate/pick_place"
        job = chains[0].jobs[0]
        assert job.sources == str(tmp_path / "sources.zarr") and job.options == {"seed": 3}
        st = sweep_status(chains, state_dir_of(tmp_path / "out"))
        assert st.states["generate/pick_place"] == state
        assert st.states["train/pick_place/pointnet/n2/seed0"] == "pending"
    for recipe, needle in (({"sources": "s.zarr"}, "'recipe'"), ({"n": 3}, "'sources'")):
        with pytest.raises(GridError, match=needle):
            load_grid(
                tiny_grid(
                    tmp_path / "bad.yaml",
                    expert_dataset,
                    tasks={"pick_place": {"dataset": "x.zarr", "generate": recipe}},
                )
            )
    # a named recipe: its episode count, and it must make this task's data
    named = {
        "pick_place": {
            "dataset": str(expert_dataset),
            "generate": {"recipe": "pick_place", "sources": "s.zarr"},
        }
    }
    grid = load_grid(tiny_grid(tmp_path / "r.yaml", expert_dataset, tasks=named))
    job = plan_all(grid, lau, tmp_path / "out", tmp_path)[0].jobs[0]
    assert job.n == 360 and job.options == {"recipe": "pick_place"}
    named["pick_place"]["generate"]["recipe"] = "loco_manip"
    grid = load_grid(tiny_grid(tmp_path / "r.yaml", expert_dataset, tasks=named))
    with pytest.raises(GridError, match="loco_manip"):
        plan_all(grid, lau, tmp_path / "out", tmp_path)


def test_missing_dataset_stops_before_launch(tmp_path, tiny_grid):
    grid = load_grid(tiny_grid(tmp_path / "g.yaml", tmp_path / "absent.zarr", encoders=["blind"]))
    with pytest.raises(DatasetMissing, match="absent.zarr"):
        run_sweep(grid, make_launcher("local"), tmp_path / "out")
    assert not (tmp_path / "out" / "runs").exists()


def test_sweep_generates_a_missing_dataset_first(tmp_path, tiny_grid):
    from equivdp3.data.store import ReplayDataset

    recipe = {"sources": "src.zarr", "n": 1, "make_sources": 1, "seed": 0}
    grid = load_grid(
        tiny_grid(
            tmp_path / "g.yaml",
            tmp_path / "pp.zarr",
            conditions=["id"],
            tasks={"pick_place": {"dataset": "pp.zarr", "generate": recipe}},
        )
    )
    result = run_sweep(grid, make_launcher("local"), tmp_path / "out", data_root=tmp_path)
    assert all(o["ok"] for o in result.outcomes), result.outcomes
    assert [o["chain"] for o in result.outcomes] == ["generate/pick_place", "pick_place/expert"]
    assert ReplayDataset.open(tmp_path / "pp.zarr").n_episodes == 1
    assert result.status.finished
