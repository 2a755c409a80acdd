"""A tiny real sweep (train a cell for a few gradient steps, evaluate it and the expert on
a couple of short episodes) on the local launcher and on a local Ray instance, then
``equivdp3 report`` over the sweep's output."""

from __future__ import annotations

import json

import pytest

from equivdp3.io import read_jsonl
from equivdp3.sweep.grid import load_grid
from equivdp3.sweep.launchers import make_launcher
from equivdp3.sweep.plan import plan
from equivdp3.sweep.run import run_sweep
from equivdp3.sweep.train_bridge import run_train

TRAIN = {
    "epochs": 2,
    "batch_size": 16,
    "policy": {"down_dims": [32, 64], "step_embed_dim": 32},
}


def _grid(tmp_path, tiny_grid, dataset, encoder, experts):
    return load_grid(
        tiny_grid(
            tmp_path / "g.yaml",
            dataset,
            encoders=[encoder],
            conditions=["id"],
            episodes=2,
            experts=experts,
            train=TRAIN,
        )
    )


def _sweep_and_report(tmp_path, tiny_grid, dataset, launcher, encoder, experts):
    grid = _grid(tmp_path, tiny_grid, dataset, encoder, experts)
    out = tmp_path / "sweep"
    result = run_sweep(grid, launcher, out)
    assert all(o["ok"] for o in result.outcomes), result.outcomes
    assert result.status.finished
    run = out / "runs" / "pick_place" / encoder / "n2" / "seed0"
    config = json.loads((run / "config.json").read_text())
    assert (config["task"], config["encoder"], config["n_demo"], config["seed"]) == (
        "pick_place",
        encoder,
        2,
        0,
    )
    info = json.loads((run / "eval" / "id" / "eval_info.json").read_text())
    assert info["aggregated"]["n_episodes"] == 2 and info["policy_id"].startswith("sha256:")

    from equivdp3.analysis.report import build_report

    build_report(out, tmp_path / "report", figures=False)
    cells = json.loads((tmp_path / "report" / "summary.json").read_text())["cells"]
    cell = cells[f"pick_place/{encoder}/n2/id"]
    assert cell["trials"] == 2 and cell["successes"] == info["aggregated"]["n_success"]
    assert any(k.startswith("pick_place/expert/") for k in cells) == experts
    return out, result


def test_tiny_sweep_local_resumes_training_then_rerun_skips(tmp_path, tiny_grid, expert_dataset):
    # a training run interrupted after its first epoch, as a killed sweep leaves it
    grid = _grid(tmp_path, tiny_grid, expert_dataset, "pointnet", experts=True)
    train_job = plan(grid, tmp_path / "sweep", tmp_path)[0].jobs[0]
    run_train(train_job, stop_after_epochs=1)
    assert not train_job.is_done()

    launcher = make_launcher("local", jobs=2)
    out, result = _sweep_and_report(
        tmp_path, tiny_grid, expert_dataset, launcher, "pointnet", experts=True
    )
    ran = {k: v for o in result.outcomes for k, v in o["jobs"].items()}
    assert ran["train/pick_place/pointnet/n2/seed0"] == "ran"
    log = read_jsonl(out / "runs/pick_place/pointnet/n2/seed0/train_log.jsonl")
    assert [r["epoch"] for r in log] == [1, 2]  # resumed at epoch 2, nothing trained twice
    again = run_sweep(load_grid(tmp_path / "g.yaml"), launcher, out)
    assert again.outcomes == [] and again.status.finished


def test_tiny_sweep_on_local_ray(tmp_path, tiny_grid, expert_dataset):
    pytest.importorskip("ray")
    launcher = make_launcher("ray", init_kwargs={"num_cpus": 2, "include_dashboard": False})
    _sweep_and_report(tmp_path, tiny_grid, expert_dataset, launcher, "blind", experts=False)
