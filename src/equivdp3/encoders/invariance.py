"""The paper's invariance table, as a function: mean ||f(g P) - f(P)|| / ||f(P)|| per group.

Groups: uniform SO(3) rotations (P -> P R^T), translations uniform in [-1, 1]^3 m
(P -> P + t), uniform scales log-uniform in [0.5, 2] (P -> s P). Clouds are structured
scenes (``synthetic.structured_clouds``); transforms are applied in float64 and the result
cast to float32, so the error measured is the encoder's own float32 error. Encoders are
freshly initialised from the seed, in eval mode (so pointnet_aug does not rotate)."""

from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import torch

from equivdp3.encoders.exceptions import InvalidPointCloud
from equivdp3.encoders.pointnet import random_rotations
from equivdp3.encoders.registry import available, make
from equivdp3.encoders.synthetic import random_scales, random_translations, structured_clouds
from equivdp3.io import atomic_write_json
from equivdp3.spec import PAPER_ENCODER_PARAMETERS
from equivdp3.stamp import stamp

GROUPS = ("rotation", "translation", "scale")

# (row label as in the paper, registry name, config). The default rows are the paper's three
# plus PointNet+Aug (in eval mode the PointNet network itself: augmentation gives no invariance
# by construction); DGCNN and PCT cost several times more per cloud on a CPU (README,
# Benchmarks, "Encoders"), so they are in ALL_ROWS (`check-invariance --all-encoders`) only.
DEFAULT_ROWS: tuple[tuple[str, str, dict], ...] = (
    ("EquivDP3 (ours)", "equivdp3", {}),
    ("PointNet", "pointnet", {}),
    ("PointNet+Aug", "pointnet_aug", {}),
    ("Ours, no LayerNorm", "equivdp3", {"layernorm": False}),
)
ALL_ROWS: tuple[tuple[str, str, dict], ...] = (
    *DEFAULT_ROWS[:3],
    ("DGCNN", "dgcnn", {}),
    ("PCT", "pct", {}),
    ("EquivDP3, chiral", "equivdp3_chiral", {}),
    ("EquivDP3 + centroid", "equivdp3_centroid", {}),
    ("EquivDP3 + keypoints", "equivdp3_keypoints", {}),
    ("EquivDP3 + attention keypoints", "equivdp3_attention", {}),
    DEFAULT_ROWS[3],
)

PAPER_PARAMETERS = {
    **PAPER_ENCODER_PARAMETERS,
    "equivdp3_chiral": PAPER_ENCODER_PARAMETERS["equivdp3"],  # one frame vector fewer to learn
    "equivdp3_centroid": PAPER_ENCODER_PARAMETERS["equivdp3"],  # 3 x 128 more weights
    "equivdp3_keypoints": PAPER_ENCODER_PARAMETERS["equivdp3"],  # 4 x 128 + 12 x 128 more
    "equivdp3_attention": PAPER_ENCODER_PARAMETERS["equivdp3"],  # a 3-64-64-4 MLP more
    "blind": PAPER_ENCODER_PARAMETERS["equivdp3"],  # the paper's blind keeps EquivDP3's encoder
    "proprio": 0,
}


@dataclass(frozen=True)
class InvarianceResult:
    """Relative latent errors of one encoder: mean and max over the trials, per group."""

    label: str
    encoder: str
    config: dict
    trials: int
    num_points: int
    rotation: float
    translation: float
    scale: float
    rotation_max: float
    translation_max: float
    scale_max: float


def seeded_encoder(name: str, seed: int, device: str | torch.device = "cpu", **cfg):
    """make(name, **cfg) with weights drawn from ``seed`` (the global RNG is left untouched)."""
    with torch.random.fork_rng(devices=[]):
        torch.manual_seed(seed)
        encoder = make(name, **cfg)
    return encoder.to(device)


def _relative_error(z: torch.Tensor, z_ref: torch.Tensor) -> torch.Tensor:
    return (z - z_ref).norm(dim=1) / z_ref.norm(dim=1).clamp_min(1e-30)


