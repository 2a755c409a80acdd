"""End-to-end evaluation on the real simulator with a real (untrained, seeded) planner:
determinism across workers, resume after a real kill, refusal of foreign logs."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import numpy as np
import pytest

from equivdp3.eval import EvalConfig, RecordMismatch, evaluate, is_complete
from equivdp3.io import read_jsonl
from points import fault_seeds, kill_signal, run_file_limited

TIMING = ("chunk_latency_ms", "stalls")
# enough episodes that a kill after the first record lands mid-run: the log is written in
# episode order, so while one worker is still on episode 0 (its start can lag the other's by
# seconds) the other's finished episodes wait in a buffer and then land at once (6 did)
EPISODES, MAX_STEPS = 16, 32


@pytest.fixture(scope="module")
def policies(tmp_path_factory, tiny_planner):
    root = tmp_path_factory.mktemp("policies")
    return tiny_planner(0, root / "a"), tiny_planner(1, root / "b")


def _fields(policy, out, **kw):
    base = dict(
        policy=str(policy),
        task="pick_place",
        condition="id",
        episodes=EPISODES,
        seed=5,
        out=str(out),
        max_steps=MAX_STEPS,
        progress=False,
    )
    return {**base, **kw}


def _cfg(policy, out, **kw):
    return EvalConfig(**_fields(policy, out, **kw))


def _untimed(records):
    return sorted(
        ({k: v for k, v in r.items() if k not in TIMING} for r in records),
        key=lambda r: r["episode"],
    )


@pytest.mark.fault("evaluation", "kill", "resumed", "named error")
@pytest.mark.parametrize("seed", fault_seeds([0]))
def test_kill_resume_matches_uninterrupted_and_foreign_logs_are_refused(policies, tmp_path, seed):
    """Seed 0: SIGKILL once the first record is logged. Other seeds (tests/points.py): SIGKILL
    or SIGINT after 1-2 records plus up to 0.2 s, mid-episode or inside an append."""
    policy, other = policies
    rng = np.random.default_rng(seed)
    sig = kill_signal(seed)
    wait_records = 1 if seed == 0 else int(rng.integers(1, 3))
    delay = 0.0 if seed == 0 else float(rng.uniform(0.0, 0.2))
    # uninterrupted reference, on two worker processes
    ref_info = evaluate(_cfg(policy, tmp_path / "ref", workers=2, video=1))
    ref = read_jsonl(tmp_path / "ref" / "episodes.jsonl")
    assert [r["episode"] for r in ref] == list(range(EPISODES))  # appended in episode order
    assert len({r["seed"] for r in ref}) == EPISODES
    assert ref_info["aggregated"]["n_episodes"] == EPISODES
    video = tmp_path / "ref" / "videos" / "episode_0000.mp4"
    assert ref_info["video_paths"] == [str(video)] and video.stat().st_size > 1000
    assert all(len(r["chunk_latency_ms"]) == -(-r["length"] // 8) for r in ref)  # one per chunk
    assert max(r["length"] for r in ref) == MAX_STEPS

    # a real two-worker evaluation process killed once some records exist
    out = tmp_path / "killed"
    cmd = [sys.executable, "-m", "equivdp3.cli", "eval", "--policy", str(policy)]
    cmd += ["--task", "pick_place", "--episodes", str(EPISODES), "--seed", "5"]
    cmd += ["--out", str(out), "--max-steps", str(MAX_STEPS), "--no-progress", "--workers", "2"]
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    log = out / "episodes.jsonl"
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if log.exists() and len(read_jsonl(log)) >= wait_records:
            break
        time.sleep(0.05)
    time.sleep(delay)
    assert proc.poll() is None, proc.stderr.read().decode()[-2000:]
    os.kill(proc.pid, sig)  # the parent only: under SIGKILL its two workers are orphaned
    proc.wait()
    partial = read_jsonl(log)
    time.sleep(3.0)
    assert read_jsonl(log) == partial  # no orphaned worker writes on
    assert 1 <= len(partial) < EPISODES
    assert not (out / "eval_info.json").exists()
    assert not is_complete(_cfg(policy, out))

    info = evaluate(_cfg(policy, out))  # resume
    resumed = read_jsonl(log)
    assert sorted(r["episode"] for r in resumed) == list(range(EPISODES))  # none lost or twice
    assert resumed[: len(partial)] == partial  # what was logged stays as it was
    assert _untimed(resumed) == _untimed(ref)
    assert _untimed(info["per_episode"]) == _untimed(ref)
    assert is_complete(_cfg(policy, out))

    # another checkpoint, the expert, another condition or seed: refused, file untouched
    for cfg in (
        _cfg(other, out),
        _cfg("expert", out),
        _cfg(policy, out, condition="ood"),
        _cfg(policy, out, seed=6),
        _cfg(policy, out, runner="threaded"),
        _cfg(policy, out, max_steps=MAX_STEPS + 8),
    ):
        with pytest.raises(RecordMismatch):
            evaluate(cfg)
    assert read_jsonl(log) == resumed


@pytest.mark.fault("evaluation", "mixed precision", "named error")
def test_resume_refuses_to_mix_precisions(policies, tmp_path):
    """Episodes planned on the bf16 path and on fp32 are not pooled silently."""
    policy, _ = policies
    out = tmp_path / "mixed"
    evaluate(_cfg(policy, out, episodes=1, precision="fp32"))
    assert read_jsonl(out / "episodes.jsonl")[0]["precision"] == "fp32"
    with pytest.raises(RecordMismatch, match="precision 'fp32'.*'bf16'"):
        evaluate(_cfg(policy, out, episodes=2, precision="bf16"))
    info = evaluate(_cfg(policy, out, episodes=2, precision="bf16", allow_mixed_precision=True))
    assert info["aggregated"]["n_episodes"] == 2
    assert [r["precision"] for r in read_jsonl(out / "episodes.jsonl")] == ["fp32", "bf16"]


@pytest.mark.fault("evaluation", "full disk", "named error", "resumed")
def test_a_full_disk_stops_evaluation_with_the_logged_episodes_intact(policies, tmp_path):
    """The disk fills while the third record is appended: ``OutOfSpace`` names the log, the
    two records before it stay whole, and the same evaluation resumes to the uninterrupted
    episodes once there is room."""
    policy, _ = policies
    evaluate(_cfg(policy, tmp_path / "ref"))
    ref = read_jsonl(tmp_path / "ref" / "episodes.jsonl")
    lines = (tmp_path / "ref" / "episodes.jsonl").read_bytes().splitlines(keepends=True)
    out = tmp_path / "full"
    log = out / "episodes.jsonl"
    done = run_file_limited(
        f"""
        from equivdp3.eval import EvalConfig, evaluate
        evaluate(EvalConfig(**{_fields(policy, out)!r}))
        """,
        limit=len(lines[0]) + len(lines[1]) + len(lines[2]) // 2,  # room for two records
    )
    assert done.returncode != 0
    assert "OutOfSpace" in done.stderr and str(log) in done.stderr, done.stderr[-2000:]
    partial = read_jsonl(log)
    assert _untimed(partial) == _untimed(ref[:2])
    assert not (out / "eval_info.json").exists()
    evaluate(_cfg(policy, out))
    resumed = read_jsonl(log)
    assert resumed[:2] == partial and _untimed(resumed) == _untimed(ref)
