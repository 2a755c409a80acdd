"""The precision-budget perturbations do what they say, and nothing else."""

import numpy as np
import pytest

from equivdp3 import geometry as tf
from equivdp3.experts.perturb import Perturbation, PerturbedPolicy
from equivdp3.spec import Command as C


class Still:
    """A policy that always commands the same thing."""

    n_obs_steps, n_action_steps = 1, 4

    def __init__(self):
        self.command = np.zeros(23)
        self.command[C.LEFT_WRIST] = [0.2, 0.2, 0.1, 1, 0, 0, 0]
        self.command[C.RIGHT_WRIST] = [0.2, -0.2, 0.1, 0, 0, 0, 1]
        self.command[C.HANDS] = 1.0
        self.command[C.BASE_HEIGHT] = 0.79

    def reset(self):
        pass

    def predict_action_chunk(self, obs_history):
        return np.tile(self.command, (self.n_action_steps, 1))


def _angle(q0, q1):
    r = tf.quat_to_mat(q0).T @ tf.quat_to_mat(q1)
    return float(np.arccos(np.clip((np.trace(r) - 1) / 2, -1, 1)))


def test_constant_offsets_have_their_size_and_stay_constant():
    p = PerturbedPolicy(Still(), Perturbation(pos_offset=0.01, rot_offset=0.1, vel_offset=0.2), 3)
    chunk = p.predict_action_chunk([{}])
    base = Still().command
    for pos, quat in (
        (C.LEFT_WRIST_POS, C.LEFT_WRIST_QUAT),
        (C.RIGHT_WRIST_POS, C.RIGHT_WRIST_QUAT),
    ):
        moved = np.linalg.norm(chunk[:, pos] - base[pos], axis=1)
        np.testing.assert_allclose(moved, 0.01, rtol=1e-9)
        assert all(_angle(base[quat], q) == pytest.approx(0.1, abs=1e-6) for q in chunk[:, quat])
    np.testing.assert_allclose(np.abs(chunk[:, C.BASE_VEL]), 0.2)
    assert np.ptp(chunk, axis=0).max() < 1e-12  # constant over steps
    for sl in (C.HANDS, C.BASE_HEIGHT, C.TORSO_RPY):
        np.testing.assert_array_equal(chunk[:, sl], np.tile(base[sl], (4, 1)))


def test_noise_is_seeded_and_has_its_spread():
    pert = Perturbation(pos_noise=0.01, rot_noise=0.05)
    a = PerturbedPolicy(Still(), pert, 1).predict_action_chunk([{}])
    b = PerturbedPolicy(Still(), pert, 1).predict_action_chunk([{}])
    np.testing.assert_array_equal(a, b)
    p = PerturbedPolicy(Still(), pert, 2)
    many = np.concatenate([p.predict_action_chunk([{}]) for _ in range(500)])
    std = np.std(many[:, C.LEFT_WRIST_POS] - Still().command[C.LEFT_WRIST_POS], axis=0)
    np.testing.assert_allclose(std, 0.01, rtol=0.1)
    angles = [_angle(Still().command[C.LEFT_WRIST_QUAT], q) for q in many[:, C.LEFT_WRIST_QUAT]]
    assert np.sqrt(np.mean(np.square(angles))) == pytest.approx(0.05, rel=0.1)
    with pytest.raises(ValueError, match="pos_noise"):
        Perturbation(pos_noise=-1)
