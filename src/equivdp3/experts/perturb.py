"""Perturbed commands: how far from the expert a policy may stray (the precision budget).

``PerturbedPolicy`` wraps any policy and perturbs every command it emits, so the expert's
success under a perturbation tells how precise a planner has to be:

- per step: Gaussian noise on each wrist position entry (std ``pos_noise``, metres), a
  rotation of each wrist target by an angle drawn from N(0, ``rot_noise``) (radians) about a
  uniform random axis, noise on each base command entry (std ``vel_noise``: m/s or rad/s
  for velocities, m or rad for a stance goal);
- per episode (constant): each wrist moved by ``pos_offset`` in a random direction and
  rotated by ``rot_offset`` about a random axis; each base command entry offset by
  ``vel_offset`` with a random sign.

Hands, base height and torso entries are left alone. Draws come from ``seed``, so the same
seed gives the same perturbations.
"""

from __future__ import annotations

from collections import deque
from dataclasses import asdict, dataclass

import numpy as np

from equivdp3 import geometry as tf
from equivdp3.spec import Command

C = Command
WRISTS = ((C.LEFT_WRIST_POS, C.LEFT_WRIST_QUAT), (C.RIGHT_WRIST_POS, C.RIGHT_WRIST_QUAT))


@dataclass(frozen=True)
class Perturbation:
    pos_noise: float = 0.0
    pos_offset: float = 0.0
    rot_noise: float = 0.0
    rot_offset: float = 0.0
    vel_noise: float = 0.0
    vel_offset: float = 0.0

    def __post_init__(self) -> None:
        for name, value in asdict(self).items():
            if value < 0:
                raise ValueError(f"Perturbation.{name} must be >= 0, got {value}")


def _rotate(quat: np.ndarray, rot: np.ndarray) -> np.ndarray:
    """The wxyz quaternion of ``rot @ R(quat)`` (a rotation in the pelvis frame), w >= 0."""
    q = tf.mat_to_quat(rot @ tf.quat_to_mat(quat))
    return -q if q[0] < 0 else q


class PerturbedPolicy:
    """``policy`` with its commands perturbed (policy contract, docs/architecture.md)."""

    def __init__(self, policy, perturbation: Perturbation, seed: int) -> None:
        self.policy = policy
        self.perturbation = perturbation
        self.seed = int(seed)
        self.n_obs_steps = policy.n_obs_steps
        self.n_action_steps = policy.n_action_steps
        self.reset()

    def reset(self) -> None:
        self.policy.reset()
        p = self.perturbation
        self._rng = np.random.default_rng(self.seed)
        directions = self._rng.normal(size=(2, 3))
        self._pos_offset = p.pos_offset * directions / np.linalg.norm(directions, axis=1)[:, None]
        self._rot_offset = [
            tf.axis_angle_to_mat(self._rng.normal(size=3), p.rot_offset) for _ in WRISTS
        ]
        self._vel_offset = p.vel_offset * self._rng.choice([-1.0, 1.0], size=3)
        self._queue: deque[np.ndarray] = deque()

    @property
    def done(self) -> bool:
        return bool(getattr(self.policy, "done", False))

    def perturb(self, command: np.ndarray) -> np.ndarray:
        p, rng = self.perturbation, self._rng
        out = np.array(command, dtype=np.float64)
        noise = rng.normal(size=(2, 3))
        axes, angles = rng.normal(size=(2, 3)), rng.normal(scale=p.rot_noise or 1.0, size=2)
        for i, (pos, quat) in enumerate(WRISTS):
            out[pos] += self._pos_offset[i] + p.pos_noise * noise[i]
            rot = self._rot_offset[i]
            if p.rot_noise:
                rot = tf.axis_angle_to_mat(axes[i], angles[i]) @ rot
            out[quat] = _rotate(out[quat], rot)
        out[C.BASE_VEL] += self._vel_offset + p.vel_noise * rng.normal(size=3)
        return out

    def predict_action_chunk(self, obs_history: list[dict]) -> np.ndarray:
        chunk = self.policy.predict_action_chunk(obs_history)
        return np.stack([self.perturb(c) for c in chunk])

    def select_action(self, obs: dict) -> np.ndarray:
        if not self._queue:
            self._queue.extend(self.predict_action_chunk([obs]))
        return self._queue.popleft()
