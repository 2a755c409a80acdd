"""The contracts every module shares: the 23-d command, the 28-d state, frames and quaternions.

Frames: wrist targets and observed wrist poses are in the pelvis frame; the base pose is in the
world frame; the point cloud is egocentric (pelvis frame). Quaternions are (w, x, y, z) with
w >= 0. Use these names, never bare indices.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, Protocol, runtime_checkable

import numpy as np

COMMAND_DIM = 23
STATE_DIM = 28
NUM_POINTS = 1024
CONTROL_HZ = 50
PHYSICS_DT = 0.005
SUBSTEPS = 4


BASE_COMMANDS = ("velocity", "stance")


@dataclass(frozen=True)
class TaskSpec:
    """Everything the layers need to know about a task, registered once (``TASK_SPECS``).
    The modules behind it are named ("module:attr"), not imported: this is the bottom layer,
    and the simulator's registry, the experts' and the report's labels read them from here.

    ``family``: the task the variant re-uses the subtask annotation and expert of.
    ``sources`` / ``episodes``: its dataset recipe (expert sources, MimicGen episodes; the
    paper's sizes for its tasks).
    ``base_command``: what command entries 16-18 are: ``"velocity"`` (vx, vy, wz for the
    locomotion policy, the paper's) or ``"stance"`` (a pelvis goal x, y, yaw in the world,
    walked to by ``robot.stance.StanceTracker`` in the low level; ``Command.BASE_GOAL``).
    ``world_goal_subtasks``: a stance task's subtasks whose pelvis goal is a fixed place in
    the world (the bin); a planner with ``goal_frame`` "subtask", "keypoint" or
    "keypoint_world" predicts the goal as recorded there and relative to the pelvis or a
    keypoint in the other subtasks (policy/goal_frame.py).
    """

    name: str
    label: str  # short, for table rows
    title: str  # for section headings
    subgoals: tuple[str, ...]
    env: str  # the factory ``sim.make`` calls
    expert: str  # the scripted expert class
    family: str
    sources: int
    episodes: int
    paper: bool = False  # one of the paper's two tasks (not a variant beyond it)
    base_command: str = "velocity"
    world_goal_subtasks: tuple[str, ...] = ()

    def __post_init__(self) -> None:
        if self.base_command not in BASE_COMMANDS:
            raise ValueError(f"TaskSpec.base_command must be one of {BASE_COMMANDS}")
        if self.world_goal_subtasks and self.base_command != "stance":
            raise ValueError("TaskSpec.world_goal_subtasks needs base_command='stance'")


_PICK_PLACE = "equivdp3.sim.tasks.pick_place"
_CARRY_TO_BIN = ("carry", "place")  # Task 1's subtasks after the lift walk to the fixed bin
_PICK_PLACE_EXPERT = "equivdp3.experts.pick_place:PickPlaceExpert"


def _task1_stance(name: str, label: str, what: str, factory: str) -> TaskSpec:
    """A Task 1 variant beyond the paper whose command entries 16-18 are a pelvis goal."""
    return TaskSpec(
        name,
        label,
        f"{label} (loco-manipulation, {what})",
        ("sg1", "sg2", "sg3", "sg4"),
        f"equivdp3.sim.tasks.loco_manip:{factory}",
        "equivdp3.experts.loco_manip:LocoManipExpert",
        family="loco_manip",
        sources=1,
        episodes=200,
        base_command="stance",
        world_goal_subtasks=_CARRY_TO_BIN,
    )


TASK_SPECS: dict[str, TaskSpec] = {
    t.name: t
    for t in (
        TaskSpec(
            "loco_manip",
            "Task 1",
            "Task 1 (loco-manipulation)",
            ("sg1", "sg2", "sg3", "sg4"),
            "equivdp3.sim.tasks.loco_manip:make_loco_manip",
            "equivdp3.experts.loco_manip:LocoManipExpert",
            family="loco_manip",
            sources=1,
            episodes=200,
            paper=True,
        ),
        TaskSpec(
            "pick_place",
            "Task 2",
            "Task 2 (pick-and-place)",
            ("pick", "place"),
            f"{_PICK_PLACE}:make_pick_place",
            _PICK_PLACE_EXPERT,
            family="pick_place",
            sources=5,
            episodes=360,
            paper=True,
        ),
        TaskSpec(
            "pick_place_wide",
            "Task 2 wide",
            "Task 2 wide (pick-and-place, wide box poses)",
            ("pick", "place"),
            f"{_PICK_PLACE}:make_pick_place_wide",
            _PICK_PLACE_EXPERT,
            family="pick_place",
            sources=5,
            episodes=360,
        ),
        TaskSpec(
            "pick_place_sides",
            "Task 2 sides",
            "Task 2 sides (pick-and-place, box and bin swap sides)",
            ("pick", "place"),
            f"{_PICK_PLACE}:make_pick_place_sides",
            _PICK_PLACE_EXPERT,
            family="pick_place",
            sources=6,  # both layouts among them (seeds 0-5: 4 paper, 2 mirrored)
            episodes=360,
        ),
        TaskSpec(
            "pick_place_goal",
            "Task 2 goal",
            "Task 2 goal (pick-and-place, the bin drawn per episode, box resting in it)",
            ("pick", "place"),
            "equivdp3.sim.tasks.pick_place_goal:make_pick_place_goal",
            _PICK_PLACE_EXPERT,
            family="pick_place",
            sources=6,
            episodes=360,
        ),
        TaskSpec(
            "pick_place_goal_tight",
            "Task 2 goal tight",
            "Task 2 goal tight (the bin drawn per episode and snug around the box)",
            ("pick", "place"),
            "equivdp3.sim.tasks.pick_place_goal_tight:make_pick_place_goal_tight",
            _PICK_PLACE_EXPERT,
            family="pick_place",
            sources=6,
            episodes=360,
        ),
        TaskSpec(
            "pick_place_goal_oneside",
            "Task 2 goal one side",
            "Task 2 goal one side (the snug bin drawn per episode, always on the right)",
            ("pick", "place"),
            "equivdp3.sim.tasks.pick_place_goal_oneside:make_pick_place_goal_oneside",
            _PICK_PLACE_EXPERT,
            family="pick_place",
            sources=6,
            episodes=360,
        ),
        _task1_stance(
            "loco_manip_stance", "Task 1 stance", "pelvis-goal commands", "make_loco_manip_stance"
        ),
        _task1_stance(
            "loco_manip_wide",
            "Task 1 wide",
            "stance commands, box anywhere along the shelf",
            "make_loco_manip_wide",
        ),
        _task1_stance(
            "loco_manip_long",
            "Task 1 long",
            "stance commands, box along a 1.3 m shelf",
            "make_loco_manip_long",
        ),
        _task1_stance(
            "loco_manip_deep",
            "Task 1 deep",
            "stance commands, the long shelf at a distance drawn per episode",
            "make_loco_manip_deep",
        ),
    )
}
# the one list of names every layer validates against
TASKS = tuple(TASK_SPECS)
PAPER_TASKS = tuple(name for name, t in TASK_SPECS.items() if t.paper)
CONDITIONS = ("id", "ood", "camera")
# beyond the paper, read by training only: per task family that stands in one place, the
# subtask whose last step holds the box over its goal (the bin); the mean of the two
# commanded wrist positions there (pelvis frame) is the place goal that
# ``PlannerConfig.keypoint_goal_weight`` asks the first keypoint to lie on
PLACE_GOAL_SUBTASK = {"pick_place": "carry"}
# beyond the paper, read by training only: per stance task family, the subtask whose last
# step holds the box between the palms; the mean of the two commanded wrist positions there,
# a fixed place in the world, is the grasp point that ``PlannerConfig.keypoint_target =
# "grasp"`` asks the first keypoint to lie on until that step
GRASP_SUBTASK = {"loco_manip": "grasp"}
# beyond the paper, read by training only: per stance task family, the subtask whose windows
# ``TrainConfig.scene_shift`` may move the scene in (the walk to the box: its pelvis goal is a
# place relative to the box, its wrists a fixed pose in the pelvis frame)
SHIFT_SUBTASK = {"loco_manip": "walk_to_box"}
# the planner's inference paths (DP3Planner.set_inference), named by the eval config too
PRECISIONS = ("fp32", "bf16", "int8", "auto")
# beyond the paper: ``equivdp3_chiral``, EquivDP3 that tells a scene from its mirror image;
# ``equivdp3_centroid``, EquivDP3 given the cloud's centroid beside its invariant latent;
# ``equivdp3_keypoints``, EquivDP3 given 4 learned SIM(3)-equivariant points beside it;
# ``equivdp3_attention``, the same points read off the cloud by invariant attention
BEYOND_PAPER_ENCODERS = (
    "equivdp3_chiral",
    "equivdp3_centroid",
    "equivdp3_keypoints",
    "equivdp3_attention",
)
SIGHTED_ENCODERS = ("equivdp3", *BEYOND_PAPER_ENCODERS, "pointnet", "pointnet_aug", "dgcnn", "pct")
PAPER_SIGHTED_ENCODERS = tuple(e for e in SIGHTED_ENCODERS if e not in BEYOND_PAPER_ENCODERS)
# controls whose latent does not depend on the cloud: ``blind`` is the paper's (EquivDP3's
# architecture fed a zeroed cloud), ``proprio`` has no cloud latent at all (width 0)
CLOUDLESS_ENCODERS = ("blind", "proprio")
ENCODERS = (*SIGHTED_ENCODERS, *CLOUDLESS_ENCODERS)
# the paper's encoder sizes (Sec. IV), shared by the encoder table and the report
PAPER_ENCODER_PARAMETERS = {
    "equivdp3": 127_000,
    "pointnet": 76_000,
    "pointnet_aug": 76_000,
    "dgcnn": 117_000,
    "pct": 282_000,
}


class Command:
    """Slices of the 23-d whole-body command (paper, Sec. III-A)."""

    LEFT_HAND = slice(0, 1)  # 0 open, 1 closed
    RIGHT_HAND = slice(1, 2)
    HANDS = slice(0, 2)
    LEFT_WRIST_POS = slice(2, 5)  # pelvis frame, metres
    LEFT_WRIST_QUAT = slice(5, 9)  # wxyz, pelvis frame
    RIGHT_WRIST_POS = slice(9, 12)
    RIGHT_WRIST_QUAT = slice(12, 16)
    LEFT_WRIST = slice(2, 9)
    RIGHT_WRIST = slice(9, 16)
    BASE_VEL = slice(16, 19)  # vx, vy (m/s, body frame), wz (rad/s)
    # the same entries on a task whose ``base_command`` is "stance": the pelvis goal x, y
    # (metres) and yaw (rad) in the world frame
    BASE_GOAL = BASE_VEL
    BASE_HEIGHT = slice(19, 20)  # metres; accepted and recorded
    TORSO_RPY = slice(20, 23)  # waist roll, pitch, yaw (rad)
    # the opt-in stand deadband (TrainConfig.stand_deadband): a learned planner's base
    # velocity wholly inside these bounds comes out as zero. The locomotion policy steps in
    # place on anything above 0.01; the experts command exactly zero to stand and never
    # move with a velocity wholly inside them (docs/learning.md, "Tried and not adopted")
    STAND_DEADBAND = (0.03, 0.03, 0.06)  # m/s, m/s, rad/s

    @classmethod
    def deadband(cls) -> tuple[float, ...]:
        """Per-entry deadband of the whole command: ``STAND_DEADBAND`` on the base velocity."""
        band = [0.0] * COMMAND_DIM
        band[cls.BASE_VEL] = cls.STAND_DEADBAND
        return tuple(band)


class State:
    """Slices of the 28-d proprioception vector (paper, Sec. III-A)."""

    RIGHT_WRIST_POS = slice(0, 3)  # pelvis frame
    RIGHT_WRIST_QUAT = slice(3, 7)
    LEFT_WRIST_POS = slice(7, 10)
    LEFT_WRIST_QUAT = slice(10, 14)
    BODY_POS = slice(14, 17)  # torso link, pelvis frame
    BODY_QUAT = slice(17, 21)
    BASE_POS = slice(21, 24)  # pelvis, world frame
    BASE_QUAT = slice(24, 28)


OBS_POINT_CLOUD = "point_cloud"  # (N, 3) float32, pelvis frame
OBS_STATE = "state"  # (28,) float32


@runtime_checkable
class Policy(Protocol):
    """What the runners drive (the trained planner, the scripted experts, their wrappers):
    ``predict_action_chunk`` maps the last ``n_obs_steps`` observations (oldest first, dicts
    of ``OBS_POINT_CLOUD`` and ``OBS_STATE``) to ``n_action_steps`` 23-d commands;
    ``reset(seed=...)``, where a policy takes a seed, re-seeds its sampling noise."""

    n_obs_steps: int
    n_action_steps: int

    def reset(self, *args: Any, **kwargs: Any) -> None: ...

    def predict_action_chunk(self, history: Sequence[Mapping[str, Any]]) -> np.ndarray: ...


def canonical_quat(q: np.ndarray) -> np.ndarray:
    """Unit quaternion(s) with w >= 0, so q and -q (the same rotation) map to one value."""
    q = np.asarray(q, dtype=np.float64)
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    return np.where(q[..., :1] < 0, -q, q)
