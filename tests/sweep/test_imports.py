"""The local launcher needs neither Ray nor submitit (they are optional extras)."""

from __future__ import annotations

import subprocess
import sys


def test_local_launcher_and_sweep_plan_import_neither_ray_nor_submitit():
    code = (
        "import sys\n"
        "from equivdp3.sweep.launchers import make_launcher\n"
        "from equivdp3.sweep.run import run_sweep\n"
        "from equivdp3.sweep.grid import load_grid\n"
        "make_launcher('local', jobs=2)\n"
        "bad = [m for m in ('ray', 'submitit', 'torch', 'mujoco') if m in sys.modules]\n"
        "assert not bad, bad\n"
    )
    subprocess.run([sys.executable, "-c", code], check=True)
