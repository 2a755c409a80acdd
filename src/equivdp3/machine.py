"""What the machine at hand can do, read from the machine itself: every speed figure names
it, and fast paths are chosen from it (never from what another machine of the kind had)."""

from __future__ import annotations

import os
import platform
from functools import cache
from pathlib import Path

# CPU flags that decide a fast path: AMX tiles (bf16/int8 matrix units), AVX512-BF16 /
# AVX512-FP16 (bf16 / fp16 dot products), AVX512-VNNI (int8), the AVX-512 base
FLAGS_OF_INTEREST = (
    "avx2",
    "avx512f",
    "avx512_vnni",
    "avx512_bf16",
    "avx512_fp16",
    "amx_tile",
    "amx_bf16",
    "amx_int8",
)


@cache
def cpu_info() -> dict:
    """CPU model, the flags of ``FLAGS_OF_INTEREST`` it has, and the usable CPU count."""
    model, flags = platform.processor() or platform.machine(), set()
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.exists():
        for line in cpuinfo.read_text().splitlines():
            key, _, value = line.partition(":")
            key = key.strip()
            if key == "model name":
                model = value.strip()
            elif key == "flags":
                flags = set(value.split())
                break
    usable = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return {
        "model": model,
        "flags": [f for f in FLAGS_OF_INTEREST if f in flags],
        "cpus": usable,
    }


def has_cpu_flag(flag: str) -> bool:
    return flag in cpu_info()["flags"]


def has_bf16_units() -> bool:
    """Whether this CPU multiplies bf16 itself (AMX tiles or AVX512-BF16 dot products);
    elsewhere torch emulates bf16 and it is slower than float32."""
    return has_cpu_flag("amx_bf16") or has_cpu_flag("avx512_bf16")


def describe() -> str:
    """One line for a benchmark's header: model, usable CPUs, the flags of interest."""
    info = cpu_info()
    flags = " ".join(info["flags"]) or "none of " + " ".join(FLAGS_OF_INTEREST)
    return f"{info['model']}, {info['cpus']} CPUs, flags: {flags}"


def cache_dir() -> Path:
    """Where per-machine measurements are kept: ``$EQUIVDP3_CACHE_DIR``, else
    ``$XDG_CACHE_HOME/equivdp3``, else ``~/.cache/equivdp3``."""
    if os.environ.get("EQUIVDP3_CACHE_DIR"):
        return Path(os.environ["EQUIVDP3_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "equivdp3"
