"""Data parallelism over processes on one machine (``TrainConfig.processes``).

Why: a cpu-preset training step is hundreds of small operations (the U-Net, the AdamW
update) that a second thread hardly speeds up, while a second process running the same
step on the other half of the batch does (docs/learning.md, "Training speed"). Each process
holds the whole model, builds the whole batch and draws the whole batch's noise from the
shared loss generator, then runs its rows through the network (``compute_loss(rows=...)``,
its share of the batch's loss); the shares' gradients are summed, and every process takes
the same AdamW step on the same sum. So the processes stay identical, the update is the
one-process update up to the order of a float sum, and the loss generator's state (the one
a checkpoint keeps) is the same in every process.

The sum goes through shared memory: each process writes its gradients into its row of a
buffer the team shares, waits at a gloo barrier (which also reports a lost process), and
adds the rows up in the same order as every other process, so all hold the same bits.
Gloo's own all-reduce of the cpu preset's 5.6M gradients cost 23-29 ms a step over loopback
on a 2-core EPYC; the shared sum trains 1.11x (EquivDP3) to 1.30x (blind control) faster
there (docs/learning.md, "Training speed"). Two buffers alternate, so a process may write
the next step's gradients while another still reads this step's.

Process 0 is the caller: it logs, validates, keeps the EMA and writes every file. The
others (``spawn``-started, ``start``) only follow the same steps; they are stopped when
process 0 leaves, and a follower whose parent dies exits by itself.
"""

from __future__ import annotations

import contextlib
import datetime
import os
import shutil
import tempfile
import threading
import time
from collections.abc import Callable, Iterable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import torch

from equivdp3.train.exceptions import ReplicaFailed, TrainConfigError

# a follower waits this long for the others at a collective (validation and checkpoints
# of process 0 happen between two of them)
TIMEOUT = datetime.timedelta(hours=2)


@dataclass
class Team:
    """This process's place among the ``world`` processes training one run."""

    rank: int = 0
    world: int = 1
    group: Any = None  # the gloo process group (None when alone)
    # (2, world, gradients + 1) in shared memory: each process's gradients and loss, in the
    # buffer of the step's parity (None when alone)
    shared: torch.Tensor | None = None
    steps: int = 0  # gradient sums so far (the parity picks the buffer)

    def rows(self, batch_size: int) -> slice | None:
        """This process's contiguous share of a batch (None: all of it, alone)."""
        if self.world == 1:
            return None
        return slice(
            self.rank * batch_size // self.world, (self.rank + 1) * batch_size // self.world
        )

    @contextlib.contextmanager
    def step_rng(self, seed: int, step: int) -> Iterator[None]:
        """The global torch RNG inside a parallel step (pointnet_aug draws its rotations from
        it) comes from (seed, step, rank): different in every process, and a function of
        the step, so a resumed run draws what an uninterrupted one does. Alone: untouched."""
        if self.world == 1:
            yield
            return
        with torch.random.fork_rng(devices=[]):
            state = np.random.SeedSequence([seed, step, self.rank]).generate_state(2, np.uint32)
            torch.manual_seed(int(state[0]) << 31 | int(state[1]) >> 1)
            yield

    def sum_gradients(self, parameters: Iterable[torch.nn.Parameter], loss: torch.Tensor) -> float:
        """Replace every gradient by its sum over the processes (a parameter without one,
        e.g. in a process whose share of a short last batch is empty, adds zeros); returns
        the summed loss, the whole batch's. Through the shared buffers (module doc)."""
        if self.world == 1:
            return float(loss.detach())
        params = list(parameters)
        rows = self.shared[self.steps % 2]
        self.steps += 1
        mine = rows[self.rank]
        sizes = [p.numel() for p in params]
        if sum(sizes) != len(mine) - 1:
            raise ValueError(f"the team sums {len(mine) - 1} gradient entries, not {sum(sizes)}")
        for p, part in zip(params, mine[:-1].split(sizes), strict=True):
            if p.grad is None:
                part.zero_()
            else:
                part.copy_(p.grad.reshape(-1))
        mine[-1] = loss.detach()
        self._all_reduce(torch.zeros(1))  # the barrier: every row is written
        total = rows.sum(dim=0)
        for p, part in zip(params, total[:-1].split(sizes), strict=True):
            p.grad = part.view_as(p)
        return float(total[-1])

    def check_same_model(self, model: torch.nn.Module) -> None:
        """Every process starts from the same weights, normalisers and gradient set (each
        builds and resumes its model itself); raises where one differs."""
        if self.world == 1:
            return
        tensors = list(model.state_dict().values())
        sums = torch.stack([t.detach().double().sum() for t in tensors] + [torch.tensor(0.0)])
        sums[-1] = len(tensors)
        low, high = sums.clone(), sums.clone()
        self._all_reduce(low, torch.distributed.ReduceOp.MIN)
        self._all_reduce(high, torch.distributed.ReduceOp.MAX)
        if not torch.equal(low, high):
            raise ReplicaFailed(
                "the training processes built different models (weights or normalisers "
                "differ); the dataset or the code changed under a process"
            )

    def _all_reduce(self, tensor: torch.Tensor, op=None) -> None:
        opts = torch.distributed.AllreduceOptions()
        opts.reduceOp = torch.distributed.ReduceOp.SUM if op is None else op
        try:
            self.group.allreduce([tensor], opts).wait()
        except RuntimeError as err:
            raise ReplicaFailed(
                f"process {self.rank} of {self.world} lost the others mid-step ({err}); their "
                "errors are printed above. Resume the run from its last checkpoint."
            ) from None


