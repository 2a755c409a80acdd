"""Joint-space PD with effort limits, for the joints driven by explicit torques.

    tau = clip(kp (q_target - q) - kd qd, -effort, effort)

Run at the physics rate (200 Hz) on the legs and the waist with the locomotion policy's
gains. The arms are not driven here: they are MuJoCo position servos (implicit damping,
see sim/scene.py), because explicit arm PD saturates the hand-box friction
(docs/reference.md, "Carrying while walking").
"""

from __future__ import annotations

import numpy as np

from equivdp3.robot.exceptions import RobotConfigError


class JointPD:
    """Torque PD over a fixed set of joints; index arrays are computed once by the caller."""

    def __init__(self, kp: np.ndarray, kd: np.ndarray, effort_limits: np.ndarray) -> None:
        self.kp = np.asarray(kp, dtype=np.float64)
        self.kd = np.asarray(kd, dtype=np.float64)
        self.effort = np.asarray(effort_limits, dtype=np.float64)
        shapes = {self.kp.shape, self.kd.shape, self.effort.shape}
        if len(shapes) != 1 or self.kp.ndim != 1:
            raise RobotConfigError(
                f"kp, kd and effort_limits must be 1-D of equal length, got shapes "
                f"{self.kp.shape}, {self.kd.shape}, {self.effort.shape}"
            )
        if (self.kp < 0).any() or (self.kd < 0).any() or (self.effort <= 0).any():
            raise RobotConfigError("kp, kd must be >= 0 and effort limits > 0")

    def torque(self, q_target: np.ndarray, q: np.ndarray, qd: np.ndarray) -> np.ndarray:
        tau = self.kp * (q_target - q) - self.kd * qd
        return np.clip(tau, -self.effort, self.effort)
