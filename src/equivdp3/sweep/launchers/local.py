"""Local launcher: a process pool on this machine (no Ray, no submitit).

Processes are started with ``spawn`` so each chain gets a fresh interpreter (torch and
MuJoCo threads do not survive ``fork``); ``jobs`` chains run at once. On Linux a worker is
killed when the sweep process dies, so a killed sweep leaves no orphan still writing the
run directories that the next (resuming) sweep works in.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import sys
from concurrent.futures import ProcessPoolExecutor, as_completed
from typing import Any

from equivdp3.sweep.chain import run_chain
from equivdp3.sweep.exceptions import LauncherError
from equivdp3.sweep.jobs import Chain
from equivdp3.sweep.launchers.base import Launcher


def _die_with_parent() -> None:
    """Ask the kernel to SIGTERM this worker when its parent exits (Linux prctl)."""
    if not sys.platform.startswith("linux"):
        return
    import ctypes
    import signal

    pr_set_pdeathsig = 1
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(pr_set_pdeathsig, signal.SIGTERM, 0, 0, 0)


def threads_per_chain(jobs: int) -> int:
    """Torch threads for each of ``jobs`` chains: the cores this process may run on (its CPU
    affinity, as ``taskset`` or a batch allocation sets it) split between them, capped by an
    ``OMP_NUM_THREADS`` the caller set. Why the cap: two sweeps started side by side each
    assume the whole machine, and two threads per chain on cores already taken by the other
    sweep's chains oversubscribe them (measured 2026-12-24 on 2 cores, two sweeps of one
    chain each: a PointNet training at 0.15 steps/s against 4.5 with OMP_NUM_THREADS=1)."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    threads = max(1, (cores or 1) // jobs)
    cap = os.environ.get("OMP_NUM_THREADS", "")
    return min(threads, int(cap)) if cap.isdigit() and int(cap) >= 1 else threads


class LocalLauncher(Launcher):
    name = "local"

    def __init__(self, jobs: int = 1) -> None:
        if not isinstance(jobs, int) or jobs < 1:
            raise LauncherError(f"local launcher: jobs must be a positive int, got {jobs!r}")
        self.jobs = jobs

    def describe(self) -> str:
        return (
            f"local process pool, {self.jobs} chain(s) at once, "
            f"{threads_per_chain(self.jobs)} torch thread(s) each (OMP_NUM_THREADS caps it)"
        )

    def run(
        self, chains: list[Chain], state_dir: str, wait: bool | None = None
    ) -> list[dict[str, Any]]:
        if not chains:
            return []
        outcomes: dict[str, dict[str, Any]] = {}
        ctx = mp.get_context("spawn")
        with ProcessPoolExecutor(
            max_workers=min(self.jobs, len(chains)), mp_context=ctx, initializer=_die_with_parent
        ) as pool:
            threads = threads_per_chain(self.jobs)
            progress = self.jobs == 1  # one chain at a time: its progress bars stay readable
            futures = {pool.submit(run_chain, c, state_dir, threads, progress): c for c in chains}
            for fut in as_completed(futures):
                chain = futures[fut]
                try:
                    outcomes[chain.key] = fut.result()
                except Exception as e:  # the worker process died (killed, out of memory)
                    outcomes[chain.key] = {
                        "chain": chain.key,
                        "ok": False,
                        "jobs": {},
                        "error": f"worker process failed: {e!r}",
                    }
        return [outcomes[c.key] for c in chains]