def _group(store, rank: int, world: int):
    return torch.distributed.ProcessGroupGloo(store, rank, world, TIMEOUT)


def _await_followers(store, processes) -> None:
    """Wait until every follower has started (its key in the store): the gloo rendezvous
    itself would wait out TIMEOUT for one that died first (an import error, say)."""
    for rank, process in enumerate(processes, start=1):
        while True:
            try:
                store.wait([f"started/{rank}"], datetime.timedelta(seconds=1))
                break
            except RuntimeError:  # the store's wait timed out
                if not process.is_alive():
                    raise ReplicaFailed(
                        f"training process {rank} exited (code {process.exitcode}) before it "
                        "joined; its error is printed above"
                    ) from None


@contextlib.contextmanager
def start(world: int, gradients: int, follower: Callable[..., None], *args: Any) -> Iterator[Team]:
    """Start ``world - 1`` processes running ``follower(team, *args)`` (a module-level
    function: they are spawned) and yield process 0's team, whose gradient sums take
    ``gradients`` entries (the model's parameter count); stop them on leaving."""
    if world == 1:
        yield Team()
        return
    import torch.multiprocessing as mp

    shared = _shared_buffers(world, gradients)
    scratch = Path(tempfile.mkdtemp(prefix="equivdp3-team-"))
    path = str(scratch / "store")
    ctx = mp.get_context("spawn")
    processes = [
        ctx.Process(
            target=_follow,
            args=(path, rank, world, shared, os.getpid(), follower, args),
            daemon=True,
        )
        for rank in range(1, world)
    ]
    try:
        store = torch.distributed.FileStore(path, world)
        for p in processes:
            p.start()
        _await_followers(store, processes)
        yield Team(0, world, _group(store, 0, world), shared)
    finally:
        started = [p for p in processes if p.pid is not None]
        for p in started:
            p.terminate()
        for p in started:
            p.join()
        shutil.rmtree(scratch, ignore_errors=True)


def _shared_buffers(world: int, gradients: int) -> torch.Tensor:
    """The team's two gradient buffers in shared memory (torch's, a file under /dev/shm on
    Linux), refused where that file system cannot hold them: a write past its end would kill
    the process with SIGBUS, not raise."""
    size = 2 * world * (gradients + 1) * 4
    shm = Path("/dev/shm")
    if shm.is_dir() and (free := shutil.disk_usage(shm).free) < size:
        raise TrainConfigError(
            f"processes={world} sums the gradients through {size / 1e6:.0f} MB of shared "
            f"memory and /dev/shm has {free / 1e6:.0f} MB free: train with processes=1, or "
            "give the machine more shared memory (e.g. docker run --shm-size)"
        )
    return torch.zeros(2, world, gradients + 1).share_memory_()


def _follow(path: str, rank: int, world: int, shared, parent: int, follower, args) -> None:
    threading.Thread(target=_exit_with_parent, args=(parent,), daemon=True).start()
    store = torch.distributed.FileStore(path, world)
    store.set(f"started/{rank}", "1")
    follower(Team(rank, world, _group(store, rank, world), shared), *args)


def _exit_with_parent(parent: int) -> None:
    """A follower blocked in a collective would outlive a killed process 0; leave with it."""
    while os.getppid() == parent:
        time.sleep(1.0)
    os._exit(1)
