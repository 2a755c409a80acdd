"""Proof that the planner learns from the cloud: the correct chunk depends only on which
shape (sphere or rod, randomly rotated, translated and scaled) is in view, so a blind
planner can at best guess, while the SIM(3)-invariant encoder should read it off."""

from __future__ import annotations

import numpy as np
import pytest
import torch
from synthetic import make_shapes_dataset

from equivdp3.data import ReplayDataset
from equivdp3.policy import DP3Planner
from equivdp3.train import make_config, train

N_POINTS = 32


@pytest.fixture(scope="module")
def shapes(tmp_path_factory):
    root = tmp_path_factory.mktemp("shapes")
    train_set = make_shapes_dataset(root / "train.zarr", n_episodes=24, n_points=N_POINTS)
    test_set = make_shapes_dataset(root / "test.zarr", n_episodes=16, n_points=N_POINTS, seed=1)
    return root, train_set, test_set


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


def train_and_measure(shapes, encoder: str) -> float:
    root, train_set, test_set = shapes
    cfg = make_config(
        train_set,
        root / encoder,
        encoder=encoder,
        preset="cpu",
        epochs=12,
        batch_size=16,
        lr=1e-3,
        warmup_steps=10,
        policy_overrides={"down_dims": (32, 64, 128), "step_embed_dim": 32},
    )
    run = train(cfg, progress=False)
    return held_out_error(DP3Planner.from_pretrained(run / "policy"), test_set)


def test_equivdp3_planner_beats_blind(shapes):
    blind = train_and_measure(shapes, "blind")
    sighted = train_and_measure(shapes, "equivdp3")
    print(f"held-out chunk MAE: blind {blind:.3f}, equivdp3 {sighted:.3f}")
    assert blind > 0.3  # the shape is the only cue: without the cloud the planner guesses
    assert sighted <= 0.5 * blind
