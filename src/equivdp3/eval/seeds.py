"""Per-episode seeds derived from one evaluation seed.

Episode ``i`` of an evaluation with seed ``S`` uses the child ``SeedSequence(S,
spawn_key=(i,))``, i.e. exactly ``numpy.random.SeedSequence(S).spawn(n)[i]`` for any
``n > i``, so an episode's seeds depend on ``(S, i)`` alone: not on the number of episodes,
the worker that runs it, the checkpoint or the condition. ID and OOD (and every encoder)
therefore meet matched scenes wherever the condition leaves the scene sampler alone. The
child yields two 32-bit words: the first seeds the scene (``env.reset(seed=...)``), the
second the planner's own sampling noise (diffusion's initial chunk and DDIM noise).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class EpisodeSeeds:
    scene: int
    planner: int


def episode_seeds(seed: int, episode: int) -> EpisodeSeeds:
    if seed < 0 or episode < 0:
        raise ValueError(f"seed and episode must be >= 0, got seed={seed}, episode={episode}")
    words = np.random.SeedSequence(seed, spawn_key=(episode,)).generate_state(2, np.uint32)
    return EpisodeSeeds(scene=int(words[0]), planner=int(words[1]))
