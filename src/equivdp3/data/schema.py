"""What a store says about itself: the root attributes every writer (expert recording,
MimicGen generation) records, so a reader never has to know which one wrote it.

``task``, ``condition``, ``generator`` and ``seeds`` say how the episodes came about;
``units`` and ``frames`` what their numbers mean. Writers add their own sections (MimicGen:
``sources``, ``mimicgen``, ``generation``) beside these.
"""

from __future__ import annotations

import os
from typing import Any

from equivdp3.spec import CONTROL_HZ, TASK_SPECS

UNITS = {"position": "m", "angle": "rad", "quaternion": "wxyz", "time_step_s": 1.0 / CONTROL_HZ}
FRAMES = {
    "point_cloud": "pelvis (perturbed camera frame under condition=camera)",
    "state": "spec.State: wrists and torso in the pelvis frame, base in the world",
    "action": "spec.Command: wrist targets in the pelvis frame",
    "<frame>_pose": "world (x, y, z, qw, qx, qy, qz)",
    "wrist_targets": "pelvis (left 7, right 7)",
    "subtask": "index into the root attribute 'subtasks'",
}


def root_attrs(task: str, condition: str, generator: str, seeds: Any, **extra: Any) -> dict:
    """The root attributes of a new store; ``extra`` holds the writer's own sections."""
    frames = dict(FRAMES)
    if task in TASK_SPECS and TASK_SPECS[task].base_command == "stance":
        frames["action"] += "; entries 16-18 a pelvis goal (x, y, yaw) in the world"
    return {
        "task": task,
        "condition": condition,
        "generator": generator,
        "seeds": seeds,
        "units": dict(UNITS),
        "frames": frames,
        **extra,
    }


def read_attrs(path: str | os.PathLike) -> dict[str, Any]:
    """A store's root attributes, without opening its arrays (raises DatasetError)."""
    from equivdp3.data.store import _open_group

    return dict(_open_group(path, mode="r").attrs.asdict())
