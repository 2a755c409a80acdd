"""Simulation: MuJoCo scenes, the G1 environment, tasks and conditions.

``equivdp3.sim.make("pick_place", condition="id")`` returns a Gymnasium-style env (see
docs/architecture.md). mujoco is imported only when an env is built.
"""

from __future__ import annotations

from equivdp3.sim.conditions import CONDITIONS


def make(task: str, condition: str = "id", **options):
    """Build the env for ``task`` under ``condition`` (id, ood, camera); options go to the
    task's config (e.g. ``max_steps``, ``box_yaw``)."""
    import numpy as np

    from equivdp3.sim.conditions import sample_conditions
    from equivdp3.sim.tasks import task_factory

    sample_conditions(condition, np.random.default_rng(0))  # UnknownCondition early
    return task_factory(task)(condition=condition, **options)


__all__ = ["CONDITIONS", "make"]
