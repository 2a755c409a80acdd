"""Run one chain of jobs on a worker: the function every launcher ships.

Finished jobs are skipped (idempotent); a job that raises is marked failed with its
traceback and the rest of the chain is skipped (its evaluations need the training).
The return value is a small JSON-able outcome so it crosses process and cluster borders.
"""

from __future__ import annotations

import os
import sys
import time
import traceback
from pathlib import Path
from typing import Any

from equivdp3.sweep.jobs import Chain
from equivdp3.sweep.markers import write_marker


def limit_threads(threads: int | None) -> None:
    """Give this worker ``threads`` intra-op threads (torch, OpenMP, MKL), so chains that
    share a machine do not oversubscribe its cores."""
    if threads is None:
        return
    threads = max(1, int(threads))
    for var in ("OMP_NUM_THREADS", "MKL_NUM_THREADS"):
        os.environ[var] = str(threads)
    if "torch" in sys.modules:
        sys.modules["torch"].set_num_threads(threads)


def run_chain(
    chain: Chain, state_dir: str, threads: int | None = None, progress: bool = False
) -> dict[str, Any]:
    """``progress`` shows the jobs' own progress bars (for a launcher whose workers share the
    terminal one at a time); a start and an end line per job are printed regardless."""
    limit_threads(threads)
    state = Path(state_dir)
    jobs: dict[str, str] = {}
    for i, job in enumerate(chain.jobs):
        try:
            if job.is_done():
                jobs[job.key] = "skipped"
                continue
            write_marker(state, job.key, "running")
            print(f"[sweep] {job.key}: started", flush=True)
            started = time.perf_counter()
            job.run(progress=progress)
        except BaseException as e:  # recorded, then re-raised if it is a signal or exit
            write_marker(state, job.key, "failed", error=repr(e), traceback=traceback.format_exc())
            print(f"[sweep] {job.key}: FAILED ({e!r})", flush=True)
            jobs[job.key] = "failed"
            for later in chain.jobs[i + 1 :]:
                jobs[later.key] = "blocked"
            if isinstance(e, KeyboardInterrupt | SystemExit):
                raise
            return {"chain": chain.key, "ok": False, "jobs": jobs, "error": repr(e)}
        write_marker(state, job.key, "done")
        print(f"[sweep] {job.key}: done in {time.perf_counter() - started:.0f} s", flush=True)
        jobs[job.key] = "ran"
    return {"chain": chain.key, "ok": True, "jobs": jobs, "error": None}
