"""The episode log refuses foreign records and duplicates; the output lock is exclusive."""

from __future__ import annotations

import json

import pytest

from equivdp3.eval.config import EvalConfig
from equivdp3.eval.exceptions import (
    EvalConfigError,
    EvalLocked,
    PolicyNotFound,
    RecordMismatch,
)
from equivdp3.eval.log import EpisodeLog, LogIdentity, output_lock
from equivdp3.eval.seeds import episode_seeds
from equivdp3.eval.target import resolve
from equivdp3.records import EpisodeRecord

IDENT = LogIdentity(task="pick_place", condition="id", policy_id="sha256:aa", seed=3)


def _rec(i, **kw):
    base = dict(
        episode=i,
        seed=episode_seeds(3, i).scene,
        task="pick_place",
        condition="id",
        policy_id="sha256:aa",
        success=True,
        failure_reason=None,
        length=5,
    )
    return EpisodeRecord(**{**base, **kw})


def test_log_roundtrip_and_torn_tail(tmp_path):
    log = EpisodeLog(tmp_path / "episodes.jsonl", IDENT)
    for i in range(3):
        log.append(_rec(i))
    with open(log.path, "a") as f:
        f.write('{"episode": 3, "se')  # a kill mid-append
    assert sorted(log.load()) == [0, 1, 2]
    log.append(_rec(3))
    assert sorted(log.load()) == [0, 1, 2, 3]


@pytest.mark.parametrize(
    "field,value,needle",
    [
        ("policy_id", "sha256:bb", "policy_id"),
        ("policy_id", "expert:pick_place", "policy_id"),
        ("condition", "ood", "condition"),
        ("task", "loco_manip", "task"),
        ("seed", 12345, "--seed"),
        ("runner", "threaded", "runner"),
    ],
)
def test_foreign_record_is_refused(tmp_path, field, value, needle):
    log = EpisodeLog(tmp_path / "episodes.jsonl", IDENT)
    log.append(_rec(0))
    log.append(_rec(1, **{field: value}))
    with pytest.raises(RecordMismatch, match=needle):
        log.load()


def test_duplicate_episode_is_refused(tmp_path):
    log = EpisodeLog(tmp_path / "episodes.jsonl", IDENT)
    log.append(_rec(0))
    log.append(_rec(0))
    with pytest.raises(RecordMismatch, match="twice"):
        log.load()


def test_output_lock_is_exclusive(tmp_path):
    with output_lock(tmp_path):
        with pytest.raises(EvalLocked):
            with output_lock(tmp_path):
                pass
    with output_lock(tmp_path):  # released
        pass


def test_resolve_policy_argument(tmp_path):
    run = tmp_path / "runs" / "pick_place" / "pointnet" / "n5" / "seed42"
    (run / "policy").mkdir(parents=True)
    (run / "config.json").write_text(json.dumps({"task": "pick_place"}))
    with pytest.raises(PolicyNotFound):
        resolve(EvalConfig(policy=str(run), condition="ood"))
    (run / "policy" / "model.safetensors").write_bytes(b"weights")
    (run / "policy" / "config.json").write_text("{}")
    for given in (run, run / "policy"):
        t = resolve(EvalConfig(policy=str(given), condition="ood"))
        assert (t.kind, t.task, t.out, t.run_dir) == (
            "planner",
            "pick_place",
            run / "eval" / "ood",
            run,
        )
    pid = t.policy_id()
    (run / "policy" / "model.safetensors").write_bytes(b"weightz")
    assert resolve(EvalConfig(policy=str(run))).policy_id() != pid
    with pytest.raises(EvalConfigError, match="contradicts"):
        resolve(EvalConfig(policy=str(run), task="loco_manip"))
    e = resolve(EvalConfig(policy="expert", task="loco_manip", condition="camera"))
    assert e.policy_id() == "expert:loco_manip"
    assert e.out.parts[-4:] == ("loco_manip", "expert", "eval", "camera")
    with pytest.raises(EvalConfigError, match="needs --task"):
        EvalConfig(policy="expert")
