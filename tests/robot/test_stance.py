"""The walking law and the stance tracker, on a kinematic base that moves as commanded."""

from __future__ import annotations

import numpy as np
import pytest

from equivdp3.geometry import planar, planar_T, wrap_angle
from equivdp3.robot.exceptions import RobotConfigError
from equivdp3.robot.stance import StanceConfig, StanceTracker, far_apart

DT = 0.02


class _Base:
    """A pelvis that follows body-frame (vx, vy, wz) exactly; the feet under it."""

    def __init__(self, x=0.0, y=0.0, yaw=0.0):
        self.pose = np.array([x, y, yaw])

    def step(self, vel):
        c, s = np.cos(self.pose[2]), np.sin(self.pose[2])
        self.pose = self.pose + DT * np.array(
            [c * vel[0] - s * vel[1], s * vel[0] + c * vel[1], vel[2]]
        )

    def world_T_pelvis(self):
        return planar_T(*self.pose)

    def feet(self):
        return np.append(self.pose[:2], 0.0)


def _drive(tracker, base, goal, steps):
    vels = []
    for _ in range(steps):
        vel = tracker.velocity(goal, base.world_T_pelvis(), base.feet())
        base.step(vel)
        vels.append(vel)
    return np.array(vels)


def test_the_tracker_walks_to_a_goal_stands_there_and_walks_again_for_a_new_one():
    tracker, base = StanceTracker(), _Base()
    goal = np.array([0.3, 0.1, -0.2])
    arrivals = []
    for _ in range(400):
        base.step(tracker.velocity(goal, base.world_T_pelvis(), base.feet()))
        arrivals.append((tracker.arrived is not None, tracker.reached is not None))
    # it stops walking first (arrived), then settles (reached), and stays so
    first_arrived = [a for a, _ in arrivals].index(True)
    first_reached = [r for _, r in arrivals].index(True)
    assert 0 < first_arrived < first_reached and all(a for a, _ in arrivals[first_reached:])
    np.testing.assert_array_equal(tracker.arrived, tracker.reached)
    settled = tracker.law.config.settled
    assert np.hypot(*(base.pose[:2] - goal[:2])) < settled[0]
    assert abs(wrap_angle(base.pose[2] - goal[2])) < settled[1]
    # a goal that wobbles inside the tolerance (a planner's, chunk to chunk) keeps it standing
    rng = np.random.default_rng(0)
    wobbly = goal + rng.uniform(-0.02, 0.02, size=(50, 3))
    vels = [tracker.velocity(g, base.world_T_pelvis(), base.feet()) for g in wobbly]
    assert not np.any(vels)
    # a goal 0.5 m away is a new one: it walks, in the far zone as fast as max_speed allows
    far = np.array([-0.2, 0.1, -0.2])
    vels = _drive(tracker, base, far, 600)
    assert tracker.reached is not None and np.hypot(*(base.pose[:2] - far[:2])) < settled[0]
    assert np.abs(vels[:, 0]).max() <= tracker.law.config.max_speed * 2.0 + 1e-9


def test_a_goal_that_jumps_while_walking_restarts_the_walk():
    tracker, base = StanceTracker(), _Base()
    _drive(tracker, base, np.array([0.2, 0.0, 0.0]), 10)
    assert tracker.law._standing == 0
    goal = np.array([0.0, 0.3, 0.5])
    _drive(tracker, base, goal, 500)
    assert np.allclose(tracker.reached, goal)
    assert planar(base.world_T_pelvis())[1] > 0.23


def test_far_apart_and_bad_configs():
    config = StanceConfig()
    a = np.array([0.0, 0.0, np.pi - 0.01])
    assert not far_apart(a, np.array([0.01, 0.0, -np.pi + 0.01]), config)  # yaw wraps
    assert far_apart(a, np.array([0.08, 0.0, a[2]]), config)
    assert far_apart(a, np.array([0.0, 0.0, a[2] - 0.1]), config)
    with pytest.raises(RobotConfigError):
        StanceConfig(tolerance=(0.1, 0.05), settled=(0.06, 0.08))
    with pytest.raises(RobotConfigError):
        StanceConfig(settle_steps=0)
    with pytest.raises(RobotConfigError):
        StanceConfig(near_speed=(0.1, 0.0, 0.1))
