"""The frozen locomotion policy keeps the G1 up and tracks velocity commands in MuJoCo."""

from __future__ import annotations

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")
pytest.importorskip("onnxruntime")

from equivdp3.robot.assets import load_g1_spec  # noqa: E402
from equivdp3.robot.exceptions import LocomotionConfigError  # noqa: E402
from equivdp3.robot.locomotion import (  # noqa: E402
    GaitClock,
    LocomotionConfig,
    LocomotionController,
    OnnxLocomotionPolicy,
)


def _model():
    spec = load_g1_spec()
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[0, 0, 0.05])
    spec.option.timestep = 0.005
    return spec.compile()


@pytest.fixture(scope="module")
def policy():
    return OnnxLocomotionPolicy.from_assets("ppo")


def _yaw(data) -> float:
    r = data.xmat[1].reshape(3, 3)
    return float(np.arctan2(r[1, 0], r[0, 0]))


def _run(model, data, ctl, base_vel, seconds):
    """Run the policy; return (body-frame net displacement, yaw change, fell)."""
    p0, yaw0 = data.qpos[:2].copy(), _yaw(data)
    for _ in range(int(round(seconds * 50))):
        ctl.step_targets(model, data, np.asarray(base_vel, dtype=float))
        for _ in range(4):
            ctl.apply(data)
            mujoco.mj_step(model, data)
        if ctl.fallen(data):
            return None, None, True
    c, s = np.cos(yaw0), np.sin(yaw0)
    d = data.qpos[:2] - p0
    body = np.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
    dyaw = (_yaw(data) - yaw0 + np.pi) % (2 * np.pi) - np.pi
    return body, dyaw, False


def test_metadata_read_from_onnx(policy):
    meta = policy.meta
    assert len(meta.dof_names) == 29 and meta.dof_names[0] == "left_hip_pitch_joint"
    assert meta.kp.shape == (29,) and np.all(meta.kp > 0) and np.all(meta.kd > 0)
    assert meta.lin_vel_x == (-1.0, 1.0)


def test_gait_clock_freezes_standing_and_advances_walking():
    clock = GaitClock(period_s=1.0, dt=0.02)
    np.testing.assert_allclose(clock.advance(False), [np.pi, np.pi])
    np.testing.assert_allclose(clock.advance(True), [0.0, np.pi])
    for _ in range(50):
        phase = clock.advance(True)
    np.testing.assert_allclose(phase, [0.0, np.pi], atol=1e-9)  # one full period
    np.testing.assert_allclose(clock.advance(False), [np.pi, np.pi])


def test_observation_layout_and_default_arms(policy):
    model = _model()
    data = mujoco.MjData(model)
    ctl = LocomotionController(LocomotionConfig(), policy=policy)
    ctl.init_posture(model, data)
    arm = np.flatnonzero(ctl.is_arm)
    data.qpos[ctl.qpos_adr[arm]] += 0.3  # the arms are elsewhere: the policy must not see it
    ctl.set_command(np.array([0.3, -0.2, 0.5]))
    obs = ctl.observation(data)
    assert obs.shape == (100,)
    np.testing.assert_allclose(obs[32], 0.5)  # command_ang_vel
    np.testing.assert_allclose(obs[33:35], [0.3, -0.2])  # command_lin_vel
    np.testing.assert_allclose(obs[37:66], 0.0, atol=1e-12)  # dof_pos at the default posture
    np.testing.assert_allclose(obs[95:98], [0, 0, -1], atol=1e-9)  # upright projected gravity
    measured = LocomotionController(LocomotionConfig(arm_observation="measured"), policy=policy)
    measured.reset(model, data)
    assert np.allclose(measured.observation(data)[37:66][arm], 0.3)


def test_commands_clipped_to_policy_range(policy):
    ctl = LocomotionController(LocomotionConfig(), policy=policy)
    names = ctl.set_command(np.array([2.0, 0.0, -3.0]))
    assert names == ["vx", "wz"]
    np.testing.assert_allclose(ctl.command.base_vel, [1.0, 0.0, -1.0])
    with pytest.raises(LocomotionConfigError):
        ctl.set_command(np.array([np.nan, 0.0, 0.0]))
    with pytest.raises(LocomotionConfigError):
        LocomotionConfig(torque_joints="arms")


def test_stands_walks_turns_and_sidesteps(policy):
    """No fall, and each command tracked within wide bounds (forward speed and sideways
    speed fall short of the command, the yaw rate nearly matches it; docs/reference.md,
    "Locomotion policy, measured behaviour")."""
    model = _model()
    data = mujoco.MjData(model)
    ctl = LocomotionController(
        LocomotionConfig(torque_joints="all", arm_observation="measured"), policy=policy
    )
    ctl.init_posture(model, data)

    disp, dyaw, fell = _run(model, data, ctl, (0, 0, 0), 3.0)
    assert not fell and np.linalg.norm(disp) < 0.05 and abs(dyaw) < 0.1

    disp, dyaw, fell = _run(model, data, ctl, (0.5, 0, 0), 3.0)
    assert not fell
    assert 0.6 < disp[0] < 1.5 and abs(disp[1]) < 0.3 * disp[0]

    disp, dyaw, fell = _run(model, data, ctl, (0, 0, 0.8), 2.0)
    assert not fell and 0.75 * 1.6 < dyaw < 1.1 * 1.6

    disp, dyaw, fell = _run(model, data, ctl, (0, 0.4, 0), 2.0)
    assert not fell and 0.2 < disp[1] < 0.8 and abs(dyaw) < 0.3

    disp, dyaw, fell = _run(model, data, ctl, (0, 0, 0), 1.0)
    assert not fell


def test_env_protocol_returns_leg_and_waist_targets(policy):
    model = _model()
    data = mujoco.MjData(model)
    ctl = LocomotionController(LocomotionConfig(torso_limits=(0.2, 0.3, 0.5)), policy=policy)
    ctl.init_posture(model, data)
    ctl.reset(model, data)
    command = np.zeros(23)
    command[16:19] = (0.3, 0.0, 2.0)  # wz beyond the policy's range
    command[19] = 0.7
    command[20:23] = (0.0, 0.1, 0.0)  # torso pitch
    targets = ctl.compute(model, data, command)
    assert targets.shape == (15,)
    assert ctl.clipped == ["wz"] and ctl.command.base_vel[2] == 1.0
    assert ctl.base_height == pytest.approx(0.7)  # recorded, not acted on
    pitch = ctl.meta.dof_names.index("waist_pitch_joint")
    raw = ctl.q_default[pitch] + ctl.config.action_scale * ctl.last_action[pitch]
    assert targets[pitch] == pytest.approx(raw + 0.1)
    command[20:23] = (0.0, 0.9, 0.0)
    ctl.compute(model, data, command)
    assert ctl.command.torso_rpy[1] == pytest.approx(0.3) and "torso_pitch" in ctl.clipped


def test_fall_detected_when_tilted(policy):
    model = _model()
    data = mujoco.MjData(model)
    ctl = LocomotionController(LocomotionConfig(), policy=policy)
    ctl.init_posture(model, data)
    assert not ctl.fallen(data)
    data.qpos[3:7] = [np.cos(0.55), np.sin(0.55), 0.0, 0.0]  # 63 deg roll
    assert ctl.fallen(data)
    ctl.init_posture(model, data)
    data.qpos[2] = 0.45
    assert ctl.fallen(data)
