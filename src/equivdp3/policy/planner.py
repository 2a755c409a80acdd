"""The DP3 diffusion planner: conditioning, x0-prediction diffusion, and the policy API.

Conditioning (per observation step t of T_obs): o_t = [z_pc(P_t); MLP_s(p_t)] with MLP_s the
two-layer Linear(S, 64) -> ReLU -> Linear(64, 64) on the min-max normalised proprioception;
o_cond = [o_1; ...; o_T] (384-d for a 128-d encoder, 192-d for the width-0 ``proprio`` control).

Training (DDPM, K = 100, squaredcos_cap_v2): x0 = normalised action window (H x A),
x_k = sqrt(abar_k) x0 + sqrt(1 - abar_k) eps, loss = ||f(x_k, k, o_cond) - x0||^2 (the
network predicts the clean chunk). Inference (DDIM, 10 steps, eta 0) from x_K ~ N(0, I)
drawn from a seeded generator, then the steps [T_obs - 1, T_obs - 1 + T_act) are executed.

The object has the LeRobot-shaped policy API of docs/architecture.md: ``reset``,
``select_action`` (observation and action queues), ``predict_action_chunk``,
``save_pretrained`` / ``from_pretrained`` (config.json + model.safetensors).
"""

from __future__ import annotations

import inspect
import json
import os
from collections import deque
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import torch
from torch import nn
from torch.nn import functional as F

from equivdp3 import encoders
from equivdp3.io import atomic_write, atomic_write_json
from equivdp3.machine import cache_dir, cpu_info, has_bf16_units
from equivdp3.policy.config import AUTO_MIN_PARAMS, PlannerConfig
from equivdp3.policy.exceptions import CheckpointMismatch, InvalidObservation, PolicyConfigError
from equivdp3.policy.fast import cast_inputs, int8_available, path_copy, time_paths
from equivdp3.policy.goal_frame import (
    from_planned,
    from_planned_beside,
    goal_to_pelvis,
    goal_to_world,
    to_planned,
    to_planned_beside,
    wrists_from_place,
    wrists_to_place,
)
from equivdp3.policy.normalizer import IsotropicScale, MinMaxNormalizer
from equivdp3.policy.unet import ConditionalUnet1D
from equivdp3.spec import PRECISIONS, Command, State

FORMAT = "equivdp3.policy/1"
AUTO_MIN_GAIN = 0.9  # auto leaves fp32 only for a path at most this fraction of its time
AUTO_CACHE = "inference_paths.json"


def build_encoder(config: PlannerConfig) -> encoders.PointCloudEncoder:
    """``encoders.make(name, ...)`` with latent_dim and, for encoders that take it, ``group =
    n_obs_steps`` (the T_obs clouds of one sample share pointnet_aug's rotation)."""
    kwargs = dict(config.encoder_kwargs)
    factory = encoders.encoder_class(config.encoder)
    params = inspect.signature(factory).parameters
    if "latent_dim" in params:
        kwargs.setdefault("latent_dim", config.latent_dim)
    if "group" in params:
        kwargs.setdefault("group", config.n_obs_steps)
    return encoders.make(config.encoder, **kwargs)


def cpu_candidates() -> list[str]:
    """The paths worth timing on this CPU: fp32; bf16 where the CPU multiplies bf16 itself
    (AMX tiles or AVX512-BF16, read from its flags; elsewhere bf16 is emulated, 22-25 %
    slower than fp32 on an AVX-512F-only Xeon); int8 where torch has the FBGEMM engine."""
    out = ["fp32"]
    if has_bf16_units():
        out.append("bf16")
    if int8_available():
        out.append("int8")
    return out


