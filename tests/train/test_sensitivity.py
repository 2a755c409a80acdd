"""The offline sensitivity measure: a planner trained where only the cloud matters moves
its plan with the cloud latent, the blind one (a constant latent) and a cloud-deaf one show
zero, one without a cloud latent has none."""

from __future__ import annotations

import json

import pytest
import torch

from equivdp3.data import DatasetError
from equivdp3.policy import DP3Planner
from equivdp3.train.exceptions import TrainConfigError
from equivdp3.train.sensitivity import (
    FILENAME,
    SensitivityConfig,
    chunk_sensitivity,
    run_sensitivity,
)

FAST = SensitivityConfig(windows=16, directions=2)


def test_a_planner_that_reads_the_shape_is_moved_by_its_cloud(shapes_runs):
    run = shapes_runs["equivdp3"]
    result = run_sensitivity(run, FAST)
    assert result["cloud"] > 2 * result["state"] > 0  # the state is noise in this task
    assert result["ratio"] == pytest.approx(result["cloud"] / result["state"])
    assert result["episodes"] == "val" and result["encoder"] == "equivdp3"
    assert json.loads((run / FILENAME).read_text())["cloud"] == result["cloud"]
    assert run_sensitivity(run, FAST)["cloud"] == result["cloud"]  # seeded: repeatable


def test_the_blind_planner_has_no_cloud_sensitivity(shapes_runs):
    """The paper's blind control: its cloud latent is a constant, so moving the cloud part
    of the conditioning along its (zero) spread changes nothing."""
    result = run_sensitivity(shapes_runs["blind"], FAST)
    assert result["cloud"] == 0.0 and result["ratio"] == 0.0 and result["state"] > 0


def test_a_planner_without_a_cloud_latent_has_none(tiny_planner):
    planner = tiny_planner(encoder="proprio")
    c = planner.config
    points, state = torch.randn(4, c.n_obs_steps, 32, 3), torch.randn(4, c.n_obs_steps, c.state_dim)
    result = chunk_sensitivity(planner, points, state, FAST)
    assert result["cloud"] is None and result["ratio"] is None and result["state"] > 0


def test_a_planner_whose_latent_never_changes_shows_zero(shapes_runs):
    planner = DP3Planner.from_pretrained(shapes_runs["equivdp3"] / "policy")
    points, state = torch.randn(8, 2, 32, 3), torch.randn(8, 2, planner.config.state_dim)
    with torch.no_grad():
        for p in planner.encoder.parameters():
            p.zero_()  # the latent is now the same for every cloud
    result = chunk_sensitivity(planner, points, state, FAST)
    assert result["cloud"] == 0.0 and result["state"] > 0
    assert result["dead_cloud_dims"] == 2 * planner.encoder.latent_dim


def test_refuses_a_dataset_the_run_was_not_split_over(shapes_runs):
    with pytest.raises(DatasetError, match="not the dataset it was trained on"):
        run_sensitivity(shapes_runs["equivdp3"], FAST, dataset=shapes_runs["test"])
    with pytest.raises(TrainConfigError, match="not a trained run"):
        run_sensitivity(shapes_runs["test"], FAST)
    with pytest.raises(TrainConfigError, match="epsilon"):
        SensitivityConfig(epsilon=0)
