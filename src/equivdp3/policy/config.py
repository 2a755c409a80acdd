"""The planner's typed configuration with the paper and cpu presets.

``paper`` is DP3 as the paper runs it: conditioning per observation step [z_pc (128);
MLP_s(proprio) (64)] over T_obs = 2 steps (384-d), U-Net down widths [512, 1024, 2048],
256-d step embedding (262.9M U-Net parameters). ``cpu`` keeps every structural choice and
shrinks the widths so it trains on 2 cores in minutes and plans a chunk in well under 50 ms.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from equivdp3.policy.exceptions import PolicyConfigError
from equivdp3.spec import State

AUTO_MIN_PARAMS = 20_000_000  # below this a U-Net is bound by per-op overhead, not weights

CLOUD_NORMALISATIONS = ("none", "isotropic")
GOAL_FRAMES = ("world", "pelvis", "subtask", "keypoint", "keypoint_world")  # goal_frame.py
WRIST_FRAMES = ("pelvis", "place")  # goal_frame.py
KEYPOINT_TARGETS = ("goal", "grasp")  # planner.keypoint_goal_loss
STATE_WITHHOLDING = ("always", "relative_goal")  # planner._join


@dataclass
class PlannerConfig:
    encoder: str = "equivdp3"
    latent_dim: int = 128
    encoder_kwargs: dict[str, Any] = field(default_factory=dict)
    # shapes: the dataset decides them (28 / 23 / 1024 for our tasks)
    state_dim: int = 28
    action_dim: int = 23
    num_points: int = 1024
    # windows
    n_obs_steps: int = 2
    horizon: int = 16
    n_action_steps: int = 8
    # conditioning and U-Net
    state_mlp_dims: tuple[int, ...] = (64, 64)
    down_dims: tuple[int, ...] = (512, 1024, 2048)
    kernel_size: int = 5
    n_groups: int = 8
    step_embed_dim: int = 256
    conv_impl: str = "gemm"  # "torch": nn.Conv1d; "gemm": the same convolutions as matmuls
    # diffusion
    num_train_timesteps: int = 100
    num_inference_steps: int = 10
    beta_start: float = 1e-4
    beta_end: float = 0.02
    beta_schedule: str = "squaredcos_cap_v2"
    clip_sample: bool = True
    prediction_type: str = "sample"
    # point-cloud normalisation: none, or one isotropic scale fitted on the training split
    cloud_normalisation: str = "none"
    # proprioception normaliser (normalizer.py): every dimension's span counts as at least
    # state_min_span (metres / quaternion components / radians), and normalised states are
    # clamped to +-state_clip. DP3 has neither (see docs/learning.md: they decide success)
    state_min_span: float = 0.02
    state_clip: float | None = 2.0
    # opt-in, off by default: one threshold per action entry (0: none); at a step where
    # every entry with a threshold is predicted inside it, those entries come out as exactly
    # zero (e.g. the base velocity: stand instead of stepping in place). Measured on Task 1
    # it did not help (docs/learning.md, "Tried and not adopted")
    action_deadband: tuple[float, ...] = ()
    # the frame a stance task's pelvis goal (command entries 16-18) is predicted in: "world"
    # (as recorded), "pelvis" (relative to the current pelvis) or "subtask" (as recorded in
    # the task's world_goal_subtasks, relative to the pelvis in the others) or "keypoint"
    # (as "subtask", the others' x, y relative to the first keypoint and their yaw in the
    # world; needs keypoint_target="grasp" to teach that keypoint the grasp point) or
    # "keypoint_world" (every goal as recorded, and beside it the "keypoint" frame's x, y
    # and the flag; goal_frame.py)
    goal_frame: str = "world"
    # beyond the paper, off by default (docs/learning.md): the weight of an auxiliary loss
    # that asks the encoder's first keypoint (``keypoints=K``) to lie on the stance goal of
    # the window's current step, seen from the current pelvis, or on a standing task's place
    # goal (spec.PLACE_GOAL_SUBTASK; metres^2, x and y; planner.py)
    keypoint_goal_weight: float = 0.0
    # what that loss asks the first keypoint for: "goal" (as above) or, on a stance task,
    # "grasp": the grasp point (spec.GRASP_SUBTASK), a place on the box, seen from the current
    # pelvis, on every step until the box is held (planner.py)
    keypoint_target: str = "goal"
    # beyond the paper, off by default: the frame of both wrists' x, y from a standing task's
    # carry on (spec.PLACE_GOAL_SUBTASK), "pelvis" (as recorded) or "place" (relative to the
    # place goal, which sampling reads off the first keypoint; a flag entry per planned step
    # says which; goal_frame.py). Needs keypoint_goal_weight, which teaches that keypoint
    wrist_frame: str = "pelvis"
    # beyond the paper, off by default: parts of the proprioception the planner does not
    # see, by their ``spec.State`` names in lower case (e.g. "base_pos": the pelvis's world
    # position, from which a planner can read where it has walked). They enter the state MLP
    # as the middle of their training range; the goal frames still read the full state
    state_withheld: tuple[str, ...] = ()
    # when: "always", or "relative_goal": only on steps whose goal is planned outside the
    # world (a flagged goal_frame; Task 1: the walk to the box and the grasp), so the carry
    # to a bin fixed in the world still sees where the robot is. Training reads the window's
    # current flag, sampling its own: it plans withheld and plans again with the full state
    # where that plan's first executed step is flagged world (planner.sample)
    state_withheld_while: str = "always"
    # beyond the paper, off by default: with a flagged goal_frame, the subtasks run in order,
    # so once the plan that ran flags its first executed step world (Task 1: the carry has
    # begun), every later chunk of the episode plans in the world: its flag held at 1 at every
    # DDIM step and, under state_withheld_while="relative_goal", the full state. Why: a box
    # held in the hands carries the first keypoint along, and a relative goal read off it
    # walks the robot backwards; measured on Task 1 deep it placed no more (docs/learning.md,
    # "Tried and not adopted"). Closed loop only (predict_action_chunk); needs
    # prediction_type="sample"
    world_latch: bool = False

    def __post_init__(self) -> None:
        self.down_dims = tuple(int(d) for d in self.down_dims)
        self.state_mlp_dims = tuple(int(d) for d in self.state_mlp_dims)
        self.action_deadband = tuple(float(v) for v in self.action_deadband)
        self.encoder_kwargs = dict(self.encoder_kwargs)
        self.state_withheld = tuple(str(name) for name in self.state_withheld)
        positive = (
            "state_dim action_dim num_points n_obs_steps horizon n_action_steps kernel_size "
            "n_groups step_embed_dim num_train_timesteps num_inference_steps"
        ).split()
        for name in positive:
            if int(getattr(self, name)) < 1:
                raise PolicyConfigError(f"{name} must be >= 1, got {getattr(self, name)}")
        if self.latent_dim < 0:
            raise PolicyConfigError(f"latent_dim must be >= 0, got {self.latent_dim}")
        if not self.down_dims or not self.state_mlp_dims:
            raise PolicyConfigError("down_dims and state_mlp_dims need at least one width")
        for d in self.down_dims:
            if d % self.n_groups:
                raise PolicyConfigError(
                    f"down_dims {self.down_dims}: every width must divide into n_groups = "
                    f"{self.n_groups} GroupNorm groups, {d} does not"
                )
        factor = 2 ** (len(self.down_dims) - 1)
        if self.horizon % factor:
            raise PolicyConfigError(
                f"horizon {self.horizon} must be divisible by {factor} (2^(levels-1)) for "
                f"{len(self.down_dims)} U-Net levels"
            )
        if self.n_obs_steps - 1 + self.n_action_steps > self.horizon:
            raise PolicyConfigError(
                f"n_obs_steps - 1 + n_action_steps = {self.n_obs_steps - 1 + self.n_action_steps}"
                f" exceeds horizon {self.horizon}: the executed steps must lie in the window"
            )
        if self.step_embed_dim % 2:
            raise PolicyConfigError(f"step_embed_dim must be even, got {self.step_embed_dim}")
        if self.num_inference_steps > self.num_train_timesteps:
            raise PolicyConfigError(
                f"num_inference_steps {self.num_inference_steps} > num_train_timesteps "
                f"{self.num_train_timesteps}"
            )
        if self.prediction_type not in ("sample", "epsilon"):
            raise PolicyConfigError(
                f"prediction_type must be 'sample' or 'epsilon', got {self.prediction_type!r}"
            )
        if self.conv_impl not in ("torch", "gemm"):
            raise PolicyConfigError(f"conv_impl must be 'torch' or 'gemm', got {self.conv_impl!r}")
        if self.state_min_span < 0:
            raise PolicyConfigError(f"state_min_span must be >= 0, got {self.state_min_span}")
        if self.state_clip is not None and self.state_clip <= 0:
            raise PolicyConfigError(f"state_clip must be > 0 or None, got {self.state_clip}")
        if self.action_deadband and (
            len(self.action_deadband) != self.action_dim or min(self.action_deadband) < 0
        ):
            raise PolicyConfigError(
                f"action_deadband must hold {self.action_dim} thresholds >= 0 (or none), got "
                f"{self.action_deadband}"
            )
        if self.goal_frame not in GOAL_FRAMES:
            raise PolicyConfigError(
                f"goal_frame must be one of {GOAL_FRAMES}, got {self.goal_frame!r}"
            )
        if self.keypoint_goal_weight < 0:
            raise PolicyConfigError(
                f"keypoint_goal_weight must be >= 0, got {self.keypoint_goal_weight}"
            )
        if self.keypoint_goal_weight and self.cloud_normalisation != "none":
            raise PolicyConfigError(
                "keypoint_goal_weight compares a keypoint with a goal in metres; it needs "
                "cloud_normalisation='none'"
            )
        if self.keypoint_target not in KEYPOINT_TARGETS:
            raise PolicyConfigError(
                f"keypoint_target must be one of {KEYPOINT_TARGETS}, got {self.keypoint_target!r}"
            )
        if self.keypoint_target != "goal" and not self.keypoint_goal_weight:
            raise PolicyConfigError(
                f"keypoint_target={self.keypoint_target!r} says what keypoint_goal_weight "
                "teaches; it needs keypoint_goal_weight > 0"
            )
        if self.wrist_frame not in WRIST_FRAMES:
            raise PolicyConfigError(
                f"wrist_frame must be one of {WRIST_FRAMES}, got {self.wrist_frame!r}"
            )
        if self.wrist_frame == "place" and not self.keypoint_goal_weight:
            raise PolicyConfigError(
                "wrist_frame='place' samples the wrists relative to the first keypoint; it "
                "needs keypoint_goal_weight > 0 to teach that keypoint the place goal"
            )
        if self.wrist_frame == "place" and self.keypoint_target != "goal":
            raise PolicyConfigError(
                "wrist_frame='place' reads the place goal off the first keypoint; it needs "
                "keypoint_target='goal'"
            )
        if self.wrist_frame == "place" and self.flags_world_goal:
            raise PolicyConfigError(
                f"wrist_frame='place' (a standing task) and goal_frame={self.goal_frame!r} (a "
                "stance task) each plan a flag entry; choose one"
            )
        if self.walk_from_keypoint and self.keypoint_target != "grasp":
            raise PolicyConfigError(
                f"goal_frame={self.goal_frame!r} plans the walk's goal from the first keypoint; "
                "it needs keypoint_target='grasp' (and keypoint_goal_weight > 0) to teach that "
                "keypoint the grasp point"
            )
        for name in self.state_withheld:
            if name != name.lower() or not isinstance(getattr(State, name.upper(), None), slice):
                parts = sorted(k.lower() for k, v in vars(State).items() if isinstance(v, slice))
                raise PolicyConfigError(f"state_withheld: unknown part {name!r}; known: {parts}")
            if getattr(State, name.upper()).stop > self.state_dim:
                raise PolicyConfigError(
                    f"state_withheld: {name!r} lies beyond state_dim = {self.state_dim}"
                )
        if self.state_withheld_while not in STATE_WITHHOLDING:
            raise PolicyConfigError(
                f"state_withheld_while must be one of {STATE_WITHHOLDING}, got "
                f"{self.state_withheld_while!r}"
            )
        if self.state_withheld_while == "relative_goal" and not (
            self.state_withheld and self.flags_world_goal
        ):
            raise PolicyConfigError(
                "state_withheld_while='relative_goal' withholds state_withheld on the steps a "
                "goal flag marks relative; it needs state_withheld and a flagged goal_frame "
                f"(subtask, keypoint, keypoint_world), got {self.state_withheld} and "
                f"{self.goal_frame!r}"
            )
        if self.world_latch and not (self.flags_world_goal and self.prediction_type == "sample"):
            raise PolicyConfigError(
                "world_latch holds the planned world flag at 1; it needs a flagged goal_frame "
                "(subtask, keypoint, keypoint_world) and prediction_type='sample', got "
                f"{self.goal_frame!r} and {self.prediction_type!r}"
            )
        if self.cloud_normalisation not in CLOUD_NORMALISATIONS:
            raise PolicyConfigError(
                f"cloud_normalisation must be one of {CLOUD_NORMALISATIONS}, got "
                f"{self.cloud_normalisation!r} (per-axis scaling would break SIM(3) structure)"
            )

    @property
    def flags_world_goal(self) -> bool:
        """Whether each planned step says whether its goal is in the world (goal_frame.py)."""
        return self.goal_frame in ("subtask", "keypoint", "keypoint_world")

    @property
    def walk_from_keypoint(self) -> bool:
        """Whether the walk's goal is planned from the first keypoint (goal_frame.py)."""
        return self.goal_frame in ("keypoint", "keypoint_world")

    @property
    def reads_keypoint(self) -> bool:
        """Whether sampling reads the first keypoint (the walk's goal or the wrists' place)."""
        return self.walk_from_keypoint or self.wrist_frame == "place"

    @property
    def planned_dim(self) -> int:
        """Entries per planned step: the command, and for ``goal_frame`` "subtask" or
        "keypoint" or ``wrist_frame="place"`` the flag saying which frame it is in
        ("keypoint_world": the walk's relative x, y too)."""
        if self.goal_frame == "keypoint_world":
            return self.action_dim + 3
        return self.action_dim + (self.flags_world_goal or self.wrist_frame == "place")

    @property
    def action_start(self) -> int:
        """First executed step in the predicted window: the current observation's step."""
        return self.n_obs_steps - 1

    def to_dict(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        out["down_dims"] = list(self.down_dims)
        out["state_mlp_dims"] = list(self.state_mlp_dims)
        out["action_deadband"] = list(self.action_deadband)
        out["state_withheld"] = list(self.state_withheld)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> PlannerConfig:
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise PolicyConfigError(
                f"unknown planner config fields {unknown}; known: {sorted(known)}"
            )
        return cls(**data)

    def replace(self, **overrides: Any) -> PlannerConfig:
        return PlannerConfig.from_dict({**self.to_dict(), **overrides})


PRESETS: dict[str, dict[str, Any]] = {
    "paper": {},
    "cpu": {"down_dims": (64, 128, 256), "step_embed_dim": 64},
}


def preset(name: str, **overrides: Any) -> PlannerConfig:
    """The named preset with field overrides, e.g. ``preset("cpu", encoder="pointnet")``."""
    if name not in PRESETS:
        raise PolicyConfigError(f"unknown preset {name!r}; available: {sorted(PRESETS)}")
    return PlannerConfig.from_dict({**PlannerConfig().to_dict(), **PRESETS[name], **overrides})
