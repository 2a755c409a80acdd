"""Proof that the planner learns from the cloud: the correct chunk depends only on which
shape (sphere or rod, randomly rotated, translated and scaled) is in view, so a blind
planner can at best guess, while the SIM(3)-invariant encoder should read it off."""

from __future__ import annotations

import numpy as np
import torch

from equivdp3.data import ReplayDataset
from equivdp3.policy import DP3Planner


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


def test_equivdp3_planner_beats_blind(shapes_runs):
    test_set = shapes_runs["test"]
    blind = held_out_error(DP3Planner.from_pretrained(shapes_runs["blind"] / "policy"), test_set)
    sighted = held_out_error(
        DP3Planner.from_pretrained(shapes_runs["equivdp3"] / "policy"), test_set
    )
    print(f"held-out chunk MAE: blind {blind:.3f}, equivdp3 {sighted:.3f}")
    assert blind > 0.3  # the shape is the only cue: without the cloud the planner guesses
    assert sighted <= 0.5 * blind
