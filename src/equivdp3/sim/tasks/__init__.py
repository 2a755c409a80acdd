"""Task registry: task name -> "module:factory" (imported lazily, so listing tasks is cheap).

A factory takes ``condition=`` plus the task's options and returns a ``G1Env`` subclass.
"""

from __future__ import annotations

import importlib

TASKS: dict[str, str] = {
    "pick_place": "equivdp3.sim.tasks.pick_place:make_pick_place",
    "loco_manip": "equivdp3.sim.tasks.loco_manip:make_loco_manip",
}


def task_factory(name: str):
    from equivdp3.sim.exceptions import UnknownTask

    if name not in TASKS:
        raise UnknownTask(f"task must be one of {sorted(TASKS)}, got {name!r}")
    module, attr = TASKS[name].split(":")
    try:
        return getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as err:
        raise UnknownTask(
            f"task {name!r} is registered but {TASKS[name]} is missing: {err}"
        ) from err
