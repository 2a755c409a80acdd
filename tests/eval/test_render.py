"""Headless backend choice, the episode video, the cloud picture and the summary
(``equivdp3 render``)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

pytest.importorskip("mujoco")
imageio = pytest.importorskip("imageio.v2")

from equivdp3.eval import EvalConfig, PolicyNotFound  # noqa: E402
from equivdp3.eval.policies import make_policy  # noqa: E402
from equivdp3.eval.render import policy_label, record_episode  # noqa: E402
from equivdp3.eval.target import resolve  # noqa: E402
from equivdp3.sim import make  # noqa: E402
from equivdp3.spec import COMMAND_DIM, Command, State  # noqa: E402


class HoldStill:
    n_obs_steps, n_action_steps = 2, 8

    def reset(self) -> None:
        pass

    def predict_action_chunk(self, history):
        state = history[-1]["state"]
        cmd = np.zeros(COMMAND_DIM)
        for c, s in (
            (Command.LEFT_WRIST_POS, State.LEFT_WRIST_POS),
            (Command.LEFT_WRIST_QUAT, State.LEFT_WRIST_QUAT),
            (Command.RIGHT_WRIST_POS, State.RIGHT_WRIST_POS),
            (Command.RIGHT_WRIST_QUAT, State.RIGHT_WRIST_QUAT),
        ):
            cmd[c] = state[s]
        cmd[Command.BASE_HEIGHT] = state[State.BASE_POS][2]
        return np.tile(cmd, (self.n_action_steps, 1))

    def select_action(self, obs):
        return self.predict_action_chunk([obs])[0]


def _choose(mujoco_gl: str | None) -> subprocess.CompletedProcess:
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "PYOPENGL_PLATFORM")}
    if mujoco_gl is not None:
        env["MUJOCO_GL"] = mujoco_gl
    code = "from equivdp3.sim.render import choose_gl_backend; print(choose_gl_backend())"
    return subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120
    )


def test_backend_is_chosen_headless_and_a_broken_one_is_reported():
    chosen = _choose(None)
    assert chosen.returncode == 0, chosen.stderr
    assert chosen.stdout.strip() in ("egl", "osmesa")
    broken = _choose("no_such_backend")
    assert broken.returncode != 0
    assert "RenderBackendError" in broken.stderr and "no_such_backend" in broken.stderr


def test_record_episode_writes_video_clouds_and_summary(tmp_path):
    env = make("pick_place", render_size=(96, 128))
    try:
        out = record_episode(env, HoldStill(), seed=1, out_dir=tmp_path, stem="ep", max_steps=12)
    finally:
        env.close()
    assert out.length == 12 and out.frames == 7  # steps 0, 2, ..., 12
    frames = imageio.mimread(out.video)
    assert len(frames) == 7 and frames[0].shape == (96, 128, 3)
    assert np.std(frames[0]) > 1.0  # a rendered scene, not a blank image
    png = imageio.imread(out.clouds)
    assert png.ndim == 3 and png.shape[0] > 200
    summary = json.loads(out.summary.read_text())
    assert summary["length"] == 12 and summary["video_frames"] == 7
    assert summary["cloud_steps"][0] == 0 and summary["failure_reason"] == "timeout"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ep.json", "ep.mp4", "ep_clouds.png"]


def _load(policy, tmp_path):
    target = resolve(EvalConfig(policy=str(policy), task="pick_place", out=str(tmp_path / "o")))
    return make_policy(target.kind, target.task, None, target.policy_dir)


def test_an_unknown_policy_directory_is_a_named_error(tmp_path):
    with pytest.raises(PolicyNotFound, match="model.safetensors"):
        _load(tmp_path, tmp_path)


def test_a_saved_planner_directory_or_its_run_directory_loads(tmp_path):
    torch = pytest.importorskip("torch")
    from equivdp3.policy.config import preset
    from equivdp3.policy.planner import DP3Planner

    planner = DP3Planner(preset("cpu", down_dims=(16, 32, 64), encoder="pointnet"))
    planner.fit_normalizers(torch.randn(50, 23), torch.randn(50, 28))
    planner.save_pretrained(tmp_path / "policy")
    for given in (tmp_path, tmp_path / "policy"):
        loaded = _load(given, tmp_path)
        assert isinstance(loaded, DP3Planner)
        assert (loaded.n_obs_steps, loaded.n_action_steps) == (2, 8)
        for key, value in planner.state_dict().items():
            assert torch.equal(loaded.state_dict()[key], value)


def test_planner_labels_name_the_run():
    assert policy_label("runs/pick_place/equivdp3/n5/seed42/policy") == "equivdp3-n5-seed42"
    assert policy_label("runs/pick_place/equivdp3/n5/seed42") == "equivdp3-n5-seed42"
