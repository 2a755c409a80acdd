"""Navigation subtasks (Task 1): walk to the source's stance, re-targeted to the new scene.

Wrist targets transform rigidly with an object, but a walk does not: the source's base
velocities only reproduce its path from its own start pose, through a locomotion policy that
under-shoots speed and turns (docs/reference.md, "Carrying while walking"), so replayed
open-loop they end anywhere. What a navigation segment *achieves* is a stance relative to an
object, and that is what is re-targeted (docs/mimicgen.md):

    moved = pelvis:  frame_T_goal = inv(P(world_T_obj_src)) @ P(world_T_pelvis_src[end])
    moved = box:     frame_T_goal = inv(P(world_T_obj_src)) @ P(world_T_box_src[end])

with ``P`` the planar projection (x, y, yaw), ``world_T_obj_src`` the reference object at the
subtask's start in the source (``box_upright``, ``bin``, or the pelvis itself for a step back)
and ``[end]`` the subtask's last source step. The new episode's goal is
``world_T_obj_new @ frame_T_goal`` (= ``retarget_stance``), reached by the Task 1 expert's own
closed-loop walk (``experts.loco_manip.Navigate``), so generated walks are as reliable as the
expert's. The wrists hold their last command in the pelvis frame while walking, as in the
source; the noise is added to them, not to the base velocities (closed-loop).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from equivdp3.experts.loco_manip import LocoManipExpert, Navigate
from equivdp3.geometry import inv_T, planar, planar_T
from equivdp3.mimicgen.exceptions import AnnotationError
from equivdp3.spec import Command

C = Command


def stance_goal(world_T_obj_src: np.ndarray, world_T_moved_src_end: np.ndarray) -> np.ndarray:
    """``frame_T_goal``: the source's final stance (planar) relative to its reference object."""
    world_T_obj = planar_T(*planar(world_T_obj_src))
    return inv_T(world_T_obj) @ planar_T(*planar(world_T_moved_src_end))


class StanceWalker(LocoManipExpert):
    """The Task 1 expert's walking controller for one re-targeted ``Navigate`` at a time.

    Speed limits, step limits and what is moved (the pelvis, or the carried box) come from
    the expert's own plan, by segment name; the goal comes from the source."""

    def __init__(self, env, config=None) -> None:
        self._nav: Navigate | None = None
        super().__init__(env, config)

    def plan(self, privileged) -> list:
        return [self._nav]

    def retargeted(self, name: str, frame: str, src, world_T_obj_src, stop: int) -> Navigate:
        """The expert's ``Navigate`` called ``name``, aimed at the source's stance at step
        ``stop - 1`` relative to ``frame`` (``world_T_obj_src``: at the subtask's start)."""
        templates = {
            seg.name: seg
            for seg in LocoManipExpert.plan(self, self.env.privileged())
            if isinstance(seg, Navigate)
        }
        if name not in templates:
            raise AnnotationError(
                f"the source's navigation segment {name!r} is not in the Task 1 expert's plan "
                f"({sorted(templates)}); record the source with the current expert"
            )
        template = templates[name]
        moved_end = (
            src.frame_pose("box_upright", stop - 1)
            if template.moved == "box"
            else src.world_T_pelvis[stop - 1]
        )
        return replace(template, frame=frame, frame_T_goal=stance_goal(world_T_obj_src, moved_end))

    def walk(self, execution, nav: Navigate, hold: np.ndarray, noisy) -> np.ndarray:
        """Step ``execution`` until ``nav``'s goal is reached (or its step limit): base
        entries from the controller (velocities, or the stance goal), everything else from
        ``hold``, wrists with noise. Returns the base entries to hold afterwards: zero
        velocity, or the goal reached."""
        self.reset()
        self._nav = nav
        self._goal = (hold[C.LEFT_WRIST].copy(), hold[C.RIGHT_WRIST].copy())
        base = np.zeros(3)
        while not self.done and not execution.done:
            base = self.select_action(execution.obs)[C.BASE_VEL]
            cmd = hold.copy()
            cmd[C.BASE_VEL] = base
            execution.step(noisy(cmd))
        return np.zeros(3) if not self.stance_commands else base
