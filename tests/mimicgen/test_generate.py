"""Real Task 2 generation runs: identity of a re-targeted source, success filter, valid stores,
resume after a real kill, worker-count independence, determinism."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import numpy as np
import pytest

from equivdp3.data import ReplayDataset, validate
from equivdp3.mimicgen.annotation import subtasks_for
from equivdp3.mimicgen.config import EpisodeConfig, GenerateConfig
from equivdp3.mimicgen.episode import AttemptRunner
from equivdp3.mimicgen.exceptions import MimicGenError
from equivdp3.mimicgen.generate import generate
from equivdp3.mimicgen.sources import load_sources, make_sources
from equivdp3.spec import Command
from equivdp3.train.windows import WindowDataset
from points import fault_seeds, kill_signal, run_file_limited

TASK = "pick_place"


@pytest.fixture(scope="module")
def sources_path(tmp_path_factory):
    path = tmp_path_factory.mktemp("mimicgen") / "sources.zarr"
    assert make_sources(TASK, path, 2) == 2
    return path


@pytest.fixture(scope="module")
def env():
    from equivdp3 import sim

    return sim.make(TASK, end_on_success=False)  # as generation runs it (whole_task)


@pytest.fixture(scope="module")
def reference(sources_path, tmp_path_factory):
    """An uninterrupted 2-episode run (seed 0, one process)."""
    out = tmp_path_factory.mktemp("mimicgen") / "reference.zarr"
    report = generate(GenerateConfig(TASK, sources_path, out, n=2, progress=False))
    return out, report


def _arrays(path):
    ds = ReplayDataset.open(path)
    data, ends = ds.load(range(ds.n_episodes))
    return data, ends, ds.episode_meta, ds.attrs["generation"]


def _assert_same_store(path, reference_path):
    """Bit-identical frames, episode ends, episode meta and generation record."""
    ref_data, ref_ends, ref_meta, ref_gen = _arrays(reference_path)
    data, ends, meta, gen = _arrays(path)
    np.testing.assert_array_equal(ends, ref_ends)
    for key in ("point_cloud", "state", "action"):
        np.testing.assert_array_equal(data[key], ref_data[key])
    assert meta == ref_meta and gen == ref_gen


def test_same_scene_reproduces_the_source_exactly(sources_path, env):
    """Re-targeting to the source's own scene (objects where they were), without noise or
    interpolation, gives back the source's commands at every step, and succeeds."""
    source = load_sources(sources_path, TASK)[0]
    config = EpisodeConfig(noise=0.0, interpolation_steps=0, tail_steps=0)
    runner = AttemptRunner(env, [source], subtasks_for(TASK), config)
    attempt = runner.execute(source.meta["seed"], np.random.default_rng(0))
    assert attempt.success
    assert attempt.n_steps == source.n_steps
    np.testing.assert_allclose(attempt.commands, source.commands, atol=1e-6)  # float32 store


def test_attempts_are_deterministic_and_seeded(sources_path, env):
    sources = load_sources(sources_path, TASK)
    runner = AttemptRunner(env, sources, subtasks_for(TASK), seed=0)
    a, b = runner.run(3), runner.run(3)
    np.testing.assert_array_equal(a.commands, b.commands)
    np.testing.assert_array_equal(a.states, b.states)
    c = AttemptRunner(env, sources, subtasks_for(TASK), seed=1).run(3)
    assert c.scene_seed != a.scene_seed
    assert a.env_meta["box_start"] != c.env_meta["box_start"]


