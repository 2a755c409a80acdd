"""Scripted privileged expert for Task 2 (fixed-base bimanual pick-and-place).

Segments (wrist link targets; ``box`` is the gravity-aligned box frame, ``bin`` the bin frame
at its floor's top centre; the hand capsule's centre sits 0.075 m ahead of the wrist link):

    approach  over    box   x = -back, y = +-(w/2 + r + pre), z = h/2 + over (left only)
              down    box   x = -back, y = +-(w/2 + r + pre), z = +above
              beside  box   y = +-(w/2 + r + pre), z = 0
    grasp     squeeze box   y = +-(w/2 + r - squeeze), z = 0       (hands closed)
    lift      lift    box   the squeeze targets raised by ``lift``  (frame read at lift start)
    carry     carry   bin   the box centre over the bin centre, bottom ``clearance`` above walls
    place     lower   bin   the box bottom at the bin floor minus ``press`` (wrists sag)
              release bin   y = +-(w/2 + r + open)                  (hands open)
              retreat bin   released targets raised by ``retreat``

The squeeze 3 cm inside each face follows the measured recipe (docs/reference.md, "Palm
friction grasp": about 25 N per palm; a 1 cm squeeze drops the box); the pre-grasp is 3 cm
outside (4 cm in that recipe) to stay inside the arms' reach. Only the outer palm (the left
one, or the right one where the layout is mirrored: the box right of the pelvis) passes over
the box: it starts above it.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from equivdp3 import geometry as tf
from equivdp3.experts.exceptions import ExpertError
from equivdp3.experts.segments import Segment, SegmentExpert

HAND_RADIUS = 0.05  # the hand collision capsule
CAPSULE_AHEAD = 0.075  # capsule centre ahead of the wrist link origin along its x axis


@dataclass(frozen=True)
class PickPlaceExpertConfig:
    pre: float = 0.03
    squeeze: float = 0.03
    above: float = 0.03
    back: float = 0.0
    over: float = 0.08  # palms this far above the box top while moving out over it
    lift: float = 0.12
    clearance: float = 0.03
    press: float = 0.015
    open: float = 0.03
    retreat: float = 0.08
    sag: float = 0.01  # wrists sag about 1 cm under the load; aim that much higher
    speed_steps: dict[str, int] | None = None  # per-segment step overrides

    def __post_init__(self) -> None:
        for name in ("pre", "squeeze", "above", "lift", "clearance", "open", "retreat"):
            if getattr(self, name) < 0:
                raise ExpertError(f"PickPlaceExpertConfig.{name} must be >= 0")


def _wrists(x: float, half_gap: float, z: float) -> tuple[np.ndarray, np.ndarray]:
    """Left (+y) and right (-y) wrist targets in an object frame, wrist axes = frame axes."""
    return tf.make_T([x, half_gap, z], np.eye(3)), tf.make_T([x, -half_gap, z], np.eye(3))


class PickPlaceExpert(SegmentExpert):
    """``experts.make("pick_place", env)``."""

    STEPS = {
        "over": 25,
        "down": 20,
        "beside": 20,
        "squeeze": 20,
        "lift": 30,
        "carry": 50,
        "lower": 30,
        "release": 20,
        "retreat": 20,
    }
    HOLDS = {
        "over": 0,
        "down": 0,
        "beside": 5,
        "squeeze": 15,
        "lift": 5,
        "carry": 10,
        "lower": 10,
        "release": 10,
        "retreat": 0,
    }

    def __init__(self, env, config: PickPlaceExpertConfig | None = None, n_action_steps: int = 8):
        self.config = config or PickPlaceExpertConfig()
        super().__init__(env, n_action_steps=n_action_steps)

    def plan(self, privileged: dict[str, Any]) -> list[Segment]:
        c = self.config
        w, _, h = privileged["box_size"][0], privileged["box_size"][1], privileged["box_size"][2]
        half_y = privileged["box_size"][1] / 2
        x = -CAPSULE_AHEAD
        steps = {**self.STEPS, **(c.speed_steps or {})}
        out_gap = half_y + HAND_RADIUS + c.pre
        in_gap = half_y + HAND_RADIUS - c.squeeze
        open_gap = half_y + HAND_RADIUS + c.open
        bin_walls = privileged["bin_inner_size"][2]
        carry_z = h / 2 + bin_walls + c.clearance + c.sag
        lower_z = h / 2 - c.press + c.sag
        del w

        def seg(name, subtask, frame, gap, z, hands):
            left, right = _wrists(x, gap, z)
            return Segment(name, subtask, frame, left, right, hands, steps[name], self.HOLDS[name])

        # only the outer palm passes over the box (it starts above it); the inner one, on the
        # bin side, goes straight down beside the box: reaching inwards high up it gets stuck
        high = _wrists(x - c.back, out_gap, h / 2 + c.over)
        down = _wrists(x - c.back, out_gap, c.above)
        box_on_right = privileged["world_T_box_upright"][1, 3] < 0  # world = pelvis frame
        over = (down[0], high[1]) if box_on_right else (high[0], down[1])
        opened = (0.0, 0.0)
        return [
            Segment("over", "approach", "box_upright", *over, opened, steps["over"]),
            Segment("down", "approach", "box_upright", *down, opened, steps["down"]),
            seg("beside", "approach", "box_upright", out_gap, 0.0, (0.0, 0.0)),
            seg("squeeze", "grasp", "box_upright", in_gap, 0.0, (1.0, 1.0)),
            seg("lift", "lift", "box_upright", in_gap, c.lift + c.sag, (1.0, 1.0)),
            seg("carry", "carry", "bin", in_gap, carry_z, (1.0, 1.0)),
            seg("lower", "place", "bin", in_gap, lower_z, (1.0, 1.0)),
            seg("release", "place", "bin", open_gap, lower_z, (0.0, 0.0)),
            seg("retreat", "place", "bin", open_gap, lower_z + c.retreat, (0.0, 0.0)),
        ]
