"""Nearest-source selection by reference-object pose."""

from __future__ import annotations

import numpy as np

from equivdp3.mimicgen.annotation import SubtaskSpan, SubtaskSpec
from equivdp3.mimicgen.config import EpisodeConfig
from equivdp3.mimicgen.select import select_source
from equivdp3.mimicgen.sources import SourceDemo

SPEC = SubtaskSpec("grasp", "box")


def _source(name: str, box_xy, t: int = 3) -> SourceDemo:
    world_T_box = np.tile(np.eye(4), (t, 1, 1))
    world_T_box[:, :2, 3] = box_xy
    return SourceDemo(
        name=name,
        commands=np.zeros((t, 23)),
        world_T_pelvis=np.tile(np.eye(4), (t, 1, 1)),
        world_T_objects={"box": world_T_box},
        spans=(SubtaskSpan(SPEC, 0, t),),
    )


def _pose(x, y):
    out = np.eye(4)
    out[:2, 3] = x, y
    return out


def test_the_nearest_source_is_chosen():
    sources = [_source("a", (0.0, 0.0)), _source("b", (0.3, 0.0)), _source("c", (0.0, 0.3))]
    rng = np.random.default_rng(0)
    config = EpisodeConfig()
    for target, expected in (((0.29, 0.01), "b"), ((0.02, 0.25), "c"), ((0.0, 0.0), "a")):
        picks = {
            select_source(sources, "grasp", "box", _pose(*target), rng, config).name
            for _ in range(20)
        }
        assert picks == {expected}


def test_ties_and_nn_k_spread_the_choice():
    rng = np.random.default_rng(1)
    tied = [_source(n, (0.5, 0.5)) for n in "abc"]  # e.g. the bin, the same in every source
    picks = {
        select_source(tied, "grasp", "box", _pose(0, 0), rng, EpisodeConfig()).name
        for _ in range(60)
    }
    assert picks == {"a", "b", "c"}
    spread = [_source("a", (0.0, 0.0)), _source("b", (0.1, 0.0)), _source("c", (0.9, 0.0))]
    config = EpisodeConfig(nn_k=2)
    picks = {
        select_source(spread, "grasp", "box", _pose(0, 0), rng, config).name for _ in range(60)
    }
    assert picks == {"a", "b"}
