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


def record_expert_dataset(path: Path, episodes: int = 4, steps: int = 24) -> Path:
    """A small real pick_place dataset: the scripted expert's first ``steps`` commands and
    the observations they were issued on (clouds every step), one scene seed per episode."""
    import numpy as np

    from equivdp3 import experts, sim
    from equivdp3.data import DatasetWriter

    env = sim.make("pick_place", "id")
    expert = experts.make("pick_place", env)
    attrs = {
        "task": "pick_place",
        "condition": "id",
        "generator": "tests/sweep/conftest.py: scripted expert, truncated episodes",
        "seeds": list(range(episodes)),
        "units": {"length": "m", "angle": "rad"},
        "frames": {"point_cloud": "pelvis", "state": "pelvis/world", "action": "pelvis"},
    }
    writer = DatasetWriter(path, attrs=attrs)
    for seed in range(episodes):
        obs, _ = env.reset(seed=seed)
        expert.reset()
        clouds, states, actions = [], [], []
        for _ in range(steps):
            action = expert.select_action(obs)
            clouds.append(obs["point_cloud"])
            states.append(obs["state"])
            actions.append(action)
            obs, _, terminated, truncated, _ = env.step(action, capture_cloud=True)
            if terminated or truncated:
                break
        writer.add_episode(np.stack(clouds), np.stack(states), np.stack(actions), {"seed": seed})
    env.close()
    return path


@pytest.fixture(scope="session")
def expert_dataset(tmp_path_factory) -> Path:
    return record_expert_dataset(tmp_path_factory.mktemp("data") / "pick_place.zarr")
