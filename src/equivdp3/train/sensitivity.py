"""Does the planned chunk depend on the cloud? An offline measure on logged observations.

The planner conditions its denoiser on, per observation step, the encoder's cloud latent and
the state MLP's features. On observation windows from a run's held-out episodes (its budget
episodes where none are held out) each of the two parts is moved along random directions by
``epsilon`` times each of its dimensions' spread over those windows, with the DDIM noise held
fixed, and the change of the executed chunk (RMS over its steps and non-constant command
entries, in the planner's normalised units, where the training range is [-1, 1]) is divided
by ``epsilon``. The two numbers are comparable: each says how far the plan moves when its
input moves by a typical amount. A planner that ignores its cloud has a cloud sensitivity
near zero next to its state sensitivity; the blind control's (a constant latent) is exactly
zero, and ``proprio``, without a cloud latent, has none.

What it does not tell: that the cloud is used *well*. The perception probes (``eval
--probe``) measure what the dependence does to success.
"""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch

from equivdp3.data import validate
from equivdp3.data.exceptions import DatasetError
from equivdp3.io import atomic_write_json
from equivdp3.layout import SENSITIVITY
from equivdp3.policy.planner import DP3Planner
from equivdp3.stamp import stamp
from equivdp3.train.exceptions import TrainConfigError
from equivdp3.train.windows import WindowDataset

FILENAME = SENSITIVITY  # in the run directory


@dataclass(frozen=True)
class SensitivityConfig:
    windows: int = 64  # observation windows drawn (seeded) from the episodes
    directions: int = 4  # random directions per window and part
    epsilon: float = 0.1  # step, in units of each dimension's spread over the windows
    seed: int = 0

    def __post_init__(self) -> None:
        if self.windows < 2 or self.directions < 1:
            raise TrainConfigError("sensitivity needs windows >= 2 and directions >= 1")
        if not self.epsilon > 0:
            raise TrainConfigError(f"sensitivity epsilon must be > 0, got {self.epsilon}")


def chunk_sensitivity(
    planner: DP3Planner, points: torch.Tensor, state: torch.Tensor, config: SensitivityConfig
) -> dict:
    """points (M, T_obs, N, 3), state (M, T_obs, S) -> the cloud's and the state's
    sensitivity (mean and standard error over the M windows; the cloud's is None for a
    planner without a cloud latent) and their ratio."""
    c = planner.config
    latent = int(planner.encoder.latent_dim)
    gen = torch.Generator().manual_seed(config.seed)
    planner.eval()
    with torch.inference_mode():
        cond = planner.condition(points.to(planner.device), state.to(planner.device)).float()
    m = cond.shape[0]
    parts = cond.reshape(m, c.n_obs_steps, -1)
    spread = parts.std(dim=0, keepdim=True)  # (1, T_obs, L + W)
    noise = torch.randn((m, c.horizon, c.planned_dim), generator=gen).to(planner.device)
    steps = slice(c.action_start, c.action_start + c.n_action_steps)
    live = ~planner.action_normalizer.constant  # pinned entries never move

    def executed(conditioning: torch.Tensor) -> torch.Tensor:
        window = planner.denoise(conditioning.reshape(m, -1), noise)
        return window[:, steps][..., live]

    base = executed(parts)
    result: dict = {}
    for name, dims in (("cloud", slice(0, latent)), ("state", slice(latent, None))):
        part = torch.zeros(parts.shape[-1], dtype=torch.bool)
        part[dims] = True
        if not part.any():
            result[name], result[f"{name}_se"] = None, None
            continue
        per_window = torch.zeros(m)
        for _ in range(config.directions):
            step = torch.randn(parts.shape, generator=gen).to(parts.device) * spread * part
            moved = executed(parts + config.epsilon * step)
            rms = (moved - base).pow(2).mean(dim=(1, 2)).sqrt()
            per_window += rms.cpu() / config.epsilon / config.directions
        result[name] = float(per_window.mean())
        result[f"{name}_se"] = float(per_window.std() / np.sqrt(m))
    cloud, state_s = result["cloud"], result["state"]
    result["ratio"] = None if cloud is None or not state_s else cloud / state_s
    result["dead_cloud_dims"] = int((spread[0, :, :latent] == 0).sum())
    return result


def run_sensitivity(
    run_dir: str | Path,
    config: SensitivityConfig | None = None,
    dataset: str | Path | None = None,
    device: str = "cpu",
) -> dict:
    """Measure a trained run (``<run>/policy``, ``config.json``, ``split.json``) on its
    dataset (``dataset`` overrides the path its config names) and write
    ``<run>/sensitivity.json`` atomically."""
    config = config or SensitivityConfig()
    run_dir = Path(run_dir)
    for name in ("config.json", "split.json", "policy/model.safetensors"):
        if not (run_dir / name).is_file():
            raise TrainConfigError(f"{run_dir} is not a trained run: {name} is missing")
    run = json.loads((run_dir / "config.json").read_text())
    split = json.loads((run_dir / "split.json").read_text())
    store = validate(dataset or run["dataset"]["path"], check_values=False)
    if store.n_episodes != split["n_episodes"]:
        raise DatasetError(
            f"{store.path}: {store.n_episodes} episodes, the run was split over "
            f"{split['n_episodes']}: not the dataset it was trained on"
        )
    planner = DP3Planner.from_pretrained(run_dir / "policy", device=device)
    c = planner.config
    source = "val" if split["val"] else "budget"
    arrays, ends = store.load(split[source])
    windows = WindowDataset(arrays, ends, c.horizon, c.n_obs_steps, c.n_action_steps)
    rng = np.random.default_rng(config.seed)
    ids = np.sort(rng.choice(len(windows), size=min(config.windows, len(windows)), replace=False))
    batch = windows.batch(ids)
    result = {
        **chunk_sensitivity(planner, batch["point_cloud"], batch["state"], config),
        "encoder": c.encoder,
        "episodes": source,
        "config": asdict(config),
        "stamp": stamp(device=device),
    }
    atomic_write_json(run_dir / FILENAME, result)
    return result
