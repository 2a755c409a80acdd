"""Races: a second writer of one output (sweep, evaluation, dataset, training: see
test_training.py) is refused with a named error while the first is alive, and the lock dies
with its holder."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import pytest
import yaml

from equivdp3.data import DatasetWriter
from equivdp3.data.exceptions import DatasetLocked
from equivdp3.data.schema import root_attrs
from equivdp3.eval.exceptions import EvalLocked
from equivdp3.eval.log import output_lock
from equivdp3.io import exclusive_lock
from equivdp3.sweep.exceptions import SweepLocked
from equivdp3.sweep.grid import load_grid
from equivdp3.sweep.launchers import make_launcher
from equivdp3.sweep.run import run_sweep, state_dir_of

ATTRS = root_attrs("pick_place", "id", "test", [])


@pytest.mark.fault("sweep", "race", "named error")
def test_a_second_sweep_on_one_folder_is_refused(tmp_path):
    grid = tmp_path / "g.yaml"
    grid.write_text(
        yaml.safe_dump(
            {
                "tasks": {"pick_place": {"dataset": str(tmp_path / "absent.zarr")}},
                "encoders": [],
                "budgets": [2],
                "seeds": [0],
                "conditions": ["id"],
                "episodes": 1,
            }
        )
    )
    out = tmp_path / "out"
    with exclusive_lock(state_dir_of(out.resolve()) / ".lock", RuntimeError):
        with pytest.raises(SweepLocked, match="another sweep"):
            run_sweep(load_grid(grid), make_launcher("local"), out)


@pytest.mark.fault("evaluation", "race", "named error")
def test_a_second_evaluation_into_one_log_is_refused(tmp_path):
    with output_lock(tmp_path):
        with pytest.raises(EvalLocked, match="another process"):
            with output_lock(tmp_path):
                pass


@pytest.mark.fault("dataset", "race", "named error")
def test_a_second_writer_of_one_store_is_refused_until_the_first_dies(tmp_path):
    store = tmp_path / "d.zarr"
    holder = textwrap.dedent(
        f"""
        import sys, time
        from equivdp3.data import DatasetWriter
        w = DatasetWriter({str(store)!r}, attrs={ATTRS!r})
        print("held", flush=True)
        time.sleep(60)
        """
    )
    child = subprocess.Popen([sys.executable, "-c", holder], stdout=subprocess.PIPE, text=True)
    try:
        assert child.stdout.readline().strip() == "held"
        with pytest.raises(DatasetLocked, match="another process"):
            DatasetWriter(store, attrs=ATTRS)
    finally:
        child.kill()
        child.wait()
    DatasetWriter(store, attrs=ATTRS).close()  # the kernel dropped the dead holder's lock
