"""Training throughput of the real loop (``train()``: batching, the step, the AdamW and EMA
updates) per encoder and setting, interleaved in one run so the ratios hold on a shared
machine: the graph on every point on one thread (the baseline), the graph on the pool
winners on one and two threads, and two data-parallel processes of one thread each
(``TrainConfig.processes``).

    .venv/bin/python benchmarks/training_loop.py
    .venv/bin/python benchmarks/training_loop.py --dataset STORE --encoders equivdp3 \\
        --steps 60 --repeats 3 --json docs/results/benchmarks/training_loop.json
    PYTHONPATH=OTHER_CHECKOUT/src .venv/bin/python benchmarks/training_loop.py \\
        --settings "winners, 2 processes x 1 thread" --encoders equivdp3   # another code's rate
    .venv/bin/python benchmarks/training_loop.py --dataset STORE --encoders equivdp3_attention \\
        --policy '{"keypoint_goal_weight": 10, "keypoint_target": "grasp"}'   # a recipe's planner

The rate is each run's own ``samples_per_s`` (its epoch's loop time: the processes' start,
the data loading, validation and the final checkpoint are outside it). Without
``--dataset`` the store is built here: episodes of structured synthetic scenes (a plane
under a box and a cylinder), 1024 points, the G1's state and the 23-d command. Speed is
measured here, never asserted in tests; tests/train checks that every setting trains alike.
"""

from __future__ import annotations

import argparse
import json
import statistics
import tempfile
from pathlib import Path

import numpy as np
import torch

from equivdp3 import machine
from equivdp3.data import DatasetWriter
from equivdp3.encoders.synthetic import structured_clouds
from equivdp3.io import read_jsonl
from equivdp3.spec import COMMAND_DIM, STATE_DIM
from equivdp3.train import make_config, train

SETTINGS = {  # name: (train overrides, encoder kwargs)
    # the code before the fast paths: the graph on every point, torch's default AdamW
    "every point, 1 thread": (
        {"num_threads": 1, "fused_optimizer": False},
        {"winners_backward": False},
    ),
    "winners, 1 thread": ({"num_threads": 1}, {}),
    "winners, 2 threads": ({"num_threads": 2}, {}),
    "winners, 2 processes x 1 thread": ({"num_threads": 1, "processes": 2}, {}),
}
BASELINE = "every point, 1 thread"


def synthetic_store(path: Path, episodes: int = 8, length: int = 120) -> Path:
    gen = torch.Generator().manual_seed(0)
    rng = np.random.default_rng(0)
    attrs = {
        "task": "synthetic_scenes",
        "condition": "id",
        "generator": "benchmarks/training_loop.py",
        "seeds": {"base": 0},
        "units": {"length": "m"},
        "frames": {"point_cloud": "pelvis"},
    }
    writer = DatasetWriter(path, attrs=attrs)
    for e in range(episodes):
        clouds = structured_clouds(length, 1024, gen).float().numpy()
        state = rng.uniform(-1, 1, (length, STATE_DIM))
        action = np.cumsum(rng.normal(0, 0.02, (length, COMMAND_DIM)), axis=0)
        writer.add_episode(clouds, state, action, {"seed": e})
    return path


def accepts(encoder: str, kwargs: dict) -> bool:
    from equivdp3 import encoders

    try:
        encoders.encoder_class(encoder)(**kwargs)
    except TypeError:
        return False
    return True


def policy_overrides(policy: dict, encoder_kwargs: dict) -> dict | None:
    """The ``--policy`` overrides with a setting's encoder kwargs merged into theirs."""
    merged = dict(policy)
    if encoder_kwargs:
        merged["encoder_kwargs"] = {**merged.get("encoder_kwargs", {}), **encoder_kwargs}
    return merged or None


def run(args, store: Path, scratch: Path) -> dict[str, dict[str, float]]:
    """{encoder: {setting: samples/s}}, every (encoder, setting) trained in turn within each
    repeat."""
    rates: dict[tuple[str, str], list[float]] = {}
    for repeat in range(args.repeats):
        for name in args.encoders:
            for setting in args.settings:
                overrides, kwargs = SETTINGS[setting]
                if kwargs and not accepts(name, kwargs):
                    continue  # no max-pool graph to put on every point
                out = scratch / f"{name}-{setting}-{repeat}".replace(" ", "_")
                cfg = make_config(
                    store,
                    out,
                    encoder=name,
                    preset=args.preset,
                    batch_size=args.batch,
                    max_steps=args.steps,
                    epochs=1,
                    checkpoint_every_steps=None,
                    max_val_windows=0,
                    policy_overrides=policy_overrides(args.policy, kwargs),
                    **overrides,
                )
                train(cfg, progress=False)
                rate = read_jsonl(out / "train_log.jsonl")[-1]["samples_per_s"]
                rates.setdefault((name, setting), []).append(rate)
                print(f"  repeat {repeat + 1}: {name}, {setting}: {rate:.1f} samples/s")
    results: dict[str, dict[str, float]] = {}
    for (name, setting), v in rates.items():
        results.setdefault(name, {})[setting] = statistics.median(v)
    return results


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--encoders", nargs="+", default=["equivdp3", "pointnet", "blind"])
    ap.add_argument("--dataset", help="a training store (default: synthetic scenes built here)")
    ap.add_argument("--preset", default="cpu")
    ap.add_argument("--batch", type=int, default=16, help="the cpu recipe's batch size")
    ap.add_argument("--steps", type=int, default=40, help="steps per timed run")
    ap.add_argument("--repeats", type=int, default=3, help="interleaved repeats per setting")
    ap.add_argument("--settings", nargs="+", choices=list(SETTINGS), default=list(SETTINGS))
    ap.add_argument(
        "--policy", type=json.loads, default={}, help="planner overrides, JSON (as --set policy.*)"
    )
    ap.add_argument("--json", help="write the stamped results here")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="equivdp3-loop-") as tmp:
        scratch = Path(tmp)
        store = Path(args.dataset) if args.dataset else synthetic_store(scratch / "store.zarr")
        results = run(args, store, scratch)
    print(
        f"{machine.describe()}; torch {torch.__version__}, {args.preset} preset, batch "
        f"{args.batch}, {args.steps} steps per run, median of {args.repeats}, "
        f"store {args.dataset or 'synthetic scenes'}, policy overrides {args.policy or 'none'}"
    )
    print("| Encoder | setting | samples/s | against every point, 1 thread |")
    print("|---|---|---|---|")
    for name, by_setting in results.items():
        base = by_setting.get(BASELINE)
        for setting, rate in by_setting.items():
            ratio = f"{rate / base:.2f}x" if base else "-"
            print(f"| {name} | {setting} | {rate:.1f} | {ratio} |")
    if args.json:
        from equivdp3.io import atomic_write_json
        from equivdp3.stamp import benchmark_record

        record = {
            "preset": args.preset,
            "batch": args.batch,
            "steps": args.steps,
            "repeats": args.repeats,
            "settings": args.settings,
            "dataset": args.dataset or "synthetic scenes",
            "policy": args.policy,
            "samples_per_s": results,
        }
        atomic_write_json(args.json, benchmark_record(record))


if __name__ == "__main__":
    main()