def test_generation_keeps_successes_and_writes_a_valid_store(reference):
    out, report = reference
    assert report.complete and report.episodes == 2
    ds = validate(out)  # the planner's validator: shapes, episode_ends, finite values
    assert ds.num_points == 1024 and ds.state_dim == 28 and ds.action_dim == 23
    gen = ds.attrs["generation"]
    assert gen["attempts"] == report.attempts and gen["successes"] == 2
    kept = [m["attempt"] for m in ds.episode_meta]
    assert kept == [a for a, ok, _, _ in gen["attempt_log"] if ok]
    for i, meta in enumerate(ds.episode_meta):
        start, stop = ds.episode_bounds(i)
        assert meta["n_steps"] == stop - start
        # the whole task: placed (success check passed) before the end, then released
        assert meta["subgoals"]["place"] < stop - start
        hands = ds.episode(i)["action"][:, :2]
        assert hands[meta["subgoals"]["place"]].min() == 1 and hands[-1].max() == 0
        assert [s["name"] for s in meta["subtasks"]] == [s.name for s in subtasks_for(TASK)]
    assert ds.attrs["generator"] == "equivdp3.mimicgen" and ds.attrs["task"] == TASK
    assert len(ds.attrs["sources"]["names"]) == 2
    data, ends = ds.load(range(ds.n_episodes))
    windows = WindowDataset(data, ends, horizon=16, n_obs_steps=2, n_action_steps=8)
    batch = windows.batch(np.array([0, len(windows) - 1]))
    assert tuple(batch["point_cloud"].shape) == (2, 2, 1024, 3)
    assert tuple(batch["action"].shape) == (2, 16, 23)


@pytest.mark.parametrize(
    "bad",
    [
        {"noise": -0.1},
        {"correction": -0.01},
        {"correction_subtasks": ("carrry",)},
        {"interpolation_steps": -1},
        {"nn_k": 0},
        {"tail_steps": -1},
    ],
)
def test_episode_settings_are_checked(bad):
    with pytest.raises(MimicGenError):
        EpisodeConfig(**bad)


def test_corrections_are_sent_but_not_stored(sources_path, env, tmp_path):
    """With ``correction`` both wrists are sent one horizontal offset per approach and carry,
    a half sine that vanishes at the subtask's ends; the store keeps the commands less it,
    and replaying what was sent reproduced the attempt (generate checks it). Without it the
    labels are the commands and the settings identity is the one of earlier stores."""
    assert "correction" not in EpisodeConfig().identity()
    config = EpisodeConfig(correction=0.03)
    out = tmp_path / "corrected.zarr"
    report = generate(GenerateConfig(TASK, sources_path, out, n=1, episode=config, progress=False))
    assert report.complete
    ds = ReplayDataset.open(out)
    meta = ds.episode_meta[0]
    assert ds.attrs["mimicgen"]["episode"]["correction"] == 0.03
    runner = AttemptRunner(env, load_sources(sources_path, TASK), subtasks_for(TASK), config)
    attempt = runner.run(meta["attempt"])
    np.testing.assert_array_equal(ds.episode(0)["action"], attempt.labels.astype(np.float32))
    sent = attempt.commands - attempt.labels
    wrists = np.zeros(23, bool)
    wrists[Command.LEFT_WRIST_POS] = wrists[Command.RIGHT_WRIST_POS] = True
    assert not sent[:, ~wrists].any()
    left, right = sent[:, Command.LEFT_WRIST_POS], sent[:, Command.RIGHT_WRIST_POS]
    np.testing.assert_allclose(left, right, atol=1e-12)
    assert np.abs(left[:, 2]).max() < 1e-12  # horizontal
    for sub in attempt.subtasks:
        part = left[sub["start"] : sub["stop"]]
        if sub["name"] not in config.correction_subtasks:
            assert not part.any() and "correction" not in sub
            continue
        drawn = np.array(sub["correction"])
        assert np.abs(drawn[:2]).max() > 1e-3
        peak = part[np.argmax(np.abs(part[:, 0]))]
        np.testing.assert_allclose(peak, drawn, atol=2e-3)  # the sine's top
        assert np.abs(part[[0, -1]]).max() < 0.15 * np.abs(drawn).max()
    plain = AttemptRunner(env, load_sources(sources_path, TASK), subtasks_for(TASK)).run(0)
    np.testing.assert_array_equal(plain.labels, plain.commands)


def test_failed_attempts_are_not_kept(sources_path, tmp_path):
    out = tmp_path / "fail.zarr"
    config = GenerateConfig(
        TASK,
        sources_path,
        out,
        n=1,
        max_attempts=2,
        env_options={"max_steps": 120},
        progress=False,
    )
    report = generate(config)
    assert not report.complete and report.episodes == 0 and report.attempts == 2
    assert report.failures == {"timeout": 2}
    import zarr

    root = zarr.open_group(str(out), mode="r")
    assert root["meta/episode_ends"].shape == (0,)  # nothing kept
    assert [entry[1:3] for entry in root.attrs["generation"]["attempt_log"]] == [
        [False, "timeout"],
        [False, "timeout"],
    ]


