"""Source selection per subtask: the source whose reference object was nearest.

MimicGen's object-based selection ranks the sources by the distance between the reference
object's pose at the subtask's start in the source and now, ``||dp|| + w * angle``
(``retarget.pose_distance``), and draws uniformly among the ``nn_k`` nearest (``nn_k = 1``:
always the nearest; ties keep the sources' order).
"""

from __future__ import annotations

import numpy as np

from equivdp3.mimicgen.config import EpisodeConfig
from equivdp3.mimicgen.exceptions import SourceError
from equivdp3.mimicgen.retarget import pose_distance
from equivdp3.mimicgen.sources import SourceDemo


def rank_sources(
    sources: list[SourceDemo],
    subtask: str,
    frame: str,
    world_T_obj_new: np.ndarray,
    rot_weight: float = 1.0,
) -> list[int]:
    """Source indices, nearest first."""
    if not sources:
        raise SourceError("no source demonstrations to select from")
    dists = [
        pose_distance(src.frame_pose(frame, src.span(subtask).start), world_T_obj_new, rot_weight)
        for src in sources
    ]
    return [int(i) for i in np.argsort(dists, kind="stable")]


def select_source(
    sources: list[SourceDemo],
    subtask: str,
    frame: str,
    world_T_obj_new: np.ndarray,
    rng: np.random.Generator,
    config: EpisodeConfig,
) -> SourceDemo:
    """One source for this subtask; always draws one number from ``rng`` (reproducible)."""
    order = rank_sources(sources, subtask, frame, world_T_obj_new, config.rot_weight)
    k = min(config.nn_k, len(order))
    return sources[order[int(rng.integers(k))]]
