"""Source selection per subtask: the source whose reference object was nearest.

MimicGen's object-based selection ranks the sources by the distance between the reference
object's pose at the subtask's start in the source and now, ``||dp|| + w * angle``
(``retarget.pose_distance``), and draws uniformly among the ``nn_k`` nearest (``nn_k = 1``:
the nearest). Sources tied with the nearest (distance within ``TIE``, e.g. every source for the
bin, which never moves) are all candidates, so ties do not always pick the first source.
"""

from __future__ import annotations

import numpy as np

from equivdp3.mimicgen.config import EpisodeConfig
from equivdp3.mimicgen.exceptions import SourceError
from equivdp3.mimicgen.retarget import pose_distance
from equivdp3.mimicgen.sources import SourceDemo

TIE = 1e-3  # metres (+ rot_weight * radians): closer than this counts as equally near


def source_distances(
    sources: list[SourceDemo],
    subtask: str,
    frame: str,
    world_T_obj_new: np.ndarray,
    rot_weight: float = 1.0,
) -> np.ndarray:
    """Each source's object-pose distance to the new scene at this subtask's start."""
    if not sources:
        raise SourceError("no source demonstrations to select from")
    return np.array(
        [
            pose_distance(
                src.frame_pose(frame, src.span(subtask).start), world_T_obj_new, rot_weight
            )
            for src in sources
        ]
    )


def select_source(
    sources: list[SourceDemo],
    subtask: str,
    frame: str,
    world_T_obj_new: np.ndarray,
    rng: np.random.Generator,
    config: EpisodeConfig,
) -> SourceDemo:
    """One source for this subtask; always draws one number from ``rng`` (reproducible)."""
    dists = source_distances(sources, subtask, frame, world_T_obj_new, config.rot_weight)
    order = np.argsort(dists, kind="stable")
    tied = int(np.count_nonzero(dists <= dists[order[0]] + TIE))
    k = min(max(config.nn_k, tied), len(order))
    return sources[int(order[int(rng.integers(k))])]
