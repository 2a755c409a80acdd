"""The local sweep launcher's workers die with the sweep: a SIGKILLed sweep leaves no orphan
still writing its run folders, and the next sweep resumes with no episode lost or repeated."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

from equivdp3.io import read_jsonl
from points import fault_seeds

pytest.importorskip("mujoco")

EPISODES = 24


def _children(pid: int) -> list[int]:
    """Processes whose parent is ``pid`` (Linux /proc)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except OSError:
        return False
    return state != "Z"


def _wait_for(predicate, timeout: float, what: str) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(0.1)


def _logged(log: Path) -> list[dict]:
    return read_jsonl(log) if log.exists() else []


@pytest.mark.fault("sweep", "kill", "resumed")
@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="parent-death signal is Linux")
@pytest.mark.parametrize("seed", fault_seeds([0]))
def test_a_killed_sweep_leaves_no_worker_and_resumes_exactly(tmp_path, seed):
    kill_after = int(np.random.default_rng(seed).integers(1, EPISODES // 2))  # episodes logged
    grid = tmp_path / "grid.yaml"
    grid.write_text(
        yaml.safe_dump(
            {
                "name": "parent-death",
                "tasks": {"pick_place": {"dataset": str(tmp_path / "absent.zarr")}},
                "encoders": [],  # the expert's cell only: no dataset, no training
                "budgets": [2],
                "seeds": [0],
                "conditions": ["id"],
                "episodes": EPISODES,
                "eval_seed": 0,
                "eval_max_steps": 60,
                "experts": True,
            }
        )
    )
    out = tmp_path / "out"
    log = out / "runs" / "pick_place" / "expert" / "eval" / "id" / "episodes.jsonl"
    cmd = [sys.executable, "-c", "from equivdp3.cli import run; run()"]
    cmd += ["sweep", "--grid", str(grid), "--out", str(out)]
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    sweep = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    try:
        _wait_for(lambda: len(_logged(log)) >= kill_after, 120, "the worker's first episodes")
        workers = [p for p in _children(sweep.pid) if _alive(p)]
        assert workers, "the sweep runs its chain in a worker process"
        sweep.send_signal(signal.SIGKILL)
        sweep.wait(timeout=10)
        _wait_for(lambda: not any(_alive(p) for p in workers), 15, "the workers to die")
    finally:
        if sweep.poll() is None:
            sweep.kill()
    written = len(_logged(log))
    assert written < EPISODES, "the sweep was killed before its evaluation ended"
    time.sleep(1.0)
    assert len(_logged(log)) == written, "nothing writes the run folder after the kill"

    done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr[-2000:]
    episodes = [r["episode"] for r in _logged(log)]
    assert sorted(episodes) == list(range(EPISODES)), "no episode lost or repeated"
