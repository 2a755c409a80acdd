"""The typed training configuration, with the paper and cpu presets.

``paper``: AdamW lr 1e-4, betas (0.95, 0.999), weight decay 1e-6, cosine schedule with 500
warm-up steps, EMA warming up to 0.9999 with power 0.75, batch 128, 100 epochs (DP3's
settings). ``cpu``: the same optimiser on the small planner with batch 64 and a shorter
warm-up. The planner config (``policy``) is nested; any field of either can be overridden.
"""

from __future__ import annotations

import dataclasses
import json
from dataclasses import dataclass, field
from typing import Any

from equivdp3.policy.config import PlannerConfig
from equivdp3.policy.config import preset as planner_preset
from equivdp3.train.exceptions import TrainConfigError

TRAIN_PRECISIONS = ("fp32", "bf16", "auto")


@dataclass
class TrainConfig:
    dataset: str
    out: str
    encoder: str = "equivdp3"
    n_demo: int | None = None  # None: every training episode
    preset: str = "cpu"
    epochs: int = 100
    seed: int = 42
    split_seed: int = 42
    # draw the budget subset stratified by this number of each episode's metadata (a dotted
    # path, e.g. "scene.box_start.0": the box's start x), one demo per equal-count group of
    # the training episodes ordered by it; several comma-separated paths ("...0,...1": x and
    # y) stratify over all of them (a k-d partition, data/splits.py); None: a random subset,
    # the paper's draw
    budget_strata: str | None = None
    # beyond the paper: move the scene in each training window of the walk to the box
    # (spec.SHIFT_SUBTASK) by a planar offset drawn uniformly within +- this many metres per
    # axis, its stance goal with it (train/augment.py; 0: off, the paper's training)
    scene_shift: float = 0.0
    val_fraction: float = 0.1
    batch_size: int = 64
    lr: float = 1e-4
    betas: tuple[float, float] = (0.95, 0.999)
    weight_decay: float = 1e-6
    warmup_steps: int = 500
    ema_power: float = 0.75
    ema_max_decay: float = 0.9999
    checkpoint_every: int = 10  # epochs
    # also checkpoint inside an epoch every this many gradient steps (None: epoch ends only),
    # so a long epoch (Task 1 at EquivDP3's speed: about 10 minutes) loses little to a kill
    checkpoint_every_steps: int | None = None
    max_steps: int | None = None  # optional cap on gradient steps (schedule follows it)
    max_val_windows: int = 512  # validation windows evaluated per epoch (fixed subset)
    # gradient steps at which the EMA policy is also saved to snapshots/step_<k>/ (learning
    # curves: evaluate each like a finished policy)
    snapshot_steps: tuple[int, ...] = ()
    device: str = "auto"
    # autocast of the training step's forward pass: fp32 (none), bf16, or auto (bf16 where
    # the device multiplies bf16 itself: CUDA with bf16, a CPU with AMX or AVX512-BF16).
    # The run records the resolved one; weights, optimiser and validation stay float32.
    precision: str = "fp32"
    deterministic: bool = False  # torch.use_deterministic_algorithms during the run
    # torch CPU threads during the run, per process (None: unchanged alone; with
    # processes > 1, this process's threads shared out)
    num_threads: int | None = None
    # data-parallel processes on this machine, each on its share of every batch
    # (train/parallel.py); the same updates up to float round-off
    processes: int = 1
    # AdamW's fused kernel: one pass over each parameter instead of one operation per
    # tensor and step, the same update up to round-off (False: torch's default kernel)
    fused_optimizer: bool = True
    # opt-in: save the planner with spec.Command.deadband(), so a predicted base velocity
    # wholly inside it comes out as zero (a 23-d command dataset only; docs/learning.md,
    # "Tried and not adopted": on Task 1 it did not help)
    stand_deadband: bool = False
    policy: PlannerConfig = field(default_factory=PlannerConfig)

    def __post_init__(self) -> None:
        if isinstance(self.policy, dict):
            self.policy = PlannerConfig.from_dict(self.policy)
        self.betas = tuple(float(b) for b in self.betas)
        self.snapshot_steps = tuple(sorted({int(k) for k in self.snapshot_steps}))
        checks = {
            "epochs": self.epochs >= 1,
            "batch_size": self.batch_size >= 1,
            "lr": self.lr > 0,
            "warmup_steps": self.warmup_steps >= 0,
            "checkpoint_every": self.checkpoint_every >= 1,
            "checkpoint_every_steps": self.checkpoint_every_steps is None
            or self.checkpoint_every_steps >= 1,
            "max_val_windows": self.max_val_windows >= 0,
            "weight_decay": self.weight_decay >= 0,
            "betas": len(self.betas) == 2 and all(0 <= b < 1 for b in self.betas),
            "ema_max_decay": 0 <= self.ema_max_decay < 1,
            "val_fraction": 0 <= self.val_fraction < 1,
            "n_demo": self.n_demo is None or self.n_demo >= 1,
            "max_steps": self.max_steps is None or self.max_steps >= 1,
            "num_threads": self.num_threads is None or self.num_threads >= 1,
            "processes": self.processes >= 1,
            "snapshot_steps": all(k >= 1 for k in self.snapshot_steps),
            "precision": self.precision in TRAIN_PRECISIONS,
            "budget_strata": self.budget_strata is None or bool(self.budget_strata),
            "scene_shift": 0 <= self.scene_shift < 1,
        }
        for name, ok in checks.items():
            if not ok:
                raise TrainConfigError(f"invalid {name}: {getattr(self, name)!r}")
        if self.policy.encoder != self.encoder:
            self.policy = self.policy.replace(encoder=self.encoder)

    def to_dict(self) -> dict[str, Any]:
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        out["policy"] = self.policy.to_dict()
        out["betas"] = list(self.betas)
        out["snapshot_steps"] = list(self.snapshot_steps)
        return out

    @classmethod
    def from_dict(cls, data: dict[str, Any]) -> TrainConfig:
        known = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(set(data) - known)
        if unknown:
            raise TrainConfigError(f"unknown train config fields {unknown}; known: {sorted(known)}")
        return cls(**data)


