"""Attempts in attempt order, from this process or from K worker processes.

Each worker builds its own env and ``AttemptRunner`` and answers attempt indices with the
attempt and, for a success, its replayed clouds and states. The parent keeps up to
``2 K`` attempts in flight and yields them strictly in attempt order, so what is written is
the same for any worker count: attempt ``a`` depends only on ``(seed, a)``.
"""

from __future__ import annotations

import queue
import traceback
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from equivdp3.mimicgen.annotation import SubtaskSpec
from equivdp3.mimicgen.config import EpisodeConfig
from equivdp3.mimicgen.episode import Attempt, AttemptRunner
from equivdp3.mimicgen.exceptions import MimicGenError
from equivdp3.mimicgen.sources import SourceDemo


@dataclass
class Outcome:
    """An attempt, with the replayed clouds and states when it succeeded."""

    attempt: Attempt
    clouds: np.ndarray | None = None
    states: np.ndarray | None = None


@dataclass(frozen=True)
class RunnerSpec:
    """Everything a process needs to build its own runner (picklable)."""

    task: str
    condition: str
    env_options: dict[str, Any]
    sources: list[SourceDemo]
    specs: tuple[SubtaskSpec, ...]
    episode: EpisodeConfig
    seed: int

    def build(self) -> AttemptRunner:
        from equivdp3.sim import make

        options = {"end_on_success": not self.episode.whole_task, **self.env_options}
        env = make(self.task, self.condition, **options)
        return AttemptRunner(env, self.sources, self.specs, self.episode, seed=self.seed)


def _outcome(runner: AttemptRunner, attempt: int) -> Outcome:
    result = runner.run(attempt)
    if not result.success:
        return Outcome(result)
    clouds, states = runner.record(result)
    return Outcome(result, clouds, states)


def _worker(spec: RunnerSpec, tasks, results, parent_pid: int) -> None:
    """Answer attempts until told to stop, or until the parent is gone (killed parents do
    not stop their children: a worker polls for it, so none is left behind)."""
    import os

    try:
        runner = spec.build()
    except Exception:  # reported to the parent, which raises
        results.put(("error", -1, traceback.format_exc()))
        return
    while os.getppid() == parent_pid:
        try:
            attempt = tasks.get(timeout=1.0)
        except queue.Empty:
            continue
        if attempt is None:
            break
        try:
            results.put(("ok", attempt, _outcome(runner, attempt)))
        except Exception:
            results.put(("error", attempt, traceback.format_exc()))
    # stopped or orphaned: the parent reads no more, and unflushed results must not block
    # this process's exit (a full pipe would keep it alive forever)
    results.cancel_join_thread()


def ordered_outcomes(spec: RunnerSpec, first: int, workers: int = 1) -> Iterator[Outcome]:
    """Outcomes of attempts ``first, first + 1, ...`` in order (close the iterator to stop)."""
    if workers == 1:
        runner = spec.build()
        attempt = first
        while True:
            yield _outcome(runner, attempt)
            attempt += 1
    else:
        yield from _parallel(spec, first, workers)


def _parallel(spec: RunnerSpec, first: int, workers: int) -> Iterator[Outcome]:
    import multiprocessing as mp

    ctx = mp.get_context("spawn")  # no forked MuJoCo / BLAS / thread state
    tasks, results = ctx.Queue(), ctx.Queue()
    import os

    args = (spec, tasks, results, os.getpid())
    procs = [ctx.Process(target=_worker, args=args, daemon=True) for _ in range(workers)]
    for p in procs:
        p.start()
    pending: dict[int, Outcome] = {}
    next_submit, next_yield = first, first
    try:
        while True:
            while next_submit < next_yield + 2 * workers:
                tasks.put(next_submit)
                next_submit += 1
            while next_yield not in pending:
                try:
                    kind, attempt, payload = results.get(timeout=5.0)
                except queue.Empty:
                    dead = [p.pid for p in procs if not p.is_alive()]
                    if dead:
                        raise MimicGenError(
                            f"generation worker processes {dead} died; rerun with --resume "
                            "(finished episodes are kept)"
                        ) from None
                    continue
                if kind == "error":
                    raise MimicGenError(f"attempt {attempt} failed in a worker:\n{payload}")
                pending[attempt] = payload
            yield pending.pop(next_yield)
            next_yield += 1
    finally:
        for _ in procs:
            tasks.put(None)
        for p in procs:
            p.join(timeout=5.0)
            if p.is_alive():
                p.terminate()
                p.join()
