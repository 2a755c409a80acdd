"""Proof that the planner learns from the cloud: the correct chunk depends only on which
shape (sphere or rod, randomly rotated, translated and scaled) is in view, so a blind
planner can at best guess, while the SIM(3)-invariant encoder should read it off."""

from __future__ import annotations

import numpy as np
import torch

from equivdp3.data import ReplayDataset
from equivdp3.io import read_jsonl
from equivdp3.policy import DP3Planner

END_RTOL = 0.1  # measured: 1 % (0.00403 against 0.00407)


def held_out_error(policy: DP3Planner, test_path) -> float:
    """Mean absolute error of the planned chunk at the episode's second step against the
    demonstrated commands, over unseen episodes (new rotations, positions, scales)."""
    test = ReplayDataset.open(test_path)
    errors = []
    for i in range(test.n_episodes):
        ep = test.episode(i)
        history = [{"point_cloud": ep["point_cloud"][k], "state": ep["state"][k]} for k in (0, 1)]
        chunk = policy.predict_action_chunk(history, generator=torch.Generator().manual_seed(i))
        errors.append(np.abs(chunk - ep["action"][1:9]).mean())
    return float(np.mean(errors))


def _error(shapes_runs, name: str) -> float:
    return held_out_error(
        DP3Planner.from_pretrained(shapes_runs[name] / "policy"), shapes_runs["test"]
    )


def test_equivdp3_planner_beats_blind(shapes_runs):
    blind, sighted = _error(shapes_runs, "blind"), _error(shapes_runs, "equivdp3")
    print(f"held-out chunk MAE: blind {blind:.3f}, equivdp3 {sighted:.3f}")
    assert blind > 0.3  # the shape is the only cue: without the cloud the planner guesses
    assert sighted <= 0.5 * blind


def test_the_graph_on_pool_winners_trains_like_the_graph_on_every_point(shapes_runs):
    """Training's fast path (``winners_backward``) against the plain graph, same seed: the
    first epoch's loss agrees to round-off; after it, round-off compounds through Adam and
    the two runs take different paths (single epochs differed up to 3x, when one spiked),
    so the end of the curve is compared (mean of the last three epochs), and both planners
    must learn the task."""
    curves = [
        [r["train_loss"] for r in read_jsonl(shapes_runs[name] / "train_log.jsonl")]
        for name in ("equivdp3", "equivdp3_plain")
    ]
    print("per-epoch loss, fast vs plain:", curves)
    np.testing.assert_allclose(curves[0][0], curves[1][0], rtol=1e-4)
    np.testing.assert_allclose(np.mean(curves[0][-3:]), np.mean(curves[1][-3:]), rtol=END_RTOL)
    blind = _error(shapes_runs, "blind")
    assert _error(shapes_runs, "equivdp3_plain") <= 0.5 * blind
