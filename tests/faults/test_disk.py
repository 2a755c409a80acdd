"""A full disk, played by a file-size limit (RLIMIT_FSIZE, SIGXFSZ ignored, as a full disk
gives ENOSPC): writes end in ``OutOfSpace`` naming the file, the previous version stays
intact, and the same command resumes once there is room."""

from __future__ import annotations

import numpy as np
import pytest
from safetensors.torch import load_file
from training_setup import FIELDS, TINY

from equivdp3.train import make_config, train
from points import run_file_limited


@pytest.mark.fault("files", "full disk", "named error")
def test_atomic_writes_and_log_appends_keep_the_previous_version(tmp_path):
    target, log = tmp_path / "result.json", tmp_path / "episodes.jsonl"
    target.write_text('{"old": true}\n')
    log.write_text('{"episode": 0}\n')
    done = run_file_limited(
        f"""
        from equivdp3.io import OutOfSpace, append_jsonl, atomic_write_text
        for call in (lambda: atomic_write_text({str(target)!r}, "x" * 8000),
                     lambda: append_jsonl({str(log)!r}, {{"pad": "y" * 8000}})):
            try:
                call()
            except OutOfSpace as err:
                print("OutOfSpace:", err)
        """,
        limit=4000,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.count("OutOfSpace:") == 2 and "Free space" in done.stdout
    assert str(target) in done.stdout and "previous version is intact" in done.stdout
    assert target.read_text() == '{"old": true}\n'
    assert log.read_text() == '{"episode": 0}\n'  # no torn record left behind
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".tmp")]


@pytest.mark.fault("training", "full disk", "named error", "resumed")
def test_training_out_of_space_names_the_file_and_resumes_to_the_same_weights(
    dataset, uninterrupted, tmp_path
):
    out = tmp_path / "run"
    done = run_file_limited(
        f"""
        from equivdp3.train import make_config, train
        cfg = make_config({str(dataset)!r}, {str(out)!r}, policy_overrides={TINY!r},
                          **{FIELDS!r})
        train(cfg, progress=False, resume=True)
        """,
        limit=200_000,  # room for the configs and logs, not for a checkpoint
    )
    assert done.returncode != 0
    assert "OutOfSpace" in done.stderr and ".safetensors" in done.stderr, done.stderr[-2000:]
    train(make_config(dataset, out, policy_overrides=TINY, **FIELDS), progress=False, resume=True)
    resumed = load_file(str(out / "policy" / "model.safetensors"))
    for k in resumed:
        np.testing.assert_allclose(
            resumed[k].numpy(), uninterrupted[k].numpy(), rtol=0, atol=1e-6, err_msg=k
        )
