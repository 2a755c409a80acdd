"""Where the fault suite strikes: fixed seeds in CI, fresh random ones on demand.

    EQUIVDP3_FAULT_SEEDS=random:20 pytest tests/faults tests/eval tests/mimicgen -k kill
    EQUIVDP3_FAULT_SEEDS=1234,98 pytest ...    # replay the points a run printed

Used by the kill tests of training, the sweep (tests/faults), evaluation and generation.
Each seed is in its test's id, so a failing random point can be replayed alone.
``run_file_limited`` plays a full disk for the out-of-space tests of the same stages.
"""

from __future__ import annotations

import os
import resource
import signal
import subprocess
import sys
import textwrap

import numpy as np


def fault_seeds(default: list[int]) -> list[int]:
    """``default`` unless ``EQUIVDP3_FAULT_SEEDS`` asks for random or given seeds."""
    spec = os.environ.get("EQUIVDP3_FAULT_SEEDS", "").strip()
    if not spec:
        return list(default)
    if spec.startswith("random:"):
        n = int(spec.removeprefix("random:"))
        return [int(s) for s in np.random.default_rng().integers(0, 2**31, n)]
    return [int(s) for s in spec.split(",")]


def kill_signal(seed: int) -> signal.Signals:
    """The signal a kill test sends at ``seed``: Ctrl-C (SIGINT) for odd seeds, a hard kill
    (SIGKILL) for even ones, so CI's seed 0 is always the hard kill."""
    return signal.SIGINT if seed % 2 else signal.SIGKILL


def run_file_limited(script: str, limit: int | None = None) -> subprocess.CompletedProcess:
    """Run a Python script in a child whose files may not grow past ``limit`` bytes: a full
    disk played by RLIMIT_FSIZE with SIGXFSZ ignored, so a write fails with EFBIG as it
    would with ENOSPC. ``limit=None``: the script lowers the limit itself (at the point it
    wants the disk to fill)."""

    def limit_files():
        signal.signal(signal.SIGXFSZ, signal.SIG_IGN)
        if limit is not None:
            resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))

    return subprocess.run(
        [sys.executable, "-c", textwrap.dedent(script)],
        env={**os.environ, "OMP_NUM_THREADS": "1"},
        preexec_fn=limit_files,
        capture_output=True,
        text=True,
        timeout=600,
    )
