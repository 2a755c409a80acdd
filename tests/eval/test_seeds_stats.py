"""Episode seeds depend on (seed, episode) only; the aggregate's Wilson interval is right."""

from __future__ import annotations

import numpy as np
import pytest

from equivdp3.eval.seeds import episode_seeds
from equivdp3.eval.stats import aggregate, wilson_interval
from equivdp3.records import EpisodeRecord


def test_episode_seeds_match_seedsequence_spawn_and_are_distinct():
    children = np.random.SeedSequence(7).spawn(50)
    for i in (0, 3, 49):
        words = children[i].generate_state(2, np.uint32)
        s = episode_seeds(7, i)
        assert (s.scene, s.planner) == (int(words[0]), int(words[1]))
    scenes = {episode_seeds(7, i).scene for i in range(200)}
    assert len(scenes) == 200
    assert episode_seeds(7, 0) != episode_seeds(8, 0)
    with pytest.raises(ValueError):
        episode_seeds(-1, 0)


def _rec(i, success, subgoals, lat):
    return EpisodeRecord(
        episode=i,
        seed=i,
        task="pick_place",
        condition="id",
        policy_id="p",
        success=success,
        failure_reason=None if success else "timeout",
        length=10 + i,
        subgoals=subgoals,
        chunk_latency_ms=lat,
    )


def test_wilson_and_aggregate():
    # 79 of 100: the paper's cell 79 +- 7.9 (Wilson half-width at n = 100)
    lo, hi = wilson_interval(79, 100)
    assert 100 * (hi - lo) / 2 == pytest.approx(7.9, abs=0.1)
    p, n, z = 0.3, 10, 1.959963984540054
    centre = (p + z * z / (2 * n)) / (1 + z * z / n)
    half = z * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n)) / (1 + z * z / n)
    assert wilson_interval(3, 10) == pytest.approx((centre - half, centre + half), abs=1e-9)
    recs = [
        _rec(0, True, {"pick": 3, "place": 9}, [1.0, 2.0]),
        _rec(1, False, {"pick": 4, "place": None}, [3.0]),
        _rec(2, False, {"pick": None, "place": None}, [4.0, 100.0]),
        _rec(3, True, {"pick": 2, "place": 8}, []),
    ]
    agg = aggregate(recs)
    assert agg["n_episodes"] == 4 and agg["n_success"] == 2 and agg["pc_success"] == 50.0
    assert agg["subgoal_rates"] == {"pick": 0.75, "place": 0.5}
    assert agg["latency_ms"]["median"] == 3.0 and agg["latency_ms"]["n_chunks"] == 5
    assert agg["latency_ms"]["p95"] == pytest.approx(np.percentile([1, 2, 3, 4, 100], 95))
    assert agg["failure_reasons"] == {"timeout": 2}
    assert agg["success_ci95"] == pytest.approx(list(wilson_interval(2, 4)))
