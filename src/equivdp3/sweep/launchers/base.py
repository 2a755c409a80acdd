"""What a launcher is: something that runs chains (``run_chain``) somewhere and returns
their outcomes. Launchers differ only in where the chains run; the jobs and their
idempotence are the same everywhere."""

from __future__ import annotations

from abc import ABC, abstractmethod
from typing import Any

from equivdp3.sweep.jobs import Chain


class Launcher(ABC):
    name: str = "base"
    cpus_per_task: float = 1.0  # what each chain reserves (Ray resources, SLURM cpus)
    gpus_per_task: float = 0.0

    @abstractmethod
    def run(
        self, chains: list[Chain], state_dir: str, wait: bool | None = None
    ) -> list[dict[str, Any]]:
        """Run every chain; return one outcome per chain (see ``sweep.chain.run_chain``).
        A launcher that only submits (SLURM without waiting) returns submission records;
        ``wait=True`` makes every launcher return only once the chains have finished."""

    def describe(self) -> str:
        """One line for ``--dry-run``: where and how chains would run."""
        return self.name
