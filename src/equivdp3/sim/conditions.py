"""Evaluation conditions: ``id`` (training ranges), ``ood``, ``camera``.

- ``id``: object poses from the task's training range; default lights.
- ``ood`` (the paper's OOD): object yaw beyond the training range, plus dome-light intensity
  and RGB tint. Light changes rendered images only: a depth point cloud is unaffected by
  lighting, so for point-cloud policies only the yaw shift matters.
- ``camera``: the cloud is expressed in a camera frame whose extrinsics are perturbed per
  episode by a random rigid transform (R, t) unknown to the policy, optionally with a
  depth-scale error s. Every point becomes ``p' = s (R p + t)``: one global SIM(3) transform
  of the input, the direct test of the encoder's invariance claim.

All draws come from the episode's seeded generator, so a seed fixes the condition too.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from equivdp3.sim.camera import CloudPerturbation
from equivdp3.sim.exceptions import InvalidConfig, UnknownCondition
from equivdp3.spec import CONDITIONS


@dataclass(frozen=True)
class ConditionConfig:
    """Ranges for the OOD lights and the camera perturbation (angles in degrees)."""

    light_intensity: tuple[float, float] = (0.3, 1.6)  # multiplies the default diffuse light
    light_tint: float = 0.35  # each RGB channel scaled by 1 + U(-tint, tint)
    camera_rotation_deg: float = 20.0  # rotation angle about a random axis, up to this
    camera_translation: float = 0.15  # metres, each axis U(-x, x)
    depth_scale: tuple[float, float] = (0.85, 1.15)  # (1, 1) disables the depth-scale error

    def __post_init__(self) -> None:
        lo, hi = self.light_intensity
        if not 0 < lo <= hi:
            raise InvalidConfig(f"light_intensity must be 0 < lo <= hi, got {self.light_intensity}")
        if not 0 <= self.light_tint < 1:
            raise InvalidConfig(f"light_tint must be in [0, 1), got {self.light_tint}")
        if not 0 <= self.camera_rotation_deg <= 180:
            raise InvalidConfig(
                f"camera_rotation_deg must be in [0, 180], got {self.camera_rotation_deg}"
            )
        if self.camera_translation < 0:
            raise InvalidConfig(f"camera_translation must be >= 0, got {self.camera_translation}")
        if not 0 < self.depth_scale[0] <= self.depth_scale[1]:
            raise InvalidConfig(f"depth_scale must be 0 < lo <= hi, got {self.depth_scale}")


@dataclass(frozen=True)
class EpisodeConditions:
    """What a condition decided for one episode."""

    name: str
    object_out_of_range: bool = False  # the task samples object yaw from its OOD range
    light_scale: np.ndarray = field(default_factory=lambda: np.ones(3))  # per-channel diffuse
    camera: CloudPerturbation | None = None  # applied by the camera to every cloud

    def to_json(self) -> dict:
        return {
            "name": self.name,
            "object_out_of_range": self.object_out_of_range,
            "light_scale": self.light_scale.tolist(),
            "camera": None if self.camera is None else _perturbation_json(self.camera),
        }


def _perturbation_json(p: CloudPerturbation) -> dict:
    return {
        "rotation_wxyz": list(p.rotation_wxyz),
        "translation": list(p.translation),
        "scale": p.scale,
    }


def _random_rotation(rng: np.random.Generator, max_deg: float) -> np.ndarray:
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    angle = np.radians(rng.uniform(-max_deg, max_deg))
    k = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + np.sin(angle) * k + (1 - np.cos(angle)) * (k @ k)  # Rodrigues


def sample_conditions(
    name: str, rng: np.random.Generator, config: ConditionConfig | None = None
) -> EpisodeConditions:
    """Draw one episode's condition from ``rng`` (always the same number of draws per name)."""
    if name not in CONDITIONS:
        raise UnknownCondition(f"condition must be one of {CONDITIONS}, got {name!r}")
    config = config or ConditionConfig()
    if name == "id":
        return EpisodeConditions(name)
    if name == "ood":
        intensity = rng.uniform(*config.light_intensity)
        tint = 1.0 + rng.uniform(-config.light_tint, config.light_tint, size=3)
        return EpisodeConditions(name, object_out_of_range=True, light_scale=intensity * tint)
    rotation = _random_rotation(rng, config.camera_rotation_deg)
    translation = rng.uniform(-config.camera_translation, config.camera_translation, size=3)
    scale = float(rng.uniform(*config.depth_scale))
    return EpisodeConditions(
        name, camera=CloudPerturbation.from_matrix(rotation, translation, scale)
    )
