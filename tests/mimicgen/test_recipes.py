"""The paper's dataset recipes and the generate command's option resolution."""

from __future__ import annotations

import pytest

from equivdp3.mimicgen.config import GenerateConfig
from equivdp3.mimicgen.exceptions import MimicGenError
from equivdp3.mimicgen.generate import run_command
from equivdp3.mimicgen.recipes import RECIPES, get_recipe


def test_paper_recipes():
    assert (RECIPES["loco_manip"].n_sources, RECIPES["loco_manip"].n_episodes) == (1, 200)
    assert (RECIPES["pick_place"].n_sources, RECIPES["pick_place"].n_episodes) == (5, 360)
    record, generate = get_recipe("pick_place").steps("src.zarr", "pp.zarr")
    assert record.startswith("equivdp3 record --task pick_place") and "--episodes 5" in record
    assert "--n 360" in generate and "--sources src.zarr" in generate and "--resume" in generate
    with pytest.raises(MimicGenError, match="no recipe"):
        get_recipe("other")


def test_command_options_are_checked_before_any_work(tmp_path):
    src, out = tmp_path / "src.zarr", tmp_path / "out.zarr"
    with pytest.raises(MimicGenError, match="recipe pick_place is for task"):
        run_command(sources=src, out=out, task="loco_manip", recipe="pick_place")
    with pytest.raises(MimicGenError, match="--task and --n"):
        run_command(sources=src, out=out, task="pick_place")
    with pytest.raises(MimicGenError, match="no source store"):
        run_command(sources=src, out=out, task="pick_place", n=1)
    with pytest.raises(MimicGenError, match="condition must be"):
        GenerateConfig("pick_place", src, out, n=1, condition="night")
    with pytest.raises(MimicGenError, match="workers"):
        GenerateConfig("pick_place", src, out, n=1, workers=0)
    assert GenerateConfig("pick_place", src, out, n=10).attempt_budget == 60
    assert not out.exists()
