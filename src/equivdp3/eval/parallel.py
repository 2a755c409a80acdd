"""Run a list of episodes in this process or in ``workers`` spawned processes.

Each process builds its own environment and policy once (``EpisodeWorker``) and pulls
episode indices from a shared queue. The parent yields the records strictly in the order
of ``todo`` (results that arrive early wait in a buffer), so the log stays in episode order;
a kill loses only the episodes in flight or buffered, which the resume runs again. A worker
that raises or dies stops the evaluation with its traceback; workers leave when the queue
is drained or their parent is gone.
"""

from __future__ import annotations

import multiprocessing as mp
import os
import queue
import traceback
from collections.abc import Iterator
from dataclasses import replace

from equivdp3.eval.exceptions import EvalWorkerError
from equivdp3.eval.worker import EpisodeWorker, WorkerSpec
from equivdp3.records import EpisodeRecord


def run_episodes(spec: WorkerSpec, todo: list[int], workers: int) -> Iterator[EpisodeRecord]:
    if not todo:
        return
    if workers == 1 or len(todo) == 1:
        worker = EpisodeWorker(spec)
        try:
            for i in todo:
                yield worker.run(i)
        finally:
            worker.close()
        return
    yield from _run_parallel(spec, todo, min(workers, len(todo)))


def _run_parallel(spec: WorkerSpec, todo: list[int], n: int) -> Iterator[EpisodeRecord]:
    ctx = mp.get_context("spawn")
    tasks, results = ctx.Queue(), ctx.Queue()
    for i in todo:
        tasks.put(i)
    for _ in range(n):
        tasks.put(None)
    threads = max(1, (os.cpu_count() or 1) // n)
    spec = replace(spec, threads=threads)
    procs = [
        ctx.Process(target=_worker_main, args=(spec, tasks, results, os.getpid()), daemon=True)
        for _ in range(n)
    ]
    for p in procs:
        p.start()
    buffered: dict[int, EpisodeRecord] = {}
    position = 0
    try:
        received = 0
        while received < len(todo):
            try:
                kind, episode, payload = results.get(timeout=1.0)
            except queue.Empty:
                dead = [p for p in procs if p.exitcode not in (None, 0)]
                if dead:
                    raise EvalWorkerError(
                        f"evaluation worker pid {dead[0].pid} died with exit code "
                        f"{dead[0].exitcode} (killed, or out of memory?); rerun to resume"
                    ) from None
                continue
            if kind == "error":
                raise EvalWorkerError(f"episode {episode} failed in a worker:\n{payload}")
            received += 1
            buffered[episode] = EpisodeRecord.from_json(payload)
            while position < len(todo) and todo[position] in buffered:
                yield buffered.pop(todo[position])
                position += 1
    finally:
        for p in procs:
            if p.is_alive():
                p.terminate()
        for p in procs:
            p.join(timeout=10)


def _worker_main(spec: WorkerSpec, tasks, results, parent_pid: int) -> None:
    """One worker process: build once, then run episodes until the sentinel (None)."""
    try:
        worker = EpisodeWorker(spec)
    except BaseException:
        results.put(("error", -1, traceback.format_exc()))
        return
    try:
        while True:
            episode = tasks.get()
            if os.getppid() != parent_pid:  # the parent was killed: nobody reads results
                results.cancel_join_thread()
                return
            if episode is None:
                return
            try:
                record = worker.run(episode)
            except BaseException:
                results.put(("error", episode, traceback.format_exc()))
                return
            results.put(("ok", episode, record.to_json()))
    finally:
        worker.close()
