"""Validation split and demonstration budgets, as the paper draws them.

10% of the episodes are held out for validation (a seeded permutation). A budget of n_demo
episodes is a fresh random subset of the training split, drawn from a generator seeded by
(seed, n_demo): budgets are drawn separately (not nested: the 5-demo subset is not the
first five of the 10-demo one), and the subset depends on nothing but the split, the seed
and n_demo, so every encoder trains on the identical episodes.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from equivdp3.data.exceptions import NotEnoughEpisodes


@dataclass(frozen=True)
class Split:
    n_episodes: int
    val_fraction: float
    seed: int
    n_demo: int
    train: list[int]
    val: list[int]
    budget: list[int]

    def to_dict(self) -> dict:
        return asdict(self)


def train_val_split(n_episodes: int, val_fraction: float = 0.1, seed: int = 42):
    """(train, val) sorted episode indices; round(val_fraction * E) held out (at least one
    when E >= 2 and val_fraction > 0)."""
    if not 0.0 <= val_fraction < 1.0:
        raise ValueError(f"val_fraction must be in [0, 1), got {val_fraction}")
    n_val = int(round(val_fraction * n_episodes))
    if val_fraction > 0 and n_episodes >= 2:
        n_val = max(n_val, 1)
    perm = np.random.default_rng(seed).permutation(n_episodes)
    return sorted(perm[n_val:].tolist()), sorted(perm[:n_val].tolist())


def make_split(
    n_episodes: int, n_demo: int | None, val_fraction: float = 0.1, seed: int = 42
) -> Split:
    """The split and the budget subset (n_demo None: the whole training split)."""
    train, val = train_val_split(n_episodes, val_fraction, seed)
    if n_demo is None:
        n_demo = len(train)
    if n_demo < 1:
        raise ValueError(f"n_demo must be >= 1, got {n_demo}")
    if n_demo > len(train):
        raise NotEnoughEpisodes(
            f"a budget of n_demo={n_demo} needs {n_demo} training episodes, but the store's "
            f"{n_episodes} episodes leave {len(train)} after holding out {len(val)} for "
            "validation; generate more demonstrations or lower --n-demo",
            array="meta/episode_ends",
        )
    rng = np.random.default_rng([seed, n_demo])
    budget = sorted(rng.choice(np.asarray(train), size=n_demo, replace=False).tolist())
    return Split(n_episodes, val_fraction, seed, n_demo, train, val, budget)
