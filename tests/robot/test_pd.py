import numpy as np
import pytest

from equivdp3.robot import g1
from equivdp3.robot.exceptions import RobotConfigError
from equivdp3.robot.pd import JointPD


def test_pd_law_and_effort_clip():
    pd = JointPD(g1.KP, g1.KD, g1.EFFORT_LIMITS)
    q = g1.DEFAULT_POSE.copy()
    tau = pd.torque(q + 0.01, q, np.zeros(29))
    np.testing.assert_allclose(tau, g1.KP * 0.01)
    tau = pd.torque(q + 100.0, q, np.zeros(29))
    np.testing.assert_allclose(tau, g1.EFFORT_LIMITS)
    tau = pd.torque(q, q, np.ones(29))
    np.testing.assert_allclose(tau, -g1.KD)


def test_pd_rejects_mismatched_gains():
    with pytest.raises(RobotConfigError):
        JointPD(np.ones(3), np.ones(4), np.ones(3))
