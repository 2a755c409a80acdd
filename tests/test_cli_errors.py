"""Bad input at the command line: each named error prints as one line with exit status 2,
no traceback; EQUIVDP3_TRACEBACK=1 brings the traceback back."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

BAD = {
    "a policy that is not there": (["eval", "--policy", "{tmp}/none"], "PolicyNotFound"),
    "an unknown task": (["eval", "--policy", "expert", "--task", "nope"], "EvalConfigError"),
    "an unknown condition": (
        ["eval", "--policy", "expert", "--task", "pick_place", "--condition", "x"],
        "EvalConfigError",
    ),
    "a dataset that is not there": (
        ["train", "--dataset", "{tmp}/none.zarr", "--encoder", "equivdp3", "--out", "{tmp}/r"],
        "DatasetError",
    ),
    "an unknown encoder": (
        ["train", "--dataset", "{tmp}/none.zarr", "--encoder", "pointnet++", "--out", "{tmp}/r"],
        "Error",
    ),
    "a runs folder that is not there": (
        ["report", "--runs", "{tmp}/none", "--out", "{tmp}/rep"],
        "RunsNotFound",
    ),
    "a run that is not trained": (["sensitivity", "--run", "{tmp}"], "TrainConfigError"),
    "an unknown grid": (["sweep", "--grid", "nope", "--out", "{tmp}/s"], "GridError"),
    "sources that are not there": (
        ["generate", "--task", "pick_place", "--sources", "{tmp}/s.zarr", "--out", "{tmp}/o.zarr"],
        "Error",
    ),
}


def _cli(args, tmp_path, **env):
    args = [a.format(tmp=tmp_path) for a in args]
    return subprocess.run(
        [sys.executable, "-m", "equivdp3.cli", *args],
        capture_output=True,
        text=True,
        timeout=300,
        env={**os.environ, "OMP_NUM_THREADS": "1", **env},
    )


@pytest.mark.fault("command line", "bad input", "named error")
@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_input_is_one_named_line_and_exit_2(case, tmp_path):
    args, name = BAD[case]
    done = _cli(args, tmp_path)
    assert done.returncode == 2, done.stderr[-2000:]
    assert "Traceback" not in done.stderr
    line = done.stderr.strip().splitlines()[-1]
    assert line.startswith("error: ") and name in line.split(":")[1], line
    assert not (tmp_path / "r").exists()  # nothing written for a refused training


def test_the_traceback_is_there_on_request(tmp_path):
    done = _cli(["eval", "--policy", "{tmp}/none"], tmp_path, EQUIVDP3_TRACEBACK="1")
    assert done.returncode == 1 and "Traceback" in done.stderr and "PolicyNotFound" in done.stderr


@pytest.mark.fault("command line", "bad option value", "named error")
def test_option_values_outside_their_range_are_refused_by_the_parser(tmp_path):
    done = _cli(["check-invariance", "--trials", "0"], tmp_path)
    assert done.returncode == 2 and "Traceback" not in done.stderr and "--trials" in done.stderr
