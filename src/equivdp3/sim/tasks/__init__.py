"""Task registry: task name (``spec.TASKS``) -> "module:factory", imported lazily so listing
tasks is cheap. A factory takes ``condition=`` plus the task's options and returns a ``G1Env``
subclass.
"""

from __future__ import annotations

import importlib

FACTORIES: dict[str, str] = {
    "pick_place": "equivdp3.sim.tasks.pick_place:make_pick_place",
    "pick_place_wide": "equivdp3.sim.tasks.pick_place:make_pick_place_wide",
    "loco_manip": "equivdp3.sim.tasks.loco_manip:make_loco_manip",
}


def task_factory(name: str):
    from equivdp3.sim.exceptions import UnknownTask

    if name not in FACTORIES:
        raise UnknownTask(f"task must be one of {sorted(FACTORIES)}, got {name!r}")
    module, attr = FACTORIES[name].split(":")
    try:
        return getattr(importlib.import_module(module), attr)
    except (ImportError, AttributeError) as err:
        raise UnknownTask(
            f"task {name!r} is registered but {FACTORIES[name]} is missing: {err}"
        ) from err
