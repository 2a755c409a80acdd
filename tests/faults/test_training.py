"""Training under faults: killed mid-run (SIGKILL, SIGINT) at seeded points and resumed to
the uninterrupted weights; damaged checkpoints and policies end in named errors; two
trainings on one run are refused."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
from safetensors.torch import load_file
from training_setup import FIELDS, TINY

from equivdp3.io import exclusive_lock
from equivdp3.policy import DP3Planner
from equivdp3.policy.exceptions import CheckpointMismatch
from equivdp3.train import CheckpointCorrupt, RunLocked, make_config, train
from points import fault_seeds, kill_signal


def _start_training(dataset, out):
    """The same training in a child process (what a user's terminal or a sweep runs)."""
    script = textwrap.dedent(
        f"""
        from equivdp3.train import make_config, train
        cfg = make_config({str(dataset)!r}, {str(out)!r}, policy_overrides={TINY!r},
                          **{FIELDS!r})
        train(cfg, progress=False, resume=True)
        """
    )
    env = {**os.environ, "OMP_NUM_THREADS": "1"}
    return subprocess.Popen([sys.executable, "-c", script], env=env)


def _epochs_checkpointed(out) -> int:
    latest = out / "checkpoints" / "latest.json"
    return json.loads(latest.read_text())["epoch"] if latest.exists() else 0


@pytest.mark.fault("training", "kill", "resumed")
@pytest.mark.parametrize("seed", fault_seeds([0, 2, 1]))
def test_killed_training_resumes_to_the_uninterrupted_weights(
    dataset, uninterrupted, tmp_path, seed
):
    out = tmp_path / "run"
    sig = kill_signal(seed)
    rng = np.random.default_rng(seed)
    wait_epochs = int(rng.integers(1, 4))  # kill after 1-3 epochs, somewhere in the next
    child = _start_training(dataset, out)
    deadline = time.monotonic() + 300
    while _epochs_checkpointed(out) < wait_epochs and child.poll() is None:
        assert time.monotonic() < deadline, "the child training never checkpointed"
        time.sleep(0.02)
    time.sleep(float(rng.uniform(0.0, 0.5)))  # mid-epoch, or inside the next checkpoint write
    child.send_signal(sig)
    child.wait(timeout=60)
    done_before = (out / "policy" / "model.safetensors").exists()
    train(make_config(dataset, out, policy_overrides=TINY, **FIELDS), progress=False, resume=True)
    resumed = load_file(str(out / "policy" / "model.safetensors"))
    assert resumed.keys() == uninterrupted.keys()
    for k in resumed:
        np.testing.assert_allclose(
            resumed[k].numpy(), uninterrupted[k].numpy(), rtol=0, atol=1e-6, err_msg=k
        )
    log = [json.loads(line) for line in (out / "train_log.jsonl").read_text().splitlines()]
    assert [r["epoch"] for r in log] == list(range(1, FIELDS["epochs"] + 1)), done_before


@pytest.mark.fault("training", "race", "named error")
def test_a_second_training_on_one_run_is_refused(dataset, tmp_path):
    out = tmp_path / "run"
    with exclusive_lock(out / ".lock", RuntimeError):  # another process's training
        with pytest.raises(RunLocked, match="another process"):
            train(make_config(dataset, out, policy_overrides=TINY, **FIELDS), progress=False)
    assert not (out / "config.json").exists()  # nothing was written under the live run


@pytest.fixture(scope="module")
def stopped_run(dataset, tmp_path_factory):
    """A run stopped cleanly after one epoch (its checkpoint is what resume reads)."""
    out = tmp_path_factory.mktemp("stopped") / "run"
    cfg = make_config(dataset, out, policy_overrides=TINY, **FIELDS)
    train(cfg, progress=False, stop_after_epochs=1)
    return out


def _damage(path, how: str) -> None:
    data = path.read_bytes()
    if how == "truncate":
        path.write_bytes(data[: len(data) // 2])
    elif how == "flip":  # bytes in the header, where the tensor table is
        path.write_bytes(data[:8] + bytes(b ^ 0xFF for b in data[8:64]) + data[64:])
    elif how == "delete":
        path.unlink()
    elif how == "garbage":
        path.write_text("{not json")


CHECKPOINT_FAULTS = [
    ("epoch_0001.safetensors", "truncate"),
    ("epoch_0001.safetensors", "flip"),
    ("epoch_0001.safetensors", "delete"),
    ("epoch_0001.json", "garbage"),
    ("epoch_0001.json", "delete"),
    ("latest.json", "garbage"),
]


@pytest.mark.fault("training", "damaged file", "named error")
@pytest.mark.parametrize("name, how", CHECKPOINT_FAULTS)
def test_a_damaged_checkpoint_is_a_named_error_naming_the_file(
    stopped_run, dataset, tmp_path, name, how
):
    import shutil

    out = tmp_path / "run"
    shutil.copytree(stopped_run, out)
    _damage(out / "checkpoints" / name, how)
    cfg = make_config(dataset, out, policy_overrides=TINY, **FIELDS)
    with pytest.raises(CheckpointCorrupt, match="--force") as err:
        train(cfg, progress=False, resume=True)
    assert "epoch_0001" in str(err.value) or "latest.json" in str(err.value)
    train(cfg, progress=False, force=True)  # the remedy it names works
    assert (out / "policy" / "model.safetensors").exists()


@pytest.mark.fault("policy", "damaged file", "named error")
@pytest.mark.parametrize(
    "name, how",
    [("model.safetensors", "truncate"), ("model.safetensors", "flip"), ("config.json", "garbage")],
)
def test_a_damaged_policy_is_a_named_error(tmp_path, tiny_planner, name, how):
    policy = tiny_planner(0, tmp_path / "policy")
    _damage(policy / name, how)
    with pytest.raises(CheckpointMismatch, match=name):
        DP3Planner.from_pretrained(policy)
