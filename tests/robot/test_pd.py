import numpy as np
import pytest

from equivdp3.robot import g1
from equivdp3.robot.exceptions import RobotConfigError
from equivdp3.robot.locomotion import trained_gains
from equivdp3.robot.pd import JointPD


def test_pd_law_and_effort_clip():
    kp, kd = trained_gains()
    pd = JointPD(kp, kd, g1.EFFORT_LIMITS)
    q = g1.DEFAULT_POSE.copy()
    tau = pd.torque(q + 0.01, q, np.zeros(29))
    np.testing.assert_allclose(tau, kp * 0.01)
    tau = pd.torque(q + 100.0, q, np.zeros(29))
    np.testing.assert_allclose(tau, g1.EFFORT_LIMITS)
    tau = pd.torque(q, q, np.ones(29))
    np.testing.assert_allclose(tau, -kd)


def test_trained_gains_come_from_the_onnx_metadata_in_joint_order():
    kp, kd = trained_gains()
    assert kp.shape == kd.shape == (29,)
    # hip pitch and knee of the left leg, as the policy's metadata lists them
    # (docs/reference.md, "Locomotion policy contract")
    assert kp[g1.JOINTS.index("left_hip_pitch_joint")] == pytest.approx(40.179, abs=1e-3)
    assert kp[g1.JOINTS.index("left_knee_joint")] == pytest.approx(99.098, abs=1e-3)
    assert kd[g1.JOINTS.index("right_wrist_yaw_joint")] == pytest.approx(1.068, abs=1e-3)


def test_pd_rejects_mismatched_gains():
    with pytest.raises(RobotConfigError):
        JointPD(np.ones(3), np.ones(4), np.ones(3))
