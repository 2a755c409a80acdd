"""Validation split and demonstration budgets, as the paper draws them.

10% of the episodes are held out for validation (a seeded permutation). A budget of n_demo
episodes is a fresh random subset of the training split, drawn from a generator seeded by
(seed, n_demo): budgets are drawn separately (not nested: the 5-demo subset is not the
first five of the 10-demo one), and the subset depends on nothing but the split, the seed
and n_demo, so every encoder trains on the identical episodes.

A random subset of a few demos can leave part of a task's range uncovered, and a planner
then fails there whatever its encoder (docs/learning.md, "Budget subsets"). ``strata`` (one
value per episode, e.g. the box's start x) draws the budget stratified instead: the
training episodes ordered by that value are cut into n_demo groups of near-equal size, and
one episode is drawn from each, with the same seeding. With several values per episode
(e.g. the box's start x and y) the groups are cells of a k-d partition: the episodes are
halved, by count, along the value of widest spread (relative to its range over the training
episodes), and each half again, until there are n_demo cells.
"""

from __future__ import annotations

from collections.abc import Sequence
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
    strata: str | None = None  # what the budget was stratified by (None: a random subset)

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
    n_episodes: int,
    n_demo: int | None,
    val_fraction: float = 0.1,
    seed: int = 42,
    strata: Sequence[float] | None = None,
    strata_name: str | None = None,
) -> Split:
    """The split and the budget subset (n_demo None: the whole training split); ``strata``,
    one value per episode (shape (E,)) or several (shape (E, d)), draws the subset
    stratified by them (``strata_name`` says what they are, for split.json)."""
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
    if strata is None:
        budget = rng.choice(np.asarray(train), size=n_demo, replace=False).tolist()
    else:
        values = np.asarray(strata, dtype=float)
        if values.ndim == 2 and values.shape[1] == 1:
            values = values[:, 0]
        if (
            values.ndim not in (1, 2)
            or len(values) != n_episodes
            or values.size == 0
            or not np.isfinite(values).all()
        ):
            raise ValueError(
                f"strata must hold finite values, one row per episode ({n_episodes}), got "
                f"shape {values.shape}"
            )
        if values.ndim == 1:
            ordered = np.asarray(train)[np.argsort(values[train], kind="stable")]
            groups = np.array_split(ordered, n_demo)
        else:
            span = np.ptp(values[train], axis=0)
            scaled = (values - values[train].min(axis=0)) / np.where(span > 0, span, 1.0)
            groups = _kd_cells(scaled, np.asarray(train), n_demo)
        budget = [int(g[rng.integers(len(g))]) for g in groups]
    return Split(n_episodes, val_fraction, seed, n_demo, train, val, sorted(budget), strata_name)


def _kd_cells(values: np.ndarray, members: np.ndarray, n: int) -> list[np.ndarray]:
    """``members`` (rows of ``values``, at least n) cut into n cells of near-equal count by
    halving along the column of widest spread, recursively."""
    if n == 1:
        return [members]
    axis = int(np.argmax(np.ptp(values[members], axis=0)))
    ordered = members[np.argsort(values[members, axis], kind="stable")]
    left = n // 2
    cut = round(len(ordered) * left / n)
    return _kd_cells(values, ordered[:cut], left) + _kd_cells(values, ordered[cut:], n - left)


def strata_values(episode_meta: Sequence[dict], spec: str) -> np.ndarray:
    """The numbers ``make_split`` stratifies by: one column per comma-separated dotted path
    of ``spec`` (``scene.box_start.0,scene.box_start.1``: the box's start x and y)."""
    paths = [p.strip() for p in spec.split(",")]
    if not all(paths):
        raise KeyError(f"{spec!r} has an empty path; give dotted paths separated by commas")
    return np.column_stack([episode_values(episode_meta, p) for p in paths])


def episode_values(episode_meta: Sequence[dict], path: str) -> list[float]:
    """Each episode's number at a dotted path into its metadata (``scene.box_start.0``: the
    box's start x), for ``make_split``'s strata."""
    values = []
    for index, meta in enumerate(episode_meta):
        value = meta
        for part in path.split("."):
            try:
                value = value[int(part)] if isinstance(value, list) else value[part]
            except (KeyError, IndexError, ValueError, TypeError):
                raise KeyError(
                    f"episode {index}'s metadata has no {path!r} (stuck at {part!r}); "
                    f"its top-level keys: {sorted(meta)}"
                ) from None
        if not isinstance(value, int | float) or isinstance(value, bool):
            raise KeyError(f"episode {index}'s {path!r} is {value!r}, not a number")
        values.append(float(value))
    return values