TRAIN_PRESETS: dict[str, dict[str, Any]] = {
    "paper": {"batch_size": 128, "warmup_steps": 500, "checkpoint_every": 10},
    "cpu": {
        "batch_size": 64,
        "warmup_steps": 100,
        "checkpoint_every": 5,
        "checkpoint_every_steps": 250,
    },
}


def make_config(
    dataset: str,
    out: str,
    *,
    encoder: str = "equivdp3",
    preset: str = "cpu",
    policy_overrides: dict[str, Any] | None = None,
    **overrides: Any,
) -> TrainConfig:
    """The named preset for both the planner and the optimiser, then the overrides."""
    if preset not in TRAIN_PRESETS:
        raise TrainConfigError(f"unknown preset {preset!r}; available: {sorted(TRAIN_PRESETS)}")
    policy = planner_preset(preset, encoder=encoder, **(policy_overrides or {}))
    fields = {**TRAIN_PRESETS[preset], **overrides}
    return TrainConfig(
        dataset=str(dataset), out=str(out), encoder=encoder, preset=preset, policy=policy, **fields
    )


def parse_overrides(items: list[str]) -> tuple[dict[str, Any], dict[str, Any]]:
    """``["policy.down_dims=[64,128,256]", "lr=3e-4"]`` -> (policy overrides, train
    overrides). Values are JSON where they parse as JSON, else strings."""
    policy: dict[str, Any] = {}
    train: dict[str, Any] = {}
    policy_fields = {f.name for f in dataclasses.fields(PlannerConfig)}
    train_fields = {f.name for f in dataclasses.fields(TrainConfig)} - {"policy"}
    for item in items:
        key, sep, raw = item.partition("=")
        if not sep or not key:
            raise TrainConfigError(f"override {item!r}: expected KEY=VALUE, e.g. policy.horizon=16")
        try:
            value = json.loads(raw)
        except json.JSONDecodeError:
            value = raw
        if key.startswith("policy."):
            name = key[len("policy.") :]
            if name not in policy_fields:
                raise TrainConfigError(
                    f"override {item!r}: no planner field {name!r}; known: {sorted(policy_fields)}"
                )
            policy[name] = value
        else:
            name = key[len("train.") :] if key.startswith("train.") else key
            if name not in train_fields:
                raise TrainConfigError(
                    f"override {item!r}: no train field {name!r}; known: {sorted(train_fields)}"
                    " (planner fields take the prefix policy.)"
                )
            train[name] = value
    return policy, train
