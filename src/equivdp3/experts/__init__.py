"""Scripted privileged experts: ``experts.make(task, env)`` returns a policy (reset,
n_obs_steps, n_action_steps, predict_action_chunk, select_action) that reads
``env.privileged()``."""

from __future__ import annotations

import importlib

from equivdp3.spec import TASK_SPECS

EXPERTS: dict[str, str] = {name: t.expert for name, t in TASK_SPECS.items()}


SETTLE_STEPS = 30  # after the plan, steps a recorded episode waits for the box to come to rest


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
    to ``max_attempts``, into a DP3-layout store (``sim.record``; reopening resumes). Each
    runs the expert's whole plan (release and retreat), not only up to the first successful
    step, and is kept when the box rests in the bin at its end."""
    from equivdp3 import sim
    from equivdp3.sim.record import record_episodes

    env = sim.make(task, condition=condition, end_on_success=False)
    return record_episodes(
        out,
        env,
        lambda e: make(task, e),
        range(seed, seed + max_attempts),
        episodes,
        generator=f"expert:{task}",
        keep_failures=keep_failures,
        settle_steps=SETTLE_STEPS,
    )