@pytest.mark.fault("generation", "kill", "resumed")
@pytest.mark.parametrize("seed", fault_seeds([0]))
def test_resume_after_kill_gives_the_same_dataset(sources_path, reference, tmp_path, seed):
    """Kill a real `equivdp3 generate` after its first episode, resume it with two workers:
    the store equals the uninterrupted one-process run (no duplicates, same order). Seed 0:
    SIGKILL at once; other seeds (tests/points.py): SIGKILL or SIGINT up to 1 s into the
    second episode's attempt."""
    rng = np.random.default_rng(seed)
    sig = kill_signal(seed)
    delay = 0.0 if seed == 0 else float(rng.uniform(0.0, 1.0))
    out = tmp_path / "killed.zarr"
    cmd = [
        sys.executable, "-m", "equivdp3.cli", "generate", "--task", TASK,
        "--sources", str(sources_path), "--out", str(out), "--n", "2", "--no-progress",
    ]  # fmt: skip
    proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    deadline = time.monotonic() + 600  # generous: a loaded machine is slow, not wrong
    reached = False
    try:
        while not reached and time.monotonic() < deadline and proc.poll() is None:
            if out.exists():
                try:
                    reached = ReplayDataset.open(out).n_episodes >= 1
                except Exception:  # the store is being created
                    pass
            time.sleep(0.05)
        assert proc.poll() is None, proc.stderr.read().decode()[-2000:]
        assert reached, "the generation wrote no episode within the deadline"
        time.sleep(delay)
        os.kill(proc.pid, sig)
    finally:
        proc.wait()
    assert proc.returncode != 0
    assert ReplayDataset.open(out).n_episodes == 1
    with pytest.raises(MimicGenError, match="already exists"):
        generate(GenerateConfig(TASK, sources_path, out, n=2, progress=False))
    with pytest.raises(MimicGenError, match="other settings"):
        generate(GenerateConfig(TASK, sources_path, out, n=2, seed=1, resume=True, progress=False))
    report = generate(
        GenerateConfig(TASK, sources_path, out, n=2, resume=True, workers=2, progress=False)
    )
    assert report.complete and report.new_episodes == 1
    _assert_same_store(out, reference[0])


@pytest.mark.fault("generation", "full disk", "named error", "resumed")
def test_a_full_disk_stops_generation_with_the_committed_episodes_intact(
    sources_path, reference, tmp_path
):
    """The disk fills as the second episode is written, which rewrites the chunks that hold
    the first one's last frames: ``OutOfSpace`` names the store, the first episode reads
    back whole (zarr writes each chunk through a temporary), and ``--resume`` once there is
    room ends with the uninterrupted store."""
    out = tmp_path / "full.zarr"
    done = run_file_limited(
        f"""
        import resource
        from equivdp3.data.store import DatasetWriter
        from equivdp3.mimicgen.config import GenerateConfig
        from equivdp3.mimicgen.generate import generate

        add_episode = DatasetWriter.add_episode
        def fill_the_disk_at_the_second(self, *args, **kwargs):
            if self.n_episodes == 1:
                resource.setrlimit(resource.RLIMIT_FSIZE, (64_000, 64_000))
            return add_episode(self, *args, **kwargs)
        DatasetWriter.add_episode = fill_the_disk_at_the_second
        generate(GenerateConfig({TASK!r}, {str(sources_path)!r}, {str(out)!r}, n=2,
                                progress=False))
        """
    )
    assert done.returncode != 0
    assert "OutOfSpace" in done.stderr and str(out) in done.stderr, done.stderr[-2000:]
    assert ReplayDataset.open(out).n_episodes == 1
    validate(out)  # the committed episode's frames match their checksums
    assert not [p for p in out.rglob("*") if p.name.endswith(".partial")]
    report = generate(GenerateConfig(TASK, sources_path, out, n=2, resume=True, progress=False))
    assert report.complete and report.new_episodes == 1
    _assert_same_store(out, reference[0])