def resolve_precision(
    precision: str, unet: nn.Module, device: str | torch.device, inputs: tuple
) -> str:
    """The inference path ``precision`` means for ``unet`` on ``device``. ``auto``: fp32
    for U-Nets under ``AUTO_MIN_PARAMS`` (casts only add to their overhead); bf16 on CUDA
    with bf16; on a CPU the fastest of ``cpu_candidates`` in a short timing of the U-Net
    on ``inputs`` (x, step, cond), cached per machine, torch, thread count and U-Net in
    ``machine.cache_dir()``. A path is taken only when it needs at most ``AUTO_MIN_GAIN``
    of fp32's time, so auto is never slower than fp32 beyond timing noise."""
    device = torch.device(device)
    if precision not in PRECISIONS:
        raise PolicyConfigError(f"precision must be one of {PRECISIONS}, got {precision!r}")
    if precision == "int8" and (device.type != "cpu" or not int8_available()):
        raise PolicyConfigError(
            "precision int8 is a CPU path through torch's FBGEMM engine; this device or "
            f"torch build lacks it (device {device}, engines "
            f"{torch.backends.quantized.supported_engines}): use fp32, bf16 or auto"
        )
    if precision != "auto":
        return precision
    if sum(p.numel() for p in unet.parameters()) < AUTO_MIN_PARAMS:
        return "fp32"
    if device.type == "cuda":
        return "bf16" if torch.cuda.is_bf16_supported() else "fp32"
    candidates = cpu_candidates() if device.type == "cpu" else ["fp32"]
    if len(candidates) == 1:
        return "fp32"
    return measured_choice(unet, candidates, inputs)


def measured_choice(unet: nn.Module, candidates: list[str], inputs: tuple) -> str:
    """``auto``'s pick on a CPU from ``time_paths``, read from or written to the cache."""
    info = cpu_info()
    shapes = [tuple(t.shape) for t in inputs]
    n_params = sum(p.numel() for p in unet.parameters())
    key = (
        f"{info['model']} | {' '.join(info['flags'])} | torch {torch.__version__} | "
        f"threads {torch.get_num_threads()} | {type(unet).__name__} {n_params} {shapes} | "
        + " ".join(candidates)
    )
    path = cache_dir() / AUTO_CACHE
    try:
        cache = json.loads(path.read_text())
    except (OSError, ValueError):
        cache = {}
    if not isinstance(cache, dict):
        cache = {}
    entry = cache.get(key)
    if isinstance(entry, dict) and entry.get("choice") in candidates:
        return entry["choice"]
    seconds = time_paths(unet, candidates, inputs)
    best = min(seconds, key=seconds.get)
    choice = best if seconds[best] <= AUTO_MIN_GAIN * seconds["fp32"] else "fp32"
    cache[key] = {"choice": choice, "seconds": seconds}
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        atomic_write_json(path, cache)
    except OSError:
        pass  # a read-only home: measure again next time
    return choice


def apply_deadband(x: torch.Tensor, band: torch.Tensor) -> torch.Tensor:
    """Zero the entries that have a threshold, together, at the steps where every one of
    them is inside it: a decision to stand, which leaves a small heading correction alone
    while the base walks (the experts never command a whole base velocity inside it)."""
    banded = band > 0
    stand = ((x.abs() < band) | ~banded).all(dim=-1, keepdim=True)
    return torch.where(stand & banded, torch.zeros_like(x), x)


def _masked_square(
    point: torch.Tensor, target: torch.Tensor, mask: torch.Tensor | None, rows: slice
) -> torch.Tensor:
    """The ``rows``' share of the mean squared error of a batch's points against its
    targets (B, 2) over the rows where ``mask`` (B,) is true (all rows without one; 0 where
    none is); ``point`` holds those rows only. Shares of disjoint rows add up to the mean."""
    error = (point - target[rows].to(point.dtype)) ** 2
    keep = torch.ones_like(target[:, 0]) if mask is None else mask.to(target.dtype)
    return (error * keep[rows, None]).sum() / (2 * keep.sum()).clamp_min(1.0)


