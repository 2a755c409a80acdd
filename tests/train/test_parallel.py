"""Data-parallel training (``TrainConfig.processes``): the processes take the one-process
steps, a resumed run matches an uninterrupted one, and a failed process stops the run."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
import torch
from synthetic import make_shapes_dataset, tiny_config
from synthetic import policy_weights as weights

from equivdp3.io import read_jsonl
from equivdp3.train import TrainConfigError, parallel, train
from equivdp3.train.exceptions import ReplicaFailed


@pytest.fixture(scope="module")
def dataset(tmp_path_factory):
    return make_shapes_dataset(tmp_path_factory.mktemp("d") / "shapes.zarr", n_episodes=10)


def config(dataset, out, **kw):
    return tiny_config(dataset, out, **{"encoder": "equivdp3", "num_threads": 1, **kw})


def test_two_processes_take_the_steps_of_one(dataset, tmp_path):
    """Same seed: every epoch's loss and the final weights agree to float round-off (the
    halves' gradients are summed, not the batch's). The blind control, whose loss is smooth
    in the weights: with a cloud encoder round-off can flip a max-pool winner or a VN gate,
    after which the runs part (measured on EquivDP3 here: the fused and the default AdamW
    kernel part at step 8 of 12); tests/train/test_learning.py compares those curves."""
    one = train(config(dataset, tmp_path / "one", encoder="blind"), progress=False)
    two = train(config(dataset, tmp_path / "two", encoder="blind", processes=2), progress=False)
    log_one, log_two = read_jsonl(one / "train_log.jsonl"), read_jsonl(two / "train_log.jsonl")
    assert [r["step"] for r in log_two] == [r["step"] for r in log_one]
    for a, b in zip(log_one, log_two, strict=True):
        assert b["train_loss"] == pytest.approx(a["train_loss"], rel=1e-5)
        assert b["val_loss"] == pytest.approx(a["val_loss"], rel=1e-5)
    a, b = weights(one), weights(two)
    for k in a:
        np.testing.assert_allclose(b[k].float(), a[k].float(), rtol=0, atol=1e-5, err_msg=k)
    recorded = json.loads((two / "config.json").read_text())
    assert recorded["train"]["processes"] == 2 and recorded["stamp"]["threads"] == 1


def test_an_interrupted_two_process_run_resumes_to_the_uninterrupted_weights(dataset, tmp_path):
    """pointnet_aug draws its rotations from the global RNG: each process's come from
    (seed, step, rank), so a run stopped inside an epoch resumes to the same weights."""
    kw = dict(encoder="pointnet_aug", processes=2)
    full = train(config(dataset, tmp_path / "full", **kw), progress=False)
    per_epoch = read_jsonl(full / "train_log.jsonl")[0]["step"]
    part = tmp_path / "part"
    stop = per_epoch + per_epoch // 2
    train(
        config(dataset, part, checkpoint_every_steps=2, **kw),
        progress=False,
        stop_after_steps=stop,
    )
    assert not (part / "policy").exists()
    train(config(dataset, part, **kw), progress=False, resume=True)
    a, b = weights(full), weights(part)
    for k in a:
        np.testing.assert_allclose(b[k].numpy(), a[k].numpy(), rtol=0, atol=1e-6, err_msg=k)
    # and the halves drew different rotations: one process's run differs beyond round-off
    alone = train(config(dataset, tmp_path / "alone", **{**kw, "processes": 1}), progress=False)
    assert not np.allclose(weights(alone)["unet.head.1.bias"], a["unet.head.1.bias"], atol=1e-5)


def test_a_process_count_needs_at_least_one_and_a_cpu(dataset, tmp_path):
    with pytest.raises(TrainConfigError, match="processes"):
        config(dataset, tmp_path / "x", processes=0)
    with pytest.raises(TrainConfigError, match="CPU cores"):
        train(config(dataset, tmp_path / "x", processes=2, device="meta"), progress=False)
    assert not (tmp_path / "x").exists()


def _fail(team: parallel.Team, *args) -> None:
    raise RuntimeError("this follower fails on purpose")


def test_a_failed_process_stops_the_others_with_a_clear_error():
    with parallel.start(2, 3, _fail) as team, pytest.raises(ReplicaFailed, match="lost the others"):
        weight = torch.nn.Parameter(torch.ones(3))
        (weight.sum() * 2).backward()
        team.sum_gradients([weight], torch.tensor(1.0))


def _explode():
    raise RuntimeError("this argument cannot be rebuilt in the new process")


class _BrokenInChild:
    """Pickles, but rebuilding it raises: the follower dies before it joins."""

    def __reduce__(self):
        return (_explode, ())


def test_a_process_that_dies_before_joining_is_reported_not_waited_for():
    """The gloo rendezvous would wait out its timeout (hours) for it."""
    with (
        pytest.raises(ReplicaFailed, match="exited"),
        parallel.start(2, 3, _fail, _BrokenInChild()),
    ):
        pass


@pytest.mark.skipif(not Path("/dev/shm").is_dir(), reason="torch's shared memory lives elsewhere")
def test_a_team_too_large_for_the_shared_memory_is_refused_before_it_starts(monkeypatch):
    """A write past the end of /dev/shm would kill a process with SIGBUS; the size is
    checked first."""
    import shutil
    from collections import namedtuple

    usage = namedtuple("usage", "total used free")
    monkeypatch.setattr(shutil, "disk_usage", lambda path: usage(10**8, 10**8 - 10**6, 10**6))
    with pytest.raises(TrainConfigError, match="/dev/shm has 1 MB free"):
        with parallel.start(2, 10**6, _fail):
            pass
