"""PINK arm IK: agrees with MuJoCo's kinematics, converges, and never throws or returns NaN."""

import numpy as np
import pytest

from equivdp3 import geometry as tf
from equivdp3.robot import g1

pytest.importorskip("pink")
from equivdp3.robot import ik as ik_mod  # noqa: E402


@pytest.fixture(scope="module")
def ik():
    return ik_mod.ArmIK()


def test_forward_kinematics_matches_mujoco(ik):
    import mujoco

    from equivdp3.sim.scene import build_robot_spec

    model = build_robot_spec(fixed_base=True).compile()
    data = mujoco.MjData(model)
    rng = np.random.default_rng(0)
    q_arm = g1.DEFAULT_POSE[g1.ARMS] + rng.normal(0, 0.3, 14)
    for name, q in zip(g1.JOINTS, np.r_[g1.DEFAULT_POSE[:15], q_arm], strict=True):
        data.qpos[model.jnt_qposadr[model.joint(name).id]] = q
    mujoco.mj_kinematics(model, data)
    pelvis = model.body(g1.PELVIS_BODY).id
    world_T_pelvis = tf.make_T(data.xpos[pelvis], data.xmat[pelvis].reshape(3, 3))
    for pelvis_T_wrist, body in zip(
        ik.forward(q_arm), (g1.LEFT_WRIST_BODY, g1.RIGHT_WRIST_BODY), strict=True
    ):
        b = model.body(body).id
        expected = tf.inv_T(world_T_pelvis) @ tf.make_T(data.xpos[b], data.xmat[b].reshape(3, 3))
        np.testing.assert_allclose(pelvis_T_wrist, expected, atol=1e-5)


def test_converges_to_reachable_targets(ik):
    rng = np.random.default_rng(1)
    q_goal = g1.DEFAULT_POSE[g1.ARMS] + rng.normal(0, 0.2, 14)
    left, right = ik.forward(q_goal)
    ik.reset(g1.DEFAULT_POSE[g1.ARMS])
    for _ in range(60):
        q = ik.solve(left, right)
    got_left, got_right = ik.forward(q)
    assert np.linalg.norm(got_left[:3, 3] - left[:3, 3]) < 2e-3
    assert np.linalg.norm(got_right[:3, 3] - right[:3, 3]) < 2e-3


def test_unreachable_and_nan_targets_stay_finite(ik):
    ik.reset(g1.DEFAULT_POSE[g1.ARMS])
    far = tf.make_T([3.0, 0.0, 0.0], np.eye(3))
    for _ in range(30):
        q = ik.solve(far, far)
    assert np.isfinite(q).all()
    low, high = ik.model.lowerPositionLimit, ik.model.upperPositionLimit
    q_pin = np.zeros(ik.model.nq)
    q_pin[ik._order] = q
    assert (q_pin >= low - 1e-9).all() and (q_pin <= high + 1e-9).all()
    left, _ = ik.forward(q)
    start_left, _ = ik.forward(g1.DEFAULT_POSE[g1.ARMS])
    assert left[0, 3] > start_left[0, 3] + 0.1  # reached towards the target
    # a NaN target keeps the previous (here: the held start pose) target
    ik.reset(g1.DEFAULT_POSE[g1.ARMS])
    nan = np.full((4, 4), np.nan)
    for _ in range(5):
        q_after = ik.solve(nan, nan)
    assert np.isfinite(q_after).all()
    np.testing.assert_allclose(q_after, g1.DEFAULT_POSE[g1.ARMS], atol=1e-3)


def test_direct_backend_matches_pink():
    """The directly assembled QP gives pink's step.

    Pink stays the reference (docs/reference.md, "Simulation speed").
    """
    pink_ik = ik_mod.ArmIK()
    direct = ik_mod.ArmIK(ik_mod.ArmIKConfig(backend="direct"))
    rng = np.random.default_rng(2)
    for trial in range(6):
        q0 = g1.DEFAULT_POSE[g1.ARMS] + rng.normal(0, 0.3, 14)
        left, right = pink_ik.forward(g1.DEFAULT_POSE[g1.ARMS] + rng.normal(0, 0.5, 14))
        if trial % 2:
            left = tf.make_T([1.5, 0.2, 0.3], np.eye(3))  # unreachable: bounds active
        pink_ik.reset(q0)
        direct.reset(q0)
        for _ in range(5):
            np.testing.assert_allclose(
                direct.solve(left, right), pink_ik.solve(left, right), atol=1e-9
            )
