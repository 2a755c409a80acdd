"""Run one chain of jobs on a worker: the function every launcher ships.

Finished jobs are skipped (idempotent); a job that raises is marked failed with its
traceback and the rest of the chain is skipped (its evaluations need the training).
The return value is a small JSON-able outcome so it crosses process and cluster borders.
"""

from __future__ import annotations

import os
import sys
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


def run_chain(chain: Chain, state_dir: str, threads: int | None = None) -> dict[str, Any]:
    limit_threads(threads)
    state = Path(state_dir)
    jobs: dict[str, str] = {}
    for i, job in enumerate(chain.jobs):
        try:
            if job.is_done():
                jobs[job.key] = "skipped"
                continue
            write_marker(state, job.key, "running")
            job.run()
        except BaseException as e:  # recorded, then re-raised if it is a signal or exit
            write_marker(state, job.key, "failed", error=repr(e), traceback=traceback.format_exc())
            jobs[job.key] = "failed"
            for later in chain.jobs[i + 1 :]:
                jobs[later.key] = "blocked"
            if isinstance(e, KeyboardInterrupt | SystemExit):
                raise
            return {"chain": chain.key, "ok": False, "jobs": jobs, "error": repr(e)}
        write_marker(state, job.key, "done")
        jobs[job.key] = "ran"
    return {"chain": chain.key, "ok": True, "jobs": jobs, "error": None}
