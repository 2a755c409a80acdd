"""Training checkpoints: safetensors for every tensor, JSON for everything else, atomic.

One checkpoint is ``checkpoints/epoch_XXXX.safetensors`` (model/*, ema/*, optim/<i>/<key>,
rng/*) plus ``epoch_XXXX.json`` (epoch, step, optimiser param groups, LR-scheduler and EMA
scalars); one inside an epoch is ``epoch_XXXX_step_YYYYYYYY.*`` (XXXX epochs done), so it
never overwrites the pair the latest pointer may still name, and names sort in training
order. ``checkpoints/latest.json`` names the newest complete pair and is written last,
so a crash while writing leaves the previous checkpoint in charge. Restoring all of it
(weights, AdamW moments, schedule position, EMA, torch RNG, data-order epoch) makes a
resumed run bit-identical to an uninterrupted one on a deterministic backend.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import torch

from equivdp3.io import atomic_write, atomic_write_json
from equivdp3.train.exceptions import CheckpointCorrupt

LATEST = "latest.json"


def _optimizer_tensors(optimizer: torch.optim.Optimizer) -> tuple[dict, dict]:
    state = optimizer.state_dict()
    tensors, scalars = {}, {}
    for idx, entry in state["state"].items():
        for key, value in entry.items():
            if torch.is_tensor(value):
                tensors[f"optim/{idx}/{key}"] = value
            else:
                scalars[f"{idx}/{key}"] = value
    return tensors, {"param_groups": state["param_groups"], "scalars": scalars}


def _optimizer_state(tensors: dict, meta: dict) -> dict:
    state: dict[int, dict[str, Any]] = {}
    for name, value in tensors.items():
        if name.startswith("optim/"):
            _, idx, key = name.split("/", 2)
            state.setdefault(int(idx), {})[key] = value
    for name, value in meta["scalars"].items():
        idx, key = name.split("/", 1)
        state.setdefault(int(idx), {})[key] = value
    return {"state": state, "param_groups": meta["param_groups"]}


def save_checkpoint(
    directory: Path,
    *,
    epoch: int,
    step: int,
    model: torch.nn.Module,
    optimizer: torch.optim.Optimizer,
    lr_scheduler,
    ema,
    generator: torch.Generator,
    extra: dict | None = None,
    keep: int = 1,
    mid_epoch: bool = False,
) -> Path:
    """Write the checkpoint for the end of ``epoch`` (or, ``mid_epoch``, at ``step`` after
    ``epoch`` epochs); keep the newest ``keep``."""
    from safetensors.torch import save_file

    directory.mkdir(parents=True, exist_ok=True)
    tensors = {f"model/{k}": v for k, v in model.state_dict().items()}
    ema_state = ema.state_dict()
    names = [n for n, _ in model.named_parameters()]
    shadow = ema_state.pop("shadow_params")
    tensors.update({f"ema/{n}": t for n, t in zip(names, shadow, strict=True)})
    opt_tensors, opt_meta = _optimizer_tensors(optimizer)
    tensors.update(opt_tensors)
    tensors["rng/torch_cpu"] = torch.get_rng_state()
    tensors["rng/loss"] = generator.get_state()
    if torch.cuda.is_available():
        tensors["rng/cuda"] = torch.cuda.get_rng_state()
    tensors = {k: v.detach().cpu().contiguous() for k, v in tensors.items()}
    sched = {k: v for k, v in lr_scheduler.state_dict().items() if k != "lr_lambdas"}
    meta = {
        "epoch": epoch,
        "step": step,
        "optimizer": opt_meta,
        "lr_scheduler": sched,
        "ema": ema_state,
        "rng_device": generator.device.type,
        **(extra or {}),
    }
    stem = f"epoch_{epoch:04d}" + (f"_step_{step:08d}" if mid_epoch else "")
    atomic_write(directory / f"{stem}.safetensors", lambda p: save_file(tensors, str(p)))
    atomic_write_json(directory / f"{stem}.json", meta)
    finished = bool((extra or {}).get("finished", False))
    atomic_write_json(directory / LATEST, {"epoch": epoch, "stem": stem, "finished": finished})
    old = sorted(directory.glob("epoch_*.safetensors"))
    for path in old[:-keep] if keep > 0 else []:
        path.unlink(missing_ok=True)
        path.with_suffix(".json").unlink(missing_ok=True)
    return directory / f"{stem}.safetensors"


def _damaged(path: Path, err: Exception) -> CheckpointCorrupt:
    return CheckpointCorrupt(
        f"{path} cannot be read back ({type(err).__name__}: {err}): the checkpoint is "
        "damaged. Restore it, or start the run over with --force (the dataset and config "
        "are untouched)"
    )


def latest_checkpoint(directory: Path) -> dict | None:
    path = directory / LATEST
    if not path.exists():
        return None
    try:
        latest = json.loads(path.read_text())
        return {"stem": str(latest["stem"]), **latest}
    except (OSError, ValueError, KeyError, TypeError) as err:
        raise _damaged(path, err) from None


def load_checkpoint(
    directory: Path,
    *,
    model: torch.nn.Module,
    optimizer: torch.optim.Optimizer,
    lr_scheduler,
    ema,
    generator: torch.Generator,
) -> dict:
    """Restore everything ``save_checkpoint`` wrote; returns its JSON metadata."""
    from safetensors.torch import load_file

    latest = latest_checkpoint(directory)
    if latest is None:
        raise FileNotFoundError(f"no {LATEST} in {directory}: nothing to resume from")
    stem = latest["stem"]
    weights, meta_path = directory / f"{stem}.safetensors", directory / f"{stem}.json"
    try:
        tensors = load_file(str(weights))
    except Exception as err:  # safetensors raises its own error types for damaged files
        raise _damaged(weights, err) from None
    try:
        meta = json.loads(meta_path.read_text())
        model.load_state_dict({k[6:]: v for k, v in tensors.items() if k.startswith("model/")})
        device = next(model.parameters()).device
        opt_state = _optimizer_state(tensors, meta["optimizer"])
        optimizer.load_state_dict(opt_state)
        lr_scheduler.load_state_dict({**lr_scheduler.state_dict(), **meta["lr_scheduler"]})
        names = [n for n, _ in model.named_parameters()]
        ema_state = dict(meta["ema"])
        ema_state["shadow_params"] = [tensors[f"ema/{n}"].to(device) for n in names]
        ema.load_state_dict(ema_state)
        torch.set_rng_state(tensors["rng/torch_cpu"])
        generator.set_state(tensors["rng/loss"])
    except (OSError, ValueError, KeyError, TypeError, RuntimeError) as err:
        raise _damaged(directory / f"{stem}.{{json,safetensors}}", err) from None
    if "rng/cuda" in tensors and torch.cuda.is_available():
        torch.cuda.set_rng_state(tensors["rng/cuda"])
    return meta