def run_invariance_check(
    trials: int = 100,
    num_points: int = 1024,
    seed: int = 0,
    device: str = "cpu",
    rows: tuple[tuple[str, str, dict], ...] = DEFAULT_ROWS,
    threads: int | None = 1,
) -> list[InvarianceResult]:
    """One result per row: each trial is its own cloud and its own random transform.

    ``threads``: torch intra-op threads while the check runs (restored afterwards); None
    leaves torch's setting. One by default: the encoders run many medium-sized ops, and on a
    shared 2-core machine two threads spent ~3x more CPU and wall time than one (measured:
    21 s vs 7.7 s for the EquivDP3 row at a load average of 3-4)."""
    if trials < 1:
        raise ValueError(f"trials must be >= 1, got {trials}")
    if num_points < 1:
        raise InvalidPointCloud(f"num_points must be >= 1, got {num_points}")
    if threads is not None and threads < 1:
        raise ValueError(f"threads must be >= 1 or None, got {threads}")
    previous = torch.get_num_threads()
    if threads is not None:
        torch.set_num_threads(threads)
    try:
        return _run(trials, num_points, seed, device, rows)
    finally:
        torch.set_num_threads(previous)


def _run(
    trials: int, num_points: int, seed: int, device: str, rows: tuple[tuple[str, str, dict], ...]
) -> list[InvarianceResult]:
    g = torch.Generator().manual_seed(seed)
    clouds64 = structured_clouds(trials, num_points, g)
    rot = random_rotations(trials, dtype=torch.float64, generator=g)
    trans = random_translations(trials, g)
    scale = random_scales(trials, g)
    variants = {
        "identity": clouds64,
        "rotation": clouds64 @ rot.transpose(1, 2),
        "translation": clouds64 + trans[:, None, :],
        "scale": clouds64 * scale[:, None, None],
    }
    batch = torch.cat([variants["identity"], *(variants[grp] for grp in GROUPS)])
    batch = batch.to(device=device, dtype=torch.float32)
    results = []
    for label, name, cfg in rows:
        encoder = seeded_encoder(name, seed, device, **cfg).float().eval()
        if encoder.latent_dim == 0:
            raise ValueError(f"{name!r} has latent width 0: a relative error is undefined")
        with torch.inference_mode():  # one call, all variants: encoders chunk it themselves
            z_ref, *z_groups = encoder(batch).split(trials)
            errors = {
                grp: _relative_error(z, z_ref) for grp, z in zip(GROUPS, z_groups, strict=True)
            }
        results.append(
            InvarianceResult(
                label=label,
                encoder=name,
                config=dict(cfg),
                trials=trials,
                num_points=num_points,
                **{grp: float(e.mean()) for grp, e in errors.items()},
                **{f"{grp}_max": float(e.max()) for grp, e in errors.items()},
            )
        )
    return results


def format_results(results: list[InvarianceResult], fmt: str = "md") -> str:
    """A Markdown table (| Encoder | Rotation | Translation | Scale |, mean relative error)
    or a JSON list of the full results."""
    if fmt == "json":
        return json.dumps([asdict(r) for r in results], indent=2)
    if fmt != "md":
        raise ValueError(f"format must be 'md' or 'json', got {fmt!r}")
    lines = ["| Encoder | Rotation | Translation | Scale |", "|---|---|---|---|"]
    for r in results:
        lines.append(f"| {r.label} | {r.rotation:.1e} | {r.translation:.1e} | {r.scale:.1e} |")
    if results:
        r = results[0]
        lines.append("")
        lines.append(
            f"Mean over {r.trials} random transforms of structured clouds, "
            f"{r.num_points} points, float32. Worst single trial:"
        )
        for r in results:
            lines.append(
                f"{r.label}: R {r.rotation_max:.1e}, t {r.translation_max:.1e}, s {r.scale_max:.1e}"
            )
    return "\n".join(lines)


def save_results(
    results: list[InvarianceResult], path: str | Path, command: str | None = None
) -> Path:
    """Write the results with the command that ran and the stamp of the code and machine
    that measured them (atomically); ``equivdp3 report`` sets them beside the paper's Table I
    when the file is ``<runs>/invariance.json``."""
    path = Path(path)
    record = {"stamp": stamp(), "results": [asdict(r) for r in results]}
    atomic_write_json(path, {"command": command, **record} if command else record)
    return path


def encoder_table() -> str:
    """One Markdown row per registered encoder: parameters (and the paper's), latent width,
    invariances by construction."""
    lines = [
        "| Encoder | Parameters | Paper | Latent | Invariant by construction to |",
        "|---|---|---|---|---|",
    ]
    for name in available():
        enc = seeded_encoder(name, 0)
        paper = PAPER_PARAMETERS.get(name)
        paper_s = "-" if paper is None else f"{paper // 1000}k" if paper else "0"
        lines.append(
            f"| {name} | {enc.num_parameters():,} | {paper_s} | {enc.latent_dim} | "
            f"{', '.join(enc.invariances)} |"
        )
    return "\n".join(lines)
