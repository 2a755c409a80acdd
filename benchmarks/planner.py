"""Planner speed: parameters, chunk latency (encoder + 10 DDIM steps, B = 1), the encoder's
share of it, each inference path (GEMM fp32, bf16, int8) against the plain float32 eager
path (speed-up and the chunk difference), the path ``auto`` picks on this machine, and
training throughput at the preset's batch size. Planning at B = 1 is bound by reading the
U-Net's weights, so each path's weight bytes per chunk are set against a memory bandwidth
measured in the same run (a STREAM-like copy): the share of that limit a path reaches.

    .venv/bin/python benchmarks/planner.py                       # both presets, every encoder
    .venv/bin/python benchmarks/planner.py --presets cpu --chunks 50
    .venv/bin/python benchmarks/planner.py --device cuda --paths bf16 --compile

Judged against the paper's real-time budget (160 ms per chunk = 8 steps at 50 Hz), its GPU
figure (52.2 ms, EquivDP3); CPUs differ, so the ratios here are against our own plain
path in the same run. Speed
is measured here, never asserted in tests. The untrained planners' normalisers are fitted to
[-1, 1], so chunk differences are in normalised units (commands span [-1, 1]).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import tempfile
import time

import numpy as np
import torch

from equivdp3 import encoders, machine
from equivdp3.encoders.synthetic import structured_clouds
from equivdp3.policy import DP3Planner, preset
from equivdp3.policy.fast import weight_bytes
from equivdp3.train import TRAIN_PRESETS

BUDGET_MS = 160.0
PAPER_GPU_MS = 52.2
DP3_CPU_CHUNK_S = (1.26, 1.45)
DP3_CPU_TRAIN_SPS = 4.8


def sync(device: torch.device) -> None:
    if device.type == "cuda":
        torch.cuda.synchronize(device)


CLOCK = {"wall": time.perf_counter, "cpu": time.thread_time}
clock = time.perf_counter


def timed(fn, n: int, device: torch.device, warmup: int = 1) -> list[float]:
    """Seconds per call; with ``--clock cpu`` (one thread) this thread's own CPU time, which
    neighbours on a shared machine do not inflate."""
    for _ in range(warmup):
        fn()
    out = []
    for _ in range(n):
        sync(device)
        t = clock()
        fn()
        sync(device)
        out.append(clock() - t)
    return out


def p95(xs: list[float]) -> float:
    return float(np.percentile(xs, 95))


def copy_bandwidth(device: torch.device, mib: int = 512, repeats: int = 5) -> float:
    """Bytes/s of the best of ``repeats`` copies of a ``mib`` MiB float32 buffer (read +
    write, as STREAM's copy counts them), at the current thread count."""
    src = torch.ones(mib * 2**20 // 4, device=device)
    dst = torch.empty_like(src)
    best = min(timed(lambda: dst.copy_(src), repeats, device))
    return 2 * src.numel() * 4 / best


def make_planner(
    preset_name: str,
    encoder: str,
    device: torch.device,
    n_points: int,
    conv_impl: str,
    **encoder_kwargs,
):
    torch.manual_seed(0)
    cfg = preset(
        preset_name,
        encoder=encoder,
        num_points=n_points,
        conv_impl=conv_impl,
        encoder_kwargs=encoder_kwargs,
    )
    planner = DP3Planner(cfg, device=device)
    c = planner.config
    planner.fit_normalizers(
        torch.rand(64, c.action_dim) * 2 - 1, torch.rand(64, c.state_dim) * 2 - 1
    )
    return planner.eval()


def history(planner: DP3Planner, rng: np.random.Generator) -> list[dict]:
    c = planner.config
    return [
        {
            "point_cloud": rng.normal(size=(c.num_points, 3)),
            "state": rng.uniform(-1, 1, c.state_dim),
        }
        for _ in range(c.n_obs_steps)
    ]


def chunk_stats(planner, obs, n, device, seed=0):
    def plan():
        planner.predict_action_chunk(obs, generator=torch.Generator().manual_seed(seed))

    return timed(plan, n, device)


def train_throughput(
    planner: DP3Planner, batch_size: int, steps: int, device, precision: str = "fp32"
) -> float:
    """Samples/s of whole training steps; ``precision`` "bf16" runs the forward pass under
    bf16 autocast as ``TrainConfig.precision`` does. The clouds are structured scenes, not
    noise: the encoders' graph covers each cloud's distinct max-pool winners, and how many
    there are depends on what the cloud shows (20-36 of 128 for these with an untrained
    EquivDP3, 11-21 for Task 1 clouds with a trained one)."""
    c = planner.config
    gen = torch.Generator().manual_seed(0)
    clouds = structured_clouds(batch_size * c.n_obs_steps, c.num_points, gen).float()
    batch = {
        "point_cloud": clouds.view(batch_size, c.n_obs_steps, c.num_points, 3),
        "state": torch.rand(batch_size, c.n_obs_steps, c.state_dim, generator=gen) * 2 - 1,
        "action": torch.rand(batch_size, c.horizon, c.action_dim, generator=gen) * 2 - 1,
    }
    batch = {k: v.to(device) for k, v in batch.items()}
    planner.train()
    opt = torch.optim.AdamW(planner.parameters(), lr=1e-4, betas=(0.95, 0.999))
    loss_gen = torch.Generator(device=device).manual_seed(0)

    autocast = torch.autocast(device.type, torch.bfloat16, enabled=precision == "bf16")

    def step():
        with autocast:
            loss = planner.compute_loss(batch, generator=loss_gen)
        opt.zero_grad(set_to_none=True)
        loss.backward()
        opt.step()

    times = timed(step, steps, device)
    planner.eval()
    return batch_size / statistics.median(times)


def run(args, bandwidth: float) -> list[dict]:
    device = torch.device(args.device)
    rng = np.random.default_rng(0)
    rows = []
    for preset_name in args.presets:
        names = args.encoders or encoders.available()
        for encoder in names:
            # the plain path: nn.Conv1d, float32, eager (DP3's math and implementation)
            plain_planner = make_planner(preset_name, encoder, device, args.points, "torch")
            obs = history(plain_planner, rng)
            n = args.paper_chunks if preset_name == "paper" else args.chunks
            plain = chunk_stats(plain_planner, obs, n, device)
            seed0 = torch.Generator().manual_seed
            ref = plain_planner.predict_action_chunk(obs, generator=seed0(0))
            state = {k: v.clone() for k, v in plain_planner.state_dict().items()}
            train_row: dict[str, float] = {}
            train_set = args.paper_train_encoders if preset_name == "paper" else names
            do_train = bool(args.train_steps) and encoder in train_set
            batches = {TRAIN_PRESETS[preset_name]["batch_size"]}
            plain_batches = set(args.plain_batch) if preset_name == "paper" else set()
            for bs in sorted(plain_batches) if do_train else []:
                sps = train_throughput(plain_planner, bs, args.train_steps, device)
                train_row[f"train_sps_torch_b{bs}"] = sps
            del plain_planner
            # the default path: the same weights, convolutions as GEMMs
            planner = make_planner(preset_name, encoder, device, args.points, "gemm")
            planner.load_state_dict(state)
            del state
            gemm = chunk_stats(planner, obs, n, device)
            gemm_out = planner.predict_action_chunk(obs, generator=seed0(0))
            clouds = torch.as_tensor(
                np.stack([o["point_cloud"] for o in obs]), dtype=torch.float32, device=device
            )
            with torch.inference_mode():
                enc = timed(lambda p=planner, x=clouds: p.encoder(x), max(n, 20), device)
            steps = planner.config.num_inference_steps
            row = {
                "preset": preset_name,
                "encoder": encoder,
                "params_total": planner.num_parameters(),
                "params_unet": planner.num_parameters(planner.unet),
                "params_encoder": planner.num_parameters(planner.encoder),
                "chunks": n,
                "fp32_median_ms": 1e3 * statistics.median(plain),
                "fp32_p95_ms": 1e3 * p95(plain),
                "fp32_weight_bytes_per_chunk": steps * weight_bytes(planner.unet),
                "gemm_fp32_median_ms": 1e3 * statistics.median(gemm),
                "gemm_fp32_max_abs_diff": float(np.abs(gemm_out - ref).max()),
                "gemm_fp32_weight_bytes_per_chunk": steps * weight_bytes(planner.unet),
                "encoder_ms": 1e3 * statistics.median(enc),
            }
            row["encoder_share"] = row["encoder_ms"] / row["fp32_median_ms"]
            for path in args.paths:
                planner.set_inference(path, compile=args.compile)
                times = chunk_stats(planner, obs, n, device, seed=0)
                out = planner.predict_action_chunk(obs, generator=seed0(0))
                row[f"{path}_median_ms"] = 1e3 * statistics.median(times)
                row[f"{path}_p95_ms"] = 1e3 * p95(times)
                row[f"{path}_speedup"] = row["fp32_median_ms"] / row[f"{path}_median_ms"]
                row[f"{path}_max_abs_diff"] = float(np.abs(out - ref).max())
                row[f"{path}_weight_bytes_per_chunk"] = steps * weight_bytes(planner.inference_net)
            row["auto_path"] = planner.set_inference("auto")
            planner.set_inference("fp32")
            for key in [k for k in row if k.endswith("_weight_bytes_per_chunk")]:
                path = key.removesuffix("_weight_bytes_per_chunk")
                limit_ms = 1e3 * row[key] / bandwidth
                row[f"{path}_bandwidth_share"] = limit_ms / row[f"{path}_median_ms"]
            for bs in sorted(batches | plain_batches) if do_train else []:
                sps = train_throughput(planner, bs, args.train_steps, device)
                train_row[f"train_sps_gemm_b{bs}"] = sps
            row.update(train_row)
            rows.append(row)
            print(json.dumps(row), flush=True)
    return rows


def table(rows: list[dict], paths: list[str]) -> str:
    head = (
        "| preset | encoder | params (U-Net / encoder) | encoder ms (share) | path | "
        "chunk median / p95 ms | speed-up | max diff | weight MB per chunk | "
        "share of bandwidth limit |"
    )
    lines = [head, "|" + "---|" * 10]
    for r in rows:
        first = (
            f"| {r['preset']} | {r['encoder']} | {r['params_total'] / 1e6:.2f}M "
            f"({r['params_unet'] / 1e6:.2f}M / {r['params_encoder'] / 1e3:.1f}k) | "
            f"{r['encoder_ms']:.2f} ({100 * r['encoder_share']:.1f}%) "
        )
        for path in ["fp32", "gemm_fp32", *paths]:
            name = {"fp32": "plain fp32", "gemm_fp32": "GEMM fp32"}.get(path, path)
            if path == {"fp32": "gemm_fp32"}.get(r["auto_path"], r["auto_path"]):
                name += " (auto)"
            p95_ms = r.get(f"{path}_p95_ms")
            diff = r.get(f"{path}_max_abs_diff")
            mb = r[f"{path}_weight_bytes_per_chunk"]
            share = r.get(f"{path}_bandwidth_share")
            lines.append(
                (first if path == "fp32" else "| | | | ")
                + f"| {name} | {r[f'{path}_median_ms']:.1f}"
                + (f" / {p95_ms:.1f}" if p95_ms else "")
                + f" | {r['fp32_median_ms'] / r[f'{path}_median_ms']:.2f}x | "
                + (f"{diff:.1e}" if diff is not None else "-")
                + f" | {mb / 1e6:.0f} | "
                + (f"{100 * share:.0f}%" if share is not None else "-")
                + " |"
            )
        train = [
            f"b{k.rsplit('b', 1)[1]}: {v:.1f}"
            + (f" ({r[p]:.1f})" if (p := f"train_sps_torch_b{k.rsplit('b', 1)[1]}") in r else "")
            for k, v in r.items()
            if k.startswith("train_sps_gemm")
        ]
        if train:
            lines.append(f"| | | | | training samples/s (GEMM; plain): {', '.join(train)} |||||")
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--presets", nargs="+", default=["cpu", "paper"])
    ap.add_argument("--encoders", nargs="+", default=None, help="default: every registered")
    ap.add_argument("--device", default="cpu")
    ap.add_argument("--points", type=int, default=1024)
    ap.add_argument("--chunks", type=int, default=30, help="chunks timed per path (cpu)")
    ap.add_argument("--paper-chunks", type=int, default=20, help="chunks per path (paper)")
    ap.add_argument(
        "--paths", nargs="*", default=["bf16", "int8"], help="inference paths besides fp32"
    )
    ap.add_argument("--compile", action="store_true", help="torch.compile the U-Net too")
    ap.add_argument("--train-steps", type=int, default=2, help="timed steps (0: skip)")
    ap.add_argument(
        "--plain-batch",
        type=int,
        nargs="*",
        default=[32],
        help="paper preset: also time plain vs GEMM training at these batch sizes (DP3: 32)",
    )
    ap.add_argument("--paper-train-encoders", nargs="*", default=["equivdp3"])
    ap.add_argument("--threads", type=int, default=None)
    ap.add_argument(
        "--json",
        default="docs/results/benchmarks/planner.json",
        help="write the rows and the stamp here ('' for nowhere)",
    )
    ap.add_argument(
        "--clock",
        default="wall",
        choices=sorted(CLOCK),
        help="wall, or cpu (this thread's CPU time: use with --threads 1 on a shared CPU)",
    )
    args = ap.parse_args()
    if args.clock == "cpu" and (args.threads != 1 or args.device != "cpu"):
        ap.error("--clock cpu measures one thread: pass --threads 1 (CPU only)")
    global clock
    clock = CLOCK[args.clock]
    if args.threads:
        torch.set_num_threads(args.threads)
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    # auto decides as on a machine that never measured: a fresh cache for this run
    os.environ["EQUIVDP3_CACHE_DIR"] = tempfile.mkdtemp(prefix="equivdp3-bench-")
    bandwidth = copy_bandwidth(torch.device(args.device))
    print(
        f"# {machine.describe()}\n# torch {torch.__version__}, device {args.device}, "
        f"threads {torch.get_num_threads()}, clock {args.clock}, load average {load:.1f}, "
        f"copy bandwidth {bandwidth / 1e9:.1f} GB/s",
        flush=True,
    )
    rows = run(args, bandwidth)
    print()
    print(table(rows, args.paths))
    print(
        f"\nbudget {BUDGET_MS:.0f} ms per chunk; paper GPU {PAPER_GPU_MS} ms; DP3 on an AMX Xeon "
        f"{DP3_CPU_CHUNK_S[0]}-{DP3_CPU_CHUNK_S[1]} s per paper chunk, "
        f"{DP3_CPU_TRAIN_SPS} samples/s (batch 32)"
    )
    if args.json:
        from equivdp3.io import atomic_write_json
        from equivdp3.stamp import benchmark_record

        threads = torch.get_num_threads()
        record = benchmark_record(rows, device=args.device, threads=threads)
        record["copy_bandwidth_bytes_per_s"] = bandwidth
        atomic_write_json(args.json, record)


if __name__ == "__main__":
    main()
