"""SLURM launcher: one submitit job array, one array task per chain.

submitit is an optional extra (``pip install equivdp3[cluster]``) imported only here.
``cluster`` is submitit's: ``slurm`` submits with sbatch (and by default returns once the
array is queued: follow it with ``equivdp3 sweep --status``), ``local`` runs the array as
local subprocesses and ``debug`` in this process (both wait), which is how the array is
tested without a cluster. submitit keeps its logs and pickles under ``<out>/sweep/slurm``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from equivdp3.sweep.chain import run_chain
from equivdp3.sweep.exceptions import LauncherError
from equivdp3.sweep.jobs import Chain
from equivdp3.sweep.launchers.base import Launcher

CLUSTERS = ("slurm", "local", "debug")


def _import_submitit():
    try:
        import submitit
    except ImportError:
        raise LauncherError(
            "the slurm launcher needs submitit; install it with `pip install 'equivdp3[cluster]'`"
            " or use --launcher local"
        ) from None
    return submitit


class SlurmLauncher(Launcher):
    name = "slurm"

    def __init__(
        self,
        folder: str | Path,
        partition: str | None = None,
        time_min: int = 24 * 60,
        gpus_per_node: int = 0,
        cpus_per_task: int = 2,
        mem_gb: float | None = None,
        array_parallelism: int = 64,
        cluster: str = "slurm",
        wait: bool | None = None,
        job_name: str = "equivdp3-sweep",
    ) -> None:
        if cluster not in CLUSTERS:
            raise LauncherError(
                f"slurm launcher: cluster must be one of {CLUSTERS}, got {cluster!r}"
            )
        for name, v in (("time_min", time_min), ("cpus_per_task", cpus_per_task)):
            if not isinstance(v, int) or v < 1:
                raise LauncherError(f"slurm launcher: {name} must be a positive int, got {v!r}")
        if not isinstance(gpus_per_node, int) or gpus_per_node < 0:
            raise LauncherError(
                f"slurm launcher: gpus_per_node must be >= 0, got {gpus_per_node!r}"
            )
        if not isinstance(array_parallelism, int) or array_parallelism < 1:
            raise LauncherError(
                f"slurm launcher: array_parallelism must be >= 1, got {array_parallelism!r}"
            )
        self.folder = Path(folder)
        self.partition = partition
        self.time_min = time_min
        self.gpus_per_node = gpus_per_node
        self.cpus_per_task = cpus_per_task
        self.mem_gb = mem_gb
        self.array_parallelism = array_parallelism
        self.cluster = cluster
        self.wait = (cluster != "slurm") if wait is None else wait
        self.job_name = job_name

    @property
    def gpus_per_task(self) -> int:
        return self.gpus_per_node

    def parameters(self) -> dict[str, Any]:
        """submitit's AutoExecutor parameters for the array."""
        p: dict[str, Any] = {
            "name": self.job_name,
            "timeout_min": self.time_min,
            "gpus_per_node": self.gpus_per_node,
            "cpus_per_task": self.cpus_per_task,
            "slurm_array_parallelism": self.array_parallelism,
        }
        if self.partition:
            p["slurm_partition"] = self.partition
        if self.mem_gb is not None:
            p["mem_gb"] = self.mem_gb
        return p

    def executor(self):
        submitit = _import_submitit()
        ex = submitit.AutoExecutor(folder=self.folder / "%j", cluster=self.cluster)
        ex.update_parameters(**self.parameters())
        return ex

    def sbatch_preview(self, n_tasks: int) -> str:
        """The sbatch header submitit would write for an array of ``n_tasks`` (for --dry-run)."""
        _import_submitit()
        from submitit.slurm.slurm import _make_sbatch_string

        return _make_sbatch_string(
            command="python -m submitit.core._submit <folder>",
            folder=self.folder / "%j",
            job_name=self.job_name,
            partition=self.partition,
            time=self.time_min,
            gpus_per_node=self.gpus_per_node or None,
            cpus_per_task=self.cpus_per_task,
            mem=f"{self.mem_gb}GB" if self.mem_gb is not None else None,
            map_count=n_tasks,
            array_parallelism=self.array_parallelism,
        )

    def describe(self) -> str:
        return (
            f"submitit {self.cluster} job array (partition={self.partition}, "
            f"time={self.time_min} min, gpus/node={self.gpus_per_node}, "
            f"cpus/task={self.cpus_per_task}, parallelism={self.array_parallelism})"
        )

    def run(
        self, chains: list[Chain], state_dir: str, wait: bool | None = None
    ) -> list[dict[str, Any]]:
        if not chains:
            return []
        ex = self.executor()
        n = len(chains)
        threads = None if self.cluster == "debug" else self.cpus_per_task  # debug: this process
        jobs = ex.map_array(run_chain, chains, [state_dir] * n, [threads] * n)
        if not (self.wait if wait is None else wait):
            return [
                {"chain": c.key, "ok": None, "jobs": {}, "error": None, "slurm_job": j.job_id}
                for c, j in zip(chains, jobs, strict=True)
            ]
        outcomes = []
        for c, j in zip(chains, jobs, strict=True):
            try:
                outcomes.append(j.result())
            except Exception as e:  # the array task died
                outcomes.append({"chain": c.key, "ok": False, "jobs": {}, "error": f"{e!r}"})
        return outcomes
