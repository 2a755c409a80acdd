"""Subtask annotation: which source steps form each MimicGen subtask, relative to which object.

MimicGen splits a source demonstration at subtask end signals and re-targets each piece to
its own reference object. Here the signals are the scripted expert's segment log (recorded
with each source episode): a subtask is a run of consecutive expert segments and ends at the
last step of its last segment. The object reference per subtask follows IsaacLab Mimic's
``SubTaskConfig(object_ref=...)``:

- ``arm`` subtasks re-target the wrist targets with the reference object's pose at the
  subtask's start (``box_upright``: the gravity-aligned box frame; ``bin``; ``pelvis``: the
  pelvis pose at the subtask's start, for body-relative motions such as a walking pose);
- ``navigate`` subtasks (Task 1) re-target the stance the source walked to, and a closed-loop
  walk reaches it (docs/mimicgen.md explains why the source velocities are not replayed).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

from equivdp3.mimicgen.exceptions import AnnotationError
from equivdp3.spec import TASK_SPECS

SubtaskKind = Literal["arm", "navigate"]


@dataclass(frozen=True)
class SubtaskSpec:
    """One MimicGen subtask: reference ``frame``, ``kind``, and the expert segments it spans.

    ``segments`` names the expert segments (consecutive in the log); empty means every
    segment the expert logged under the subtask called ``name``.
    """

    name: str
    frame: str  # a key ``world_T_<frame>`` of env.privileged(), or "pelvis"
    kind: SubtaskKind = "arm"
    segments: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.kind not in ("arm", "navigate"):
            raise AnnotationError(f"subtask {self.name!r}: kind must be arm or navigate")

    def matches(self, entry) -> bool:
        name, subtask = entry[0], entry[1]
        return name in self.segments if self.segments else subtask == self.name


@dataclass(frozen=True)
class SubtaskSpan:
    """Where a subtask lies in one source episode: command indices ``[start, stop)``, and
    its expert segments as ``(name, start, stop)`` (navigation re-targets each one's end)."""

    spec: SubtaskSpec
    start: int
    stop: int
    segments: tuple[tuple[str, int, int], ...] = ()


# Task 2 (fixed base): the expert's own subtasks (experts/pick_place.py).
PICK_PLACE_SUBTASKS: tuple[SubtaskSpec, ...] = (
    SubtaskSpec("approach", "box_upright"),
    SubtaskSpec("grasp", "box_upright"),
    SubtaskSpec("lift", "box_upright"),
    SubtaskSpec("carry", "bin"),
    SubtaskSpec("place", "bin"),
)

# Task 1 (walking): the expert's approach and carry mix arm and walking segments, so they are
# split at segment level into arm and navigation subtasks (experts/loco_manip.py).
LOCO_MANIP_SUBTASKS: tuple[SubtaskSpec, ...] = (
    SubtaskSpec("ready", "pelvis", "arm", ("ready",)),
    SubtaskSpec("walk_to_box", "box_upright", "navigate", ("approach", "engage")),
    SubtaskSpec("grasp", "box_upright", "arm", ("pregrasp", "squeeze", "lift")),
    SubtaskSpec("back_off", "pelvis", "navigate", ("back_off",)),
    SubtaskSpec("carry", "bin", "navigate", ("carry",)),
    SubtaskSpec("place", "bin", "arm", ("lower", "release")),
)

_FAMILIES = {"pick_place": PICK_PLACE_SUBTASKS, "loco_manip": LOCO_MANIP_SUBTASKS}
SUBTASKS: dict[str, tuple[SubtaskSpec, ...]] = {
    name: _FAMILIES[t.family] for name, t in TASK_SPECS.items()
}


def subtasks_for(task: str) -> tuple[SubtaskSpec, ...]:
    if task not in SUBTASKS:
        raise AnnotationError(f"no subtask annotation for task {task!r}; known: {sorted(SUBTASKS)}")
    return SUBTASKS[task]


def annotate(
    segment_log: list, n_steps: int, specs: tuple[SubtaskSpec, ...]
) -> tuple[SubtaskSpan, ...]:
    """Split a source episode of ``n_steps`` commands into subtask spans.

    ``segment_log`` holds the expert's ``(name, subtask, first, last)`` entries (1-based,
    inclusive steps), in order. Each spec takes the maximal run of consecutive entries it
    matches; the spans tile ``[0, n_steps)``: a subtask starts where the previous one
    stopped and stops after its last segment's last step (its end signal); the last subtask
    takes the rest of the episode (it may stop early at success, and the source's final hold
    belongs to it).
    """
    log = [tuple(entry) for entry in segment_log]
    spans, start, i = [], 0, 0
    for k, spec in enumerate(specs):
        j = i
        while j < len(log) and spec.matches(log[j]):
            j += 1
        if j == i:
            found = [e[:2] for e in log]
            raise AnnotationError(
                f"subtask {spec.name!r} matches no segment at position {i} of the source's "
                f"segment log {found}; record the source with the task's current expert, or "
                "update mimicgen/annotation.py"
            )
        last = k == len(specs) - 1
        stop = n_steps if last else min(int(log[j - 1][3]), n_steps)
        if stop <= start:
            raise AnnotationError(
                f"subtask {spec.name!r} is empty in the source (steps {start}..{stop}): the "
                "source episode ended before it; use successful, complete source episodes"
            )
        bounds, seg_start = [], start
        for entry in log[i:j]:
            seg_stop = stop if entry is log[j - 1] else min(int(entry[3]), n_steps)
            bounds.append((str(entry[0]), seg_start, max(seg_stop, seg_start)))
            seg_start = max(seg_stop, seg_start)
        spans.append(SubtaskSpan(spec, start, stop, tuple(bounds)))
        start, i = stop, j
    if i != len(log):
        raise AnnotationError(
            f"the source's segments {[e[0] for e in log[i:]]} belong to no subtask of the "
            "annotation; update mimicgen/annotation.py"
        )
    return tuple(spans)
