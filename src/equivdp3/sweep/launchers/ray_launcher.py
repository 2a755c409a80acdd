"""Ray launcher: each chain is one ``ray.remote`` task reserving ``num_cpus`` / ``num_gpus``.

Ray is an optional extra (``pip install equivdp3[cluster]``) imported only here. With
``address`` the sweep joins a running cluster (``ray.init(address=...)``, e.g. "auto");
without it a local Ray instance is started for the sweep and shut down afterwards.
"""

from __future__ import annotations

from typing import Any

from equivdp3.sweep.chain import run_chain
from equivdp3.sweep.exceptions import LauncherError
from equivdp3.sweep.jobs import Chain
from equivdp3.sweep.launchers.base import Launcher


def _import_ray():
    try:
        import ray
    except ImportError:
        raise LauncherError(
            "the ray launcher needs Ray; install it with `pip install 'equivdp3[cluster]'` "
            "or use --launcher local"
        ) from None
    return ray


class RayLauncher(Launcher):
    name = "ray"

    def __init__(
        self,
        address: str | None = None,
        num_cpus: int | None = None,
        cpus_per_task: float = 1.0,
        gpus_per_task: float = 0.0,
        init_kwargs: dict[str, Any] | None = None,
    ) -> None:
        if cpus_per_task <= 0 or gpus_per_task < 0:
            raise LauncherError(
                f"ray launcher: need cpus_per_task > 0 and gpus_per_task >= 0, got "
                f"{cpus_per_task} and {gpus_per_task}"
            )
        self.address = address
        self.cpus_per_task = cpus_per_task
        self.gpus_per_task = gpus_per_task
        self.num_cpus = num_cpus  # only for a local instance: its CPU count
        self.init_kwargs = dict(init_kwargs or {})

    def describe(self) -> str:
        where = f"cluster at {self.address}" if self.address else "a local Ray instance"
        return f"ray tasks on {where}"

    def run(
        self, chains: list[Chain], state_dir: str, wait: bool | None = None
    ) -> list[dict[str, Any]]:
        if not chains:
            return []
        ray = _import_ray()
        started = False
        if not ray.is_initialized():
            kwargs = {"include_dashboard": False, **self.init_kwargs}
            if self.address:
                kwargs["address"] = self.address
            elif self.num_cpus is not None:
                kwargs["num_cpus"] = self.num_cpus
            ray.init(**kwargs)
            started = True
        try:
            remote = ray.remote(run_chain)
            refs = [
                remote.options(num_cpus=c.num_cpus, num_gpus=c.num_gpus, max_retries=0).remote(
                    c, state_dir, max(1, int(c.num_cpus))
                )
                for c in chains
            ]
            outcomes = []
            for chain, ref in zip(chains, refs, strict=True):
                try:
                    outcomes.append(ray.get(ref))
                except Exception as e:  # the task's worker died
                    outcomes.append(
                        {"chain": chain.key, "ok": False, "jobs": {}, "error": f"ray task: {e!r}"}
                    )
            return outcomes
        finally:
            if started:
                ray.shutdown()
