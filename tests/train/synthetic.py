"""A synthetic DP3-layout dataset whose correct chunk depends on an SIM(3)-invariant
property of the cloud: which of two shapes (a sphere or a rod) is present, each randomly
rotated, translated and scaled per episode. The proprioception is noise that reveals
nothing about the shape."""

from __future__ import annotations

import numpy as np

from equivdp3.data import DatasetWriter
from equivdp3.train import make_config

# planner overrides small enough for tests that train for real (tests/train, tests/faults)
TINY_PLANNER = {"down_dims": (16, 32, 64), "step_embed_dim": 16}


def tiny_config(dataset, out, **overrides):
    """A three-epoch run of the tiny planner on six demos of ``dataset``, deterministic,
    checkpointing every epoch; pointnet_aug, whose rotations draw from the global RNG, so
    exact resume must restore it."""
    fields = dict(
        encoder="pointnet_aug",
        preset="cpu",
        epochs=3,
        batch_size=8,
        warmup_steps=2,
        n_demo=6,
        checkpoint_every=1,
        deterministic=True,
        policy_overrides=TINY_PLANNER,
    )
    return make_config(dataset, out, **{**fields, **overrides})


def walking_states(rng, length):
    """28-d states whose pelvis walks a random planar path (base position and yaw)."""
    from equivdp3.spec import STATE_DIM, State

    state = rng.normal(size=(length, STATE_DIM))
    yaw = np.cumsum(rng.uniform(-0.2, 0.2, length))
    state[:, State.BASE_POS] = np.cumsum(rng.uniform(-0.1, 0.2, (length, 3)), axis=0)
    state[:, State.BASE_QUAT] = 0.0
    state[:, State.BASE_QUAT.start] = np.cos(yaw / 2)
    state[:, State.BASE_QUAT.start + 3] = np.sin(yaw / 2)
    return state


def policy_weights(run) -> dict:
    from safetensors.torch import load_file

    return load_file(str(run / "policy" / "model.safetensors"))


ATTRS = {
    "task": "synthetic_shapes",
    "condition": "id",
    "generator": "tests/train/synthetic.py",
    "seeds": {"base": 0},
    "units": {"length": "arbitrary"},
    "frames": {"point_cloud": "world"},
}


def random_rotation(rng) -> np.ndarray:
    q, r = np.linalg.qr(rng.normal(size=(3, 3)))
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    return q


def shape_cloud(rng, kind: int, n: int) -> np.ndarray:
    """kind 0: unit sphere surface; kind 1: rod (ellipsoid 1 : 0.15 : 0.15)."""
    p = rng.normal(size=(n, 3))
    p /= np.linalg.norm(p, axis=1, keepdims=True)
    if kind == 1:
        p *= np.array([1.0, 0.15, 0.15])
    return p


def action_pattern(kind: int, t: int, action_dim: int) -> np.ndarray:
    """The correct command: +0.8 or -0.8 in every dimension, by shape, with a slow ramp."""
    sign = 1.0 if kind == 1 else -1.0
    ramp = np.linspace(0.0, 0.2, t)[:, None]
    return np.broadcast_to(sign * 0.8 + ramp, (t, action_dim)).copy()


def make_shapes_dataset(
    path,
    n_episodes: int = 20,
    length: int = 12,
    n_points: int = 64,
    state_dim: int = 6,
    action_dim: int = 4,
    seed: int = 0,
    task: str = ATTRS["task"],
    subtasks: tuple[str, str] = ("walk_to_box", "carry"),
    states=None,
):
    """``subtasks``: the names of each episode's two halves; ``states(rng, length)``: its
    states (default: standard normal)."""
    rng = np.random.default_rng(seed)
    writer = DatasetWriter(path, attrs={**ATTRS, "task": task}, chunk_frames=64)
    for e in range(n_episodes):
        kind = e % 2
        base = shape_cloud(rng, kind, n_points)
        rot, shift, scale = random_rotation(rng), rng.uniform(-2, 2, 3), rng.uniform(0.5, 2.0)
        clouds = []
        for _ in range(length):
            jitter = 0.01 * rng.normal(size=base.shape)
            clouds.append(scale * (base + jitter) @ rot.T + shift)
        state = rng.normal(size=(length, state_dim)) if states is None else states(rng, length)
        action = action_pattern(kind, length, action_dim) + 0.02 * rng.normal(
            size=(length, action_dim)
        )
        half = length // 2  # MimicGen-style subtask spans: walk to the box, then carry it
        spans = [
            {"name": subtasks[0], "start": 0, "stop": half},
            {"name": subtasks[1], "start": half, "stop": length},
        ]
        meta = {"seed": e, "shape": kind, "subtasks": spans}
        writer.add_episode(np.stack(clouds), state, action, meta)
    return path
