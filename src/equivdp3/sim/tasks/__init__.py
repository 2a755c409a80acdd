"""Task registry: task name -> "module:factory" (``spec.TASK_SPECS``), imported lazily so
listing tasks is cheap. A factory takes ``condition=`` plus the task's options and returns a
``G1Env`` subclass.
"""

from __future__ import annotations

import importlib

from equivdp3.spec import TASK_SPECS

FACTORIES: dict[str, str] = {name: t.env for name, t in TASK_SPECS.items()}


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
