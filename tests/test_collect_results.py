"""scripts/collect_results.py: a sweep's logs, never its weights, into a results folder."""

from __future__ import annotations

import importlib.util
import json
from pathlib import Path

import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "collect_results.py"


def _collect():
    spec = importlib.util.spec_from_file_location("collect_results", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module.collect


def _sweep(root: Path) -> Path:
    run = root / "runs" / "pick_place" / "pointnet" / "n10" / "seed42"
    for rel, text in {
        "config.json": '{"dataset": {"path": "data/pick_place.zarr"}}',
        "train_log.jsonl": "{}\n",
        "policy/config.json": "{}",
        "policy/model.safetensors": "weights",
        "checkpoints/latest.json": "{}",
        "eval/id/episodes.jsonl": "{}\n",
        "eval/id/.lock": "",
    }.items():
        (run / rel).parent.mkdir(parents=True, exist_ok=True)
        (run / rel).write_text(text)
    return run


def test_logs_are_copied_and_weights_checkpoints_and_locks_are_not(tmp_path):
    _sweep(tmp_path / "sweep")
    copied = _collect()(tmp_path / "sweep", tmp_path / "dest")
    names = sorted(p.relative_to(tmp_path / "dest").as_posix() for p in copied)
    run = "runs/pick_place/pointnet/n10/seed42"
    assert names == [
        f"{run}/config.json",
        f"{run}/eval/id/episodes.jsonl",
        f"{run}/policy/config.json",
        f"{run}/train_log.jsonl",
    ]


def test_the_sweep_folders_absolute_paths_become_relative_and_others_are_refused(tmp_path):
    run = _sweep(tmp_path / "sweep")
    sweep = (tmp_path / "sweep").resolve()
    (run / "config.json").write_text(json.dumps({"dataset": f"{sweep}/data/pick_place.zarr"}))
    _collect()(tmp_path / "sweep", tmp_path / "dest")
    copied = tmp_path / "dest" / run.relative_to(tmp_path / "sweep") / "config.json"
    assert json.loads(copied.read_text()) == {"dataset": "data/pick_place.zarr"}
    (run / "eval" / "id" / "episodes.jsonl").write_text('{"video": "/elsewhere/ep0.mp4"}\n')
    with pytest.raises(SystemExit, match="names /elsewhere/ep0.mp4"):
        _collect()(tmp_path / "sweep", tmp_path / "dest2")
