"""Launchers: ``local`` (process pool), ``ray`` and ``slurm`` (submitit). Ray and submitit
are imported only when their launcher runs, so the local launcher needs neither."""

from __future__ import annotations

from typing import Any

from equivdp3.sweep.exceptions import LauncherError
from equivdp3.sweep.launchers.base import Launcher

LAUNCHERS = ("local", "ray", "slurm")


def make_launcher(name: str, **options: Any) -> Launcher:
    if name == "local":
        from equivdp3.sweep.launchers.local import LocalLauncher

        return LocalLauncher(**options)
    if name == "ray":
        from equivdp3.sweep.launchers.ray_launcher import RayLauncher

        return RayLauncher(**options)
    if name == "slurm":
        from equivdp3.sweep.launchers.slurm import SlurmLauncher

        return SlurmLauncher(**options)
    raise LauncherError(f"unknown launcher {name!r}; available: {', '.join(LAUNCHERS)}")


__all__ = ["LAUNCHERS", "Launcher", "make_launcher"]
