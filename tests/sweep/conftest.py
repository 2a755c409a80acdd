"""Tiny grids for sweep tests: one task, 1 episode of a few control steps per condition."""

from __future__ import annotations

from pathlib import Path

import pytest
import yaml


def write_grid(path: Path, dataset: Path, **overrides) -> Path:
    grid = {
        "name": "tiny",
        "preset": "cpu",
        "tasks": {"pick_place": {"dataset": str(dataset)}},
        "encoders": [],
        "budgets": [2],
        "seeds": [0],
        "conditions": ["id", "camera"],
        "episodes": 1,
        "eval_seed": 0,
        "eval_max_steps": 8,
        "experts": True,
        **overrides,
    }
    path.write_text(yaml.safe_dump(grid))
    return path


@pytest.fixture
def tiny_grid():
    """The grid writer, as a fixture (tests do not import conftest)."""
    return write_grid
