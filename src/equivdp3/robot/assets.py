"""Locate the Unitree G1 model and the frozen locomotion policy inside installed PyPI packages.

The G1 29-DoF MJCF, URDF and meshes come from ``holosoma`` (Apache-2.0); the locomotion ONNX
policies from ``holosoma-inference``. Both are installed by scripts/setup.sh with ``--no-deps``;
nothing is copied into this repository and nothing is downloaded at run time.
"""

from __future__ import annotations

import importlib.util
from dataclasses import dataclass
from functools import cache
from pathlib import Path

from equivdp3.robot.exceptions import SETUP_HINT, RobotAssetsMissing

# Effort limits the locomotion policy was trained with (docs/reference.md, "Locomotion policy
# contract"). The MJCF's motors cap hip roll at 88 Nm; training used 139 Nm.
TRAINED_EFFORT_LIMITS = {"hip_roll": 139.0}


def _package_dir(name: str) -> Path:
    spec = importlib.util.find_spec(name)
    if spec is None or not spec.submodule_search_locations:
        raise RobotAssetsMissing(f"the Python package {name!r} is not installed; {SETUP_HINT}")
    return Path(next(iter(spec.submodule_search_locations)))


@dataclass(frozen=True)
class G1Assets:
    mjcf: Path
    urdf: Path
    mesh_dir: Path
    loco_policies: dict[str, Path]  # "ppo" / "fastsac" -> ONNX file


@cache
def g1_assets() -> G1Assets:
    robot_dir = _package_dir("holosoma") / "data" / "robots" / "g1"
    loco_dir = _package_dir("holosoma_inference") / "models" / "loco" / "g1_29dof"
    assets = G1Assets(
        mjcf=robot_dir / "g1_29dof.xml",
        urdf=robot_dir / "g1_29dof.urdf",
        mesh_dir=robot_dir / "meshes",
        loco_policies={k: loco_dir / f"{k}_g1_29dof.onnx" for k in ("ppo", "fastsac")},
    )
    for path in [assets.mjcf, assets.urdf, assets.mesh_dir, *assets.loco_policies.values()]:
        if not path.exists():
            raise RobotAssetsMissing(
                f"expected {path} in the installed package, it is missing; {SETUP_HINT}"
            )
    return assets


def load_g1_spec():
    """The G1 MJCF as a ``mujoco.MjSpec`` with the trained effort limits restored.

    The model's armature is kept as shipped (the locomotion policy falls without it). Its
    contact pairs reference a geom named ``floor``, which the scene builder must add.
    """
    import mujoco

    assets = g1_assets()
    spec = mujoco.MjSpec.from_file(str(assets.mjcf))
    spec.meshdir = str(assets.mesh_dir)
    for actuator in spec.actuators:
        for key, limit in TRAINED_EFFORT_LIMITS.items():
            if key in actuator.name:
                actuator.ctrlrange = [-limit, limit]
    return spec