class DP3Planner(nn.Module):
    """See the module docstring. ``device`` is where weights and computation live; ``seed``
    seeds the generator of the DDIM initial noise (re-seeded by ``reset(seed)``)."""

    def __init__(self, config: PlannerConfig, device: str | torch.device = "cpu", seed: int = 0):
        super().__init__()
        self.config = config
        self.encoder = build_encoder(config)
        latent = int(self.encoder.latent_dim)
        width = config.state_mlp_dims
        layers: list[nn.Module] = []
        c_in = config.state_dim
        for i, c in enumerate(width):
            layers.append(nn.Linear(c_in, c))
            if i < len(width) - 1:
                layers.append(nn.ReLU())
            c_in = c
        self.state_mlp = nn.Sequential(*layers)
        self.step_cond_dim = latent + width[-1]
        self.cond_dim = config.n_obs_steps * self.step_cond_dim
        self.unet = ConditionalUnet1D(
            config.planned_dim,
            self.cond_dim,
            config.down_dims,
            config.kernel_size,
            config.n_groups,
            config.step_embed_dim,
            config.conv_impl,
        )
        if config.keypoint_goal_weight and not getattr(self.encoder, "num_keypoints", 0):
            raise PolicyConfigError(
                "keypoint_goal_weight needs an encoder with keypoints (equivdp3_keypoints, "
                f"equivdp3_attention); {config.encoder} has none"
            )
        self.action_normalizer = MinMaxNormalizer(config.planned_dim)
        self.state_normalizer = MinMaxNormalizer(
            config.state_dim, min_span=config.state_min_span, clip=config.state_clip
        )
        self.cloud_scale = IsotropicScale()
        seen = torch.ones(config.state_dim)
        for name in config.state_withheld:
            seen[getattr(State, name.upper())] = 0.0
        self.register_buffer("state_seen", seen, persistent=False)
        self.device = torch.device(device)
        self.to(self.device)
        self._train_scheduler = None
        self._infer_scheduler = None
        self._fast_unet: nn.Module | None = None
        self.precision = "fp32"
        self.reset(seed)

    # ---------------------------------------------------------------- policy contract
    @property
    def n_obs_steps(self) -> int:
        return self.config.n_obs_steps

    @property
    def n_action_steps(self) -> int:
        return self.config.n_action_steps

    def reset(self, seed: int | None = None) -> None:
        """Start an episode: empty the queues and the ``world_latch``; with a seed, re-seed
        the DDIM noise generator."""
        self._obs_queue: deque = deque(maxlen=self.n_obs_steps)
        self._action_queue: deque = deque()
        self._world_latched = False
        if seed is not None or not hasattr(self, "_generator"):
            self._generator = torch.Generator(device="cpu").manual_seed(int(seed or 0))

    def select_action(self, obs: Mapping[str, Any]) -> np.ndarray:
        """One (A,) command. Re-plans when the action queue is empty; before T_obs steps
        have been seen, the oldest observation is repeated (as DP3's padding does)."""
        self._obs_queue.append(obs)
        if not self._action_queue:
            history = list(self._obs_queue)
            history = [history[0]] * (self.n_obs_steps - len(history)) + history
            self._action_queue.extend(self.predict_action_chunk(history))
        return self._action_queue.popleft()

    @torch.no_grad()
    def predict_action_chunk(
        self, obs_history: Sequence[Mapping[str, Any]], generator: torch.Generator | None = None
    ) -> np.ndarray:
        """(n_action_steps, A) numpy chunk from the last n_obs_steps observations, oldest
        first. Noise comes from ``generator`` or the planner's own seeded one; with
        ``world_latch``, once a chunk's first executed step is flagged world, every later one
        of the episode is planned as world."""
        c = self.config
        points, state = self._stack_history(obs_history)
        latched = torch.tensor([self._world_latched]) if c.world_latch else None
        window, keypoint = self.plan_window(points[None], state[None], generator, latched=latched)
        if c.world_latch:
            self._world_latched |= bool(window[0, c.action_start, -1] > 0.5)
        chunk = self.commands(window, state[None], keypoint)
        return chunk[0, c.action_start : c.action_start + c.n_action_steps].float().cpu().numpy()

    def _stack_history(self, history: Sequence[Mapping[str, Any]]):
        if len(history) != self.n_obs_steps:
            raise InvalidObservation(
                f"expected the last {self.n_obs_steps} observations, got {len(history)}"
            )
        clouds, states = [], []
        for i, obs in enumerate(history):
            for key in ("point_cloud", "state"):
                if key not in obs:
                    raise InvalidObservation(f"observation {i} has no {key!r}: keys {list(obs)}")
            clouds.append(torch.as_tensor(np.asarray(obs["point_cloud"]), dtype=torch.float32))
            s = torch.as_tensor(np.asarray(obs["state"]), dtype=torch.float32)
            if s.shape != (self.config.state_dim,):
                raise InvalidObservation(
                    f"observation {i}: state has shape {tuple(s.shape)}, expected "
                    f"({self.config.state_dim},)"
                )
            if not torch.isfinite(s).all():
                raise InvalidObservation(f"observation {i}: state holds NaN/inf: {s.tolist()}")
            states.append(s)
        shapes = {tuple(c.shape) for c in clouds}
        if len(shapes) != 1:
            raise InvalidObservation(f"observation clouds differ in shape: {sorted(shapes)}")
        return torch.stack(clouds).to(self.device), torch.stack(states).to(self.device)

    # ---------------------------------------------------------------- model
    def fit_normalizers(self, action: torch.Tensor, state: torch.Tensor, points=None) -> None:
        """Fit on the training split: action (..., A) in the planner's frame
        (``planner_actions``), state (..., S), points (..., 3)."""
        self.action_normalizer.fit(torch.as_tensor(action))
        self.state_normalizer.fit(torch.as_tensor(state))
        if self.config.cloud_normalisation == "isotropic":
            if points is None:
                raise PolicyConfigError("cloud_normalisation='isotropic' needs training clouds")
            self.cloud_scale.fit(torch.as_tensor(points))

    def planner_actions(self, batch: Mapping[str, torch.Tensor]) -> torch.Tensor:
        """A batch's actions (B, H, A) as the planner predicts them, from their observed
        states (B, T_obs, S): as recorded unless ``goal_frame`` or ``wrist_frame`` says
        otherwise ("subtask" also needs the batch's ``world_goal`` flags (B, H), "place" its
        ``place_frame`` flags and ``place_goal``; each adds an entry, goal_frame.py)."""
        if self.config.wrist_frame == "place":
            if "place_frame" not in batch or "place_goal" not in batch:
                raise PolicyConfigError(
                    "wrist_frame='place' trains on each step's place_frame flag and place "
                    "goal; the batch has none (the training loop adds them from the store)"
                )
            return wrists_to_place(batch["action"], batch["place_frame"], batch["place_goal"])
        frame = self.config.goal_frame
        if frame == "pelvis":
            return goal_to_pelvis(batch["action"], batch["state"])
        if self.config.flags_world_goal:
            keypoint = self.config.walk_from_keypoint
            needs = ("world_goal", "grasp_point") if keypoint else ("world_goal",)
            if any(key not in batch for key in needs):
                raise PolicyConfigError(
                    f"goal_frame={frame!r} trains on each step's {' and '.join(needs)}; the "
                    "batch lacks them (the training loop adds them from the store)"
                )
            anchor = batch["grasp_point"][:, self.config.action_start] if keypoint else None
            reframe = to_planned_beside if frame == "keypoint_world" else to_planned
            return reframe(batch["action"], batch["state"], batch["world_goal"], anchor)
        return batch["action"]

    def condition(self, points: torch.Tensor, state: torch.Tensor) -> torch.Tensor:
        """points (B, T_obs, N, 3), state (B, T_obs, S) -> o_cond (B, T_obs * (L + 64)).
        The encoder sees (B * T_obs, N, 3) with each sample's T_obs clouds consecutive."""
        return self._condition(points, state, located=False)[0]

    def _condition(
        self,
        points: torch.Tensor,
        state: torch.Tensor,
        located: bool,
        world: torch.Tensor | None = None,
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        """``condition``, and where ``located``, the current cloud's first keypoint, x and y
        in metres (B, 2), from the same encoder pass. ``world``: see ``_join``."""
        z, keypoint = self._encode(points, state.shape[1], located)
        return self._join(z, state, world), keypoint

    def _encode(
        self, points: torch.Tensor, t: int, located: bool
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        """Cloud latents (B * T_obs, L) and, where ``located``, the first keypoint (B, 2)."""
        if points.dim() != 4:
            raise encoders.InvalidPointCloud(
                f"expected clouds of shape (B, T_obs, N, 3), got {tuple(points.shape)}"
            )
        b = points.shape[0]
        flat = points.reshape(b * t, *points.shape[2:])
        if self.config.cloud_normalisation == "isotropic" and flat.shape[-1] == 3:
            flat = self.cloud_scale(flat)
        if not located:
            return self.encoder(flat), None
        z, keypoints = self.encoder.located(flat)
        # keypoints move with a scale of the cloud, so the normalisation is undone on them
        keypoint = keypoints.reshape(b, t, *keypoints.shape[1:])[:, -1, 0, :2]
        return z, keypoint * self.cloud_scale.radius.to(keypoint.dtype)

    def _join(
        self, z: torch.Tensor, state: torch.Tensor, world: torch.Tensor | None = None
    ) -> torch.Tensor:
        """Cloud latents and the state MLP's features -> o_cond (B, T_obs * (L + 64)), the
        ``state_withheld`` parts set to the middle of their range; with
        ``state_withheld_while="relative_goal"`` only for samples whose ``world`` (B,) flag
        is below one half (None: every sample withheld)."""
        b, t = state.shape[:2]
        s = self.state_normalizer.normalize(state.reshape(b * t, -1))
        if self.config.state_withheld:
            seen = self.state_seen.to(s.dtype).expand(b, t, -1)
            if world is not None and self.config.state_withheld_while == "relative_goal":
                shown = (world > 0.5).reshape(b, 1, 1)
                seen = torch.where(shown, torch.ones_like(seen), seen)
            s = s * seen.reshape(b * t, -1)
        s = self.state_mlp(s)
        return torch.cat([z.to(s.dtype), s], dim=-1).reshape(b, -1)

    def _schedulers(self):
        if self._train_scheduler is None:
            from diffusers import DDIMScheduler, DDPMScheduler  # lazy: ~2 s import

            c = self.config
            common = dict(
                num_train_timesteps=c.num_train_timesteps,
                beta_start=c.beta_start,
                beta_end=c.beta_end,
                beta_schedule=c.beta_schedule,
                clip_sample=c.clip_sample,
                prediction_type=c.prediction_type,
            )
            self._train_scheduler = DDPMScheduler(variance_type="fixed_small", **common)
            self._infer_scheduler = DDIMScheduler(set_alpha_to_one=True, steps_offset=0, **common)
        return self._train_scheduler, self._infer_scheduler

    def compute_loss(
        self,
        batch: Mapping[str, torch.Tensor],
        generator: torch.Generator | None = None,
        rows: slice | None = None,
    ) -> torch.Tensor:
        """batch: point_cloud (B, T_obs, N, 3), state (B, T_obs, S), action (B, H, A), raw
        units. Noise and steps are drawn from ``generator`` (on the batch's device).

        ``rows``: only those samples go through the encoder and the U-Net, and the result is
        their share of the whole batch's loss. The noise and steps are still drawn for the
        whole batch, so shares over disjoint rows add up to the batch's loss and its
        gradient (data parallelism, ``train/parallel.py``)."""
        rows = slice(None) if rows is None else rows
        c = self.config
        scheduler, _ = self._schedulers()
        x0 = self.action_normalizer.normalize(self.planner_actions(batch))
        b = x0.shape[0]
        noise = torch.randn(x0.shape, generator=generator, device=x0.device, dtype=x0.dtype)
        steps = torch.randint(
            0, scheduler.config.num_train_timesteps, (b,), generator=generator, device=x0.device
        )
        if x0[rows].shape[0] == 0:
            return x0.new_zeros(())  # an empty share (the draws above keep the generator in step)
        weight = c.keypoint_goal_weight
        world = None
        if c.state_withheld_while == "relative_goal":
            world = batch["world_goal"][rows, c.action_start]
        cond, keypoint = self._condition(
            batch["point_cloud"][rows], batch["state"][rows], located=bool(weight), world=world
        )
        noisy = scheduler.add_noise(x0[rows], noise[rows], steps[rows])
        pred = self.unet(noisy, steps[rows], cond)
        target = (x0 if c.prediction_type == "sample" else noise)[rows]
        loss = F.mse_loss(pred, target, reduction="sum") / x0.numel()
        if weight:
            loss = loss + weight * self.keypoint_goal_loss(batch, rows, keypoint)
        return loss

    def keypoint_goal_loss(
        self,
        batch: Mapping[str, torch.Tensor],
        rows: slice = slice(None),
        keypoint: torch.Tensor | None = None,
    ) -> torch.Tensor:
        """Mean squared planar distance (m^2) between the encoder's first keypoint in the
        current cloud and the stance goal (command entries 16-17) of the window's current
        step in the current pelvis frame, over the windows whose current step is not in a
        world-goal subtask (the batch's ``world_goal`` flags, where it has them: the carry to
        the bin and the place, whose goal the cloud need not show). Why (beyond the paper):
        the demos' own stance commands say where each scene wants the robot to stand; tying
        an equivariant point to that place would give the walk an input that moves with the
        scene, which the diffusion loss alone learned from 25 demos and not from 10
        (docs/results/task1-long-keypoints). Measured at budget 10 it does not: the keypoint
        stays further from the goal than a constant point, with the flags or without
        (docs/results/task1-long-kpgoal).

        On a task that stands (Task 2), the batch's ``place_goal`` (B, H, 2) is the target
        instead, in every window: where the demo's wrists end the carry, over the bin, a
        place in the scene the cloud shows (train/loop.py). Why: the planners carry the box
        to a wall of a snug bin, and the diffusion loss barely rewards reading where the
        bin is (docs/results/goal-oneside).

        ``keypoint_target="grasp"``: the batch's ``grasp_point`` (B, H, 2), where the demo's
        palms close on the box seen from the current pelvis, is the target, over the windows
        whose current step is before the lift (``before_lift``). Why: a place on the box is
        in the cloud, which a stance goal in front of it is not (docs/results/task1-long-kpgoal,
        docs/results/task1-deep-grasp).

        ``rows``: the share of those rows' keypoints, as in ``compute_loss``. ``keypoint``:
        those rows' first keypoints (B, 2) where the caller has them from its own encoder
        pass (``compute_loss``); else they are computed here."""
        if keypoint is None:
            keypoint = self.encoder.keypoints(batch["point_cloud"][rows, -1])[:, 0, :2]
        now = self.config.n_obs_steps - 1
        if self.config.keypoint_target == "grasp":
            if "grasp_point" not in batch or "before_lift" not in batch:
                raise PolicyConfigError(
                    "keypoint_target='grasp' trains on each step's grasp_point and "
                    "before_lift flag; the batch has none (the training loop adds them)"
                )
            return _masked_square(
                keypoint, batch["grasp_point"][:, now], batch["before_lift"][:, now] > 0.5, rows
            )
        if "place_goal" in batch:
            return _masked_square(keypoint, batch["place_goal"][:, now], None, rows)
        goal = goal_to_pelvis(batch["action"][:, now : now + 1], batch["state"])
        relative = batch["world_goal"][:, now] < 0.5 if "world_goal" in batch else None
        return _masked_square(keypoint, goal[:, 0, Command.BASE_GOAL][:, :2], relative, rows)

    # ---------------------------------------------------------------- inference paths
    def set_inference(self, precision: str = "fp32", compile: bool = False) -> str:
        """Choose the inference path; returns the precision in use.

        ``fp32``: the plain eager path. ``bf16`` / ``int8``: ``fast.inference_copy`` of the
        U-Net with convolutions as GEMMs, its weights in bf16 / its large convolutions' in
        int8 (B = 1 planning is bound by reading the weights; the encoder, the conditioning
        and the DDIM update stay float32). ``auto``: see ``resolve_precision``. ``compile``
        wraps the U-Net in torch.compile (CUDA: mode "reduce-overhead", i.e. CUDA graphs).
        Call it again after changing the weights: the copy is taken now."""
        precision = resolve_precision(precision, self.unet, self.device, self.example_inputs())
        net = path_copy(self.unet, precision)
        if compile:
            base = net if net is not None else self.unet
            mode = "reduce-overhead" if self.device.type == "cuda" else None
            net = torch.compile(base, mode=mode, dynamic=False)
        self._fast_unet = net
        self.precision = precision
        return precision

    @property
    def inference_net(self) -> nn.Module:
        """The U-Net the current inference path plans with (``set_inference``)."""
        return self._fast_unet if self._fast_unet is not None else self.unet

    @torch.inference_mode()
    def sample(
        self,
        points: torch.Tensor,
        state: torch.Tensor,
        generator: torch.Generator | None = None,
        return_window: bool = False,
    ) -> torch.Tensor:
        """DDIM from seeded noise. points (B, T_obs, N, 3), state (B, T_obs, S) ->
        executed steps (B, T_act, A) in raw units (or the whole (B, H, A) window)."""
        c = self.config
        window, keypoint = self.plan_window(points, state, generator)
        x = self.commands(window, state, keypoint)
        if return_window:
            return x
        return x[:, c.action_start : c.action_start + c.n_action_steps]

    def commands(
        self, window: torch.Tensor, state: torch.Tensor, keypoint: torch.Tensor | None = None
    ) -> torch.Tensor:
        """A planned window (``plan_window``) read in its frames -> (B, H, A) commands."""
        c = self.config
        x = window
        if c.goal_frame == "pelvis":
            x = goal_to_world(x, state)
        elif c.goal_frame == "subtask":
            x = from_planned(x, state)
        elif c.goal_frame == "keypoint":
            x = from_planned(x, state, keypoint)
        elif c.goal_frame == "keypoint_world":
            x = from_planned_beside(x, state, keypoint)
        if c.wrist_frame == "place":
            x = wrists_from_place(x, keypoint.to(x.dtype))
        if c.action_deadband:
            x = apply_deadband(x, torch.tensor(c.action_deadband, dtype=x.dtype, device=x.device))
        return x

    @torch.inference_mode()
    def plan_window(
        self,
        points: torch.Tensor,
        state: torch.Tensor,
        generator: torch.Generator | None = None,
        world: torch.Tensor | None = None,
        latched: torch.Tensor | None = None,
    ) -> tuple[torch.Tensor, torch.Tensor | None]:
        """The planned window (B, H, planned_dim) in raw units, flags included, before any
        goal frame is read, and the first keypoint where sampling reads it. ``world`` (B,):
        which samples see the ``state_withheld`` parts under "relative_goal"; None: as
        ``sample`` plans, withheld, and again from the same noise with the full state where
        that plan's first executed step is flagged world. ``latched`` (B,) bool: samples
        planned as world outright (``world_latch``): the full state, the flag held at 1."""
        c = self.config
        was_training = self.training
        self.eval()
        z, keypoint = self._encode(points, state.shape[1], located=c.reads_keypoint)
        replan = world is None and c.state_withheld_while == "relative_goal"
        if world is None and latched is not None:
            world = latched.to(self.device, torch.float32)
        cond = self._join(z, state, world)
        gen = generator if generator is not None else self._generator
        noise = torch.randn(
            (cond.shape[0], c.horizon, c.planned_dim), generator=gen, dtype=torch.float32
        ).to(self.device)
        x = self.action_normalizer.unnormalize(self.denoise(cond, noise, held=latched))
        if replan:
            shown = x[:, c.action_start, -1] > 0.5
            if latched is not None:
                shown &= ~latched.to(self.device)  # planned with the full state already
            if shown.any():
                full = self._join(
                    z[shown.repeat_interleave(state.shape[1])], state[shown], shown[shown]
                )
                x[shown] = self.action_normalizer.unnormalize(self.denoise(full, noise[shown]))
        self.train(was_training)
        return x, keypoint

    @torch.inference_mode()
    def denoise(
        self, cond: torch.Tensor, noise: torch.Tensor, held: torch.Tensor | None = None
    ) -> torch.Tensor:
        """The DDIM chain (deterministic, eta = 0) from ``noise`` (B, H, A) under ``cond``
        (B, C) to the normalised window: what ``sample`` and the sensitivity measure share.
        ``held`` (B,) bool: samples whose world flag (the last entry) is held at 1 in the
        predicted clean window of every step, so the rest is planned given it."""
        _, scheduler = self._schedulers()
        net = self.inference_net
        scheduler.set_timesteps(self.config.num_inference_steps)
        if held is not None and held.any():
            flag = torch.ones(self.config.planned_dim, device=self.device)
            flag = self.action_normalizer.normalize(flag)[-1]
            held = held.to(self.device)
        else:
            held = None
        x = noise
        for k in scheduler.timesteps:
            out = net(*cast_inputs((x, k.to(self.device), cond), self.precision)).float()
            if held is not None:
                out[held, :, -1] = flag
            x = scheduler.step(out, k, x, eta=0.0).prev_sample
        return x

    def example_inputs(self) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
        """A B = 1 U-Net call's (x, step, cond), for timing the inference paths."""
        c, gen = self.config, torch.Generator().manual_seed(0)
        x = torch.randn(1, c.horizon, c.planned_dim, generator=gen)
        cond = torch.randn(1, self.cond_dim, generator=gen)
        step = torch.tensor(0)
        return x.to(self.device), step.to(self.device), cond.to(self.device)

    # ---------------------------------------------------------------- save / load
    def num_parameters(self, module: nn.Module | None = None) -> int:
        return sum(p.numel() for p in (module or self).parameters())

    def save_pretrained(self, directory: str | os.PathLike, extra: dict | None = None) -> Path:
        """config.json + model.safetensors (weights and normaliser statistics), atomically."""
        from safetensors.torch import save_file

        directory = Path(directory)
        directory.mkdir(parents=True, exist_ok=True)
        tensors = {k: v.detach().cpu().contiguous() for k, v in self.state_dict().items()}
        atomic_write(directory / "model.safetensors", lambda p: save_file(tensors, str(p)))
        meta = {
            "format": FORMAT,
            "planner": self.config.to_dict(),
            "encoder_class": type(self.encoder).__name__,
            "encoder_parameters": self.num_parameters(self.encoder),
            "unet_parameters": self.num_parameters(self.unet),
            **(extra or {}),
        }
        atomic_write_json(directory / "config.json", meta)
        return directory

    @classmethod
    def from_pretrained(
        cls,
        directory: str | os.PathLike,
        device: str | torch.device = "cpu",
        expect: Mapping[str, Any] | None = None,
        seed: int = 0,
        precision: str = "fp32",
    ) -> DP3Planner:
        """Load a saved policy. ``expect`` names config fields that must match (e.g.
        ``{"encoder": "pointnet"}``); any mismatch between the saved config, the tensors and
        what this code builds raises CheckpointMismatch naming it. ``precision`` picks the
        inference path (see ``set_inference``; "auto" is the fast one where it pays)."""
        from safetensors.torch import load_file

        directory = Path(directory)
        cfg_path, weights_path = directory / "config.json", directory / "model.safetensors"
        for p in (cfg_path, weights_path):
            if not p.exists():
                raise CheckpointMismatch(f"{p} is missing: not a saved policy directory")
        try:
            meta = json.loads(cfg_path.read_text())
        except (OSError, ValueError) as err:
            raise CheckpointMismatch(
                f"{cfg_path} is not readable JSON ({err}): the saved policy is damaged; "
                "restore it or train again"
            ) from None
        if meta.get("format") != FORMAT:
            raise CheckpointMismatch(
                f"{cfg_path}: format {meta.get('format')!r}, this code reads {FORMAT!r}"
            )
        try:
            config = PlannerConfig.from_dict(meta["planner"])
        except (PolicyConfigError, TypeError) as e:
            raise CheckpointMismatch(f"{cfg_path}: config does not match this code: {e}") from e
        for key, want in (expect or {}).items():
            have = getattr(config, key, None)
            if isinstance(want, list | tuple):
                want, have = tuple(want), tuple(have) if have is not None else None
            if have != want:
                raise CheckpointMismatch(
                    f"{directory}: saved config has {key}={have!r}, expected {want!r}"
                )
        model = cls(config, device="cpu", seed=seed)
        if meta.get("encoder_class") not in (None, type(model.encoder).__name__):
            raise CheckpointMismatch(
                f"{directory}: saved with encoder class {meta['encoder_class']}, "
                f"{config.encoder!r} builds {type(model.encoder).__name__}"
            )
        try:
            tensors = load_file(str(weights_path))
        except Exception as err:  # safetensors raises its own error types for damaged files
            raise CheckpointMismatch(
                f"{weights_path} cannot be read ({type(err).__name__}: {err}): the saved "
                "weights are damaged; restore them or train again"
            ) from None
        own = model.state_dict()
        missing = sorted(set(own) - set(tensors))
        unexpected = sorted(set(tensors) - set(own))
        shapes = [
            f"{k}: saved {tuple(tensors[k].shape)}, built {tuple(own[k].shape)}"
            for k in sorted(set(own) & set(tensors))
            if tensors[k].shape != own[k].shape
        ]
        if missing or unexpected or shapes:
            parts = []
            if missing:
                parts.append(f"missing tensors {missing[:5]}{'...' if len(missing) > 5 else ''}")
            if unexpected:
                more = "..." if len(unexpected) > 5 else ""
                parts.append(f"unexpected tensors {unexpected[:5]}{more}")
            if shapes:
                parts.append(f"shape mismatches {shapes[:5]}")
            raise CheckpointMismatch(
                f"{weights_path} does not match the model built from its config "
                f"(encoder {config.encoder!r}): " + "; ".join(parts)
            )
        model.load_state_dict(tensors)
        model.to(device)
        model.device = torch.device(device)
        model.eval()
        model.set_inference(precision)
        return model
