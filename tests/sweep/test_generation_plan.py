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
    with pytest.raises(GridError, match="'n'"):
        load_grid(
            tiny_grid(
                tmp_path / "bad.yaml",
                expert_dataset,
                tasks={"pick_place": {"dataset": "x.zarr", "generate": {"sources": "s.zarr"}}},
            )
        )


def test_missing_dataset_stops_before_launch(tmp_path, tiny_grid):
    grid = load_grid(tiny_grid(tmp_path / "g.yaml", tmp_path / "absent.zarr", encoders=["blind"]))
    with pytest.raises(DatasetMissing, match="absent.zarr"):
        run_sweep(grid, make_launcher("local"), tmp_path / "out")
    assert not (tmp_path / "out" / "runs").exists()
