"""The frame-directory format and the documented example that plans from it."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from equivdp3.perception import DepthInputError, Intrinsics
from equivdp3.perception.frames import FRAMES_FILE, read_frames, write_frames
from equivdp3.sim.camera import CameraConfig

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "depth_to_actions.py"
K = Intrinsics.from_fov(106, 80, (87.0, 58.0))


def _wall(tmp_path, state=None):
    pose = np.eye(4)
    pose[:3, 3] = (0.0, 0.0, 0.5)
    frame = {"depth": np.full((80, 106), 0.6), "pelvis_T_camera": pose, "state": np.zeros(28)}
    if state is not None:
        frame["state"] = state
    return write_frames(tmp_path / "frames", K, [frame, frame])


def test_frames_round_trip_and_bad_directories_are_refused(tmp_path):
    cfg = CameraConfig(crop_min=(0.1, -1.0, -1.0), crop_max=(1.0, 1.0, 1.0))
    frames = list(read_frames(_wall(tmp_path), cfg))
    assert len(frames) == 2 and frames[0]["point_cloud"].shape == (1024, 3)
    np.testing.assert_allclose(frames[0]["point_cloud"][:, 0], 0.6, atol=1e-6)  # mm PNG round trip
    bad = _wall(tmp_path / "b", state=np.zeros(27))
    with pytest.raises(DepthInputError, match="state must be 28"):
        list(read_frames(bad, cfg))
    (bad / FRAMES_FILE).write_text(json.dumps({"depth": "missing.png"}) + "\n")
    with pytest.raises(DepthInputError, match="line 1"):
        list(read_frames(bad, cfg))
    with pytest.raises(DepthInputError, match="intrinsics.json"):
        list(read_frames(tmp_path, cfg))


def test_example_records_frames_from_the_simulator_and_plans_from_them(tmp_path, tiny_planner):
    from equivdp3.sim.render import choose_gl_backend

    if not choose_gl_backend():
        pytest.skip("no headless OpenGL backend (EGL or OSMesa) here")
    tiny_planner(0, tmp_path / "policy")
    frames, actions = tmp_path / "frames", tmp_path / "actions.jsonl"
    run = [sys.executable, str(EXAMPLE)]
    subprocess.run([*run, "record-sim", "--out", str(frames), "--steps", "5"], check=True)
    subprocess.run(
        [
            *run,
            "plan",
            "--frames",
            str(frames),
            "--policy",
            str(tmp_path / "policy"),
            "--out",
            str(actions),
        ],
        check=True,
    )
    lines = [json.loads(line) for line in actions.read_text().splitlines()]
    assert [line["frame"] for line in lines] == list(range(5))
    assert all(len(line["command"]) == 23 and np.isfinite(line["command"]).all() for line in lines)
