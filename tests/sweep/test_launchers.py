"""Launchers run real evaluation chains; re-running skips finished jobs; status counts.
(Ray runs the tiny training sweep in test_tiny_sweep.py.)"""

from __future__ import annotations

import json

import pytest

from equivdp3.sweep.grid import load_grid
from equivdp3.sweep.launchers import make_launcher
from equivdp3.sweep.launchers.local import LocalLauncher, threads_per_chain
from equivdp3.sweep.plan import plan
from equivdp3.sweep.run import run_sweep, state_dir_of
from equivdp3.sweep.status import sweep_status


def _check_done(out, result):
    assert all(o["ok"] for o in result.outcomes), result.outcomes
    assert result.status.finished
    for cond in ("id", "camera"):
        info = json.loads(
            (out / "runs/pick_place/expert/eval" / cond / "eval_info.json").read_text()
        )
        assert info["policy_id"] == "expert:pick_place" and info["aggregated"]["n_episodes"] == 1
        assert info["per_episode"][0]["length"] <= 8


def test_local_launcher_is_idempotent(tmp_path, tiny_grid):
    grid = load_grid(tiny_grid(tmp_path / "g.yaml", tmp_path / "absent.zarr"))
    out = tmp_path / "sweep"
    result = run_sweep(grid, make_launcher("local", jobs=1), out)
    _check_done(out, result)
    assert set(result.outcomes[0]["jobs"].values()) == {"ran"}
    again = run_sweep(grid, make_launcher("local", jobs=1), out)
    assert again.outcomes == []  # nothing left to launch
    # a chain handed over anyway skips its finished jobs
    from equivdp3.sweep.chain import run_chain

    chain = plan(grid, out, tmp_path)[0]
    assert set(run_chain(chain, str(state_dir_of(out)))["jobs"].values()) == {"skipped"}


def test_local_threads_split_the_allowed_cores_and_honour_omp_num_threads(monkeypatch):
    """Each chain gets its share of the cores this process may use; an OMP_NUM_THREADS the
    caller set caps it (two sweeps side by side, each told one thread)."""
    monkeypatch.setattr("os.sched_getaffinity", lambda pid: {0, 1, 2, 3}, raising=False)
    monkeypatch.delenv("OMP_NUM_THREADS", raising=False)
    assert [threads_per_chain(j) for j in (1, 2, 3, 8)] == [4, 2, 1, 1]
    assert "2 chain(s) at once, 2 torch thread(s) each" in LocalLauncher(2).describe()
    monkeypatch.setenv("OMP_NUM_THREADS", "1")
    assert threads_per_chain(1) == 1
    assert "1 torch thread(s) each" in LocalLauncher(1).describe()
    monkeypatch.setenv("OMP_NUM_THREADS", "8")
    assert threads_per_chain(2) == 2
    monkeypatch.setenv("OMP_NUM_THREADS", "auto")  # not a count: ignored
    assert threads_per_chain(1) == 4


def test_slurm_array_built_and_run_with_submitit(tmp_path, tiny_grid):
    pytest.importorskip("submitit")
    grid = load_grid(tiny_grid(tmp_path / "g.yaml", tmp_path / "absent.zarr"))
    out = tmp_path / "sweep"
    launcher = make_launcher(
        "slurm",
        folder=tmp_path / "slurm",
        partition="gpu",
        time_min=90,
        gpus_per_node=1,
        cpus_per_task=4,
        array_parallelism=3,
        cluster="debug",
    )
    header = launcher.sbatch_preview(5)
    for line in (
        "#SBATCH --array=0-4%3",
        "#SBATCH --partition=gpu",
        "#SBATCH --time=90",
        "#SBATCH --gpus-per-node=1",
        "#SBATCH --cpus-per-task=4",
    ):
        assert line in header
    _check_done(out, run_sweep(grid, launcher, out))


def test_status_reports_failed_and_stale(tmp_path, tiny_grid):
    from equivdp3.sweep.markers import write_marker

    grid = load_grid(tiny_grid(tmp_path / "g.yaml", tmp_path / "absent.zarr"))
    out = tmp_path / "sweep"
    chains = plan(grid, out, tmp_path)
    keys = [j.key for c in chains for j in c.jobs]
    state = state_dir_of(out)
    write_marker(state, keys[0], "failed", error="RuntimeError('boom')")
    write_marker(state, keys[1], "running", pid=2**22 + 12345)  # no such process here
    st = sweep_status(chains, state)
    assert st.states == {keys[0]: "failed", keys[1]: "stale"}
    assert st.counts("eval")["failed"] == 1 and "boom" in st.format()


def test_failed_job_is_recorded_and_blocks_its_chain(tmp_path, tiny_grid, expert_dataset):
    from equivdp3.sweep.chain import run_chain

    # a grid that files the pick_place dataset under loco_manip: its training must refuse
    grid = load_grid(
        tiny_grid(
            tmp_path / "g.yaml",
            expert_dataset,
            tasks={"loco_manip": {"dataset": str(expert_dataset)}},
            encoders=["blind"],
            experts=False,
        )
    )
    out = tmp_path / "sweep"
    chain = plan(grid, out, tmp_path)[0]
    outcome = run_chain(chain, str(state_dir_of(out)))
    assert not outcome["ok"] and "holds task 'pick_place'" in outcome["error"]
    assert list(outcome["jobs"].values()) == ["failed", "blocked", "blocked"]
    st = sweep_status([chain], state_dir_of(out))
    assert st.counts("train")["failed"] == 1 and st.counts("eval")["pending"] == 2
    assert "holds task 'pick_place'" in st.format()
