"""Perception probes: each feeds the planner the cloud it promises, reproducibly, and probed
evaluations are logged apart from plain ones."""

from __future__ import annotations

import numpy as np
import pytest

from equivdp3.eval.probes import ProbedPolicy, donor_seed
from equivdp3.sim.runners import run_sync

pytest.importorskip("mujoco")
from equivdp3 import sim  # noqa: E402

STEPS = 24  # three planner calls


class Recorder:
    """A policy that holds its pose and keeps every cloud it was given."""

    n_obs_steps, n_action_steps = 2, 8

    def __init__(self, env) -> None:
        self.env, self.clouds = env, []

    def reset(self, seed=None) -> None:
        self.clouds = []

    def predict_action_chunk(self, history):
        self.clouds.append(np.stack([np.asarray(o["point_cloud"]) for o in history]))
        return np.tile(self.env.hold_command(), (self.n_action_steps, 1))


@pytest.fixture(scope="module")
def envs():
    return sim.make("pick_place"), sim.make("pick_place")


def _clouds(env, donor, probe, seed=11):
    inner = Recorder(env)
    policy = inner if probe == "none" else ProbedPolicy(inner, probe, env, donor)
    run_sync(env, policy, seed=seed, max_steps=STEPS)
    return np.stack(inner.clouds)  # (calls, n_obs, N, 3)


def test_each_probe_feeds_the_cloud_it_promises(envs):
    env, donor = envs
    plain = _clouds(env, donor, "none")
    assert len(plain) == 3 and np.abs(plain).sum() > 0
    assert not np.abs(_clouds(env, donor, "zero")).any()
    frozen = _clouds(env, donor, "freeze")
    np.testing.assert_array_equal(frozen, np.broadcast_to(plain[0, -1], frozen.shape))

    swapped = _clouds(env, donor, "swap")
    assert donor.episode_meta["seed"] == donor_seed(env.episode_meta["seed"])
    assert donor.episode_meta["box_start"] != env.episode_meta["box_start"]
    donor.mirror_robot(env)  # the robot as in the episode, in front of the donor's box
    np.testing.assert_allclose(donor.data.xpos[donor._lwrist], env.data.xpos[env._lwrist])
    assert not np.allclose(donor.data.xpos[donor._box], env.data.xpos[env._box], atol=1e-3)
    assert not np.allclose(swapped, plain)
    np.testing.assert_array_equal(swapped, _clouds(env, donor, "swap"))  # reproducible

    shuffled = _clouds(env, donor, "shuffle")
    assert not np.allclose(shuffled[0], shuffled[1])  # a new donor scene at every call
    np.testing.assert_array_equal(shuffled, _clouds(env, donor, "shuffle"))


def test_probed_evaluation_is_logged_apart_and_never_pooled(tmp_path, tiny_planner):
    from equivdp3.eval import EvalConfig, RecordMismatch, evaluate
    from equivdp3.eval.exceptions import EvalConfigError
    from equivdp3.io import atomic_write_json, read_jsonl

    run = tmp_path / "run"
    tiny_planner(0, run / "policy")
    atomic_write_json(run / "config.json", {"task": "pick_place"})

    def cfg(**kw):
        base = dict(policy=str(run), episodes=1, max_steps=16, progress=False)
        return EvalConfig(**{**base, **kw})

    info = evaluate(cfg(probe="zero"))
    assert info["probe"] == "zero"
    log = run / "probes" / "zero" / "eval" / "id" / "episodes.jsonl"
    assert read_jsonl(log)[0]["probe"] == "zero"
    assert not (run / "eval").exists()  # a plain evaluation's folder stays untouched
    with pytest.raises(RecordMismatch, match="probe"):
        evaluate(cfg(probe="freeze", out=str(log.parent)))
    with pytest.raises(EvalConfigError, match="probe"):
        EvalConfig(policy="expert", task="pick_place", probe="zero")
    with pytest.raises(EvalConfigError, match="probe"):
        EvalConfig(policy=str(run), probe="blur")
