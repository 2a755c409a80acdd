"""Scripted privileged experts: ``experts.make(task, env)`` returns a policy (reset,
n_obs_steps, n_action_steps, predict_action_chunk, select_action) that reads
``env.privileged()``."""

from __future__ import annotations

import importlib

EXPERTS: dict[str, str] = {
    "pick_place": "equivdp3.experts.pick_place:PickPlaceExpert",
    "loco_manip": "equivdp3.experts.loco_manip:LocoManipExpert",
}


def make(task: str, env, **options):
    """The scripted expert for ``task`` driving ``env`` (options go to its constructor)."""
    from equivdp3.experts.exceptions import UnknownExpert

    if task not in EXPERTS:
        raise UnknownExpert(f"no expert for task {task!r}; experts exist for {sorted(EXPERTS)}")
    module, attr = EXPERTS[task].split(":")
    return getattr(importlib.import_module(module), attr)(env, **options)


def record(
    task: str,
    out,
    episodes: int,
    *,
    condition: str = "id",
    seed: int = 0,
    max_attempts: int = 200,
    keep_failures: bool = False,
):
    """Record ``episodes`` successful expert episodes, trying seeds ``seed, seed + 1, ...`` up
    to ``max_attempts``, into a DP3-layout store (``sim.record``; reopening resumes)."""
    from equivdp3 import sim
    from equivdp3.sim.record import record_episodes

    env = sim.make(task, condition=condition)
    return record_episodes(
        out,
        env,
        lambda e: make(task, e),
        range(seed, seed + max_attempts),
        episodes,
        generator=f"expert:{task}",
        keep_failures=keep_failures,
    )
