"""PINK differential IK for the two G1 arms (the arm half of the paper's Algorithm 2).

A fixed-base pinocchio model rooted at the pelvis (from the package's URDF), with the legs
and the waist locked, leaves the 14 arm joints. Each 50 Hz step solves one QP (pink):

    min_v  sum_i || J_i v + k e_i ||^2_{W_i} + w_post || v + (q - q_post)/dt ||^2
    s.t.   q + v dt within joint limits,  |v| <= velocity limits

with frame tasks on ``left/right_wrist_yaw_link`` (position cost 1.0, orientation 0.5) and a
posture task (0.01) towards the episode's start pose, then integrates q <- q + v dt. The IK state
is its own commanded q, started from the measured arm at reset, so holding a target holds q.

Unreachable targets give the closest feasible pose (the QP trades the costs inside the
limits); a non-finite target keeps the previous one; a failed solve keeps q. Never an
exception, never NaN.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from equivdp3.robot import g1
from equivdp3.robot.exceptions import RobotConfigError


@dataclass(frozen=True)
class ArmIKConfig:
    position_cost: float = 1.0
    orientation_cost: float = 0.5
    posture_cost: float = 0.01
    solver: str = "daqp"
    dt: float = 0.02  # one solve per 50 Hz control step
    lm_damping: float = 1e-6
    config_limit_gain: float = 0.5  # pink's ConfigurationLimit default
    # "pink": pink.solve_ik (the reference). "direct": the same QP assembled here with
    # pinocchio and solved by DAQP without pink's per-call set-up (docs/reference.md,
    # "Simulation speed"); a test checks both give the same step.
    backend: str = "pink"

    def __post_init__(self) -> None:
        for name in ("position_cost", "orientation_cost", "posture_cost", "dt"):
            if not getattr(self, name) > 0:
                raise RobotConfigError(f"ArmIKConfig.{name} must be > 0, got {getattr(self, name)}")
        if self.backend not in ("pink", "direct"):
            raise RobotConfigError(
                f"ArmIKConfig.backend must be 'pink' or 'direct', got {self.backend!r}"
            )
        if not 0 < self.config_limit_gain <= 1:
            raise RobotConfigError(
                f"ArmIKConfig.config_limit_gain must be in (0, 1], got {self.config_limit_gain}"
            )
        if self.solver not in ("daqp", "proxqp", "osqp", "quadprog"):
            raise RobotConfigError(
                f"ArmIKConfig.solver must be a qpsolvers name (daqp, proxqp, ...), "
                f"got {self.solver!r}"
            )


_EYE3 = np.eye(3)


def _se3_to_matrix(se3) -> np.ndarray:
    return np.asarray(se3.homogeneous, dtype=np.float64)


class ArmIK:
    """Both wrists to targets given as 4x4 ``pelvis_T_wrist`` matrices (IK model frame)."""

    def __init__(self, config: ArmIKConfig | None = None) -> None:
        import pink
        import pinocchio as pin

        from equivdp3.robot.assets import g1_assets

        self.config = config or ArmIKConfig()
        self._pin = pin
        self._pink = pink
        full = pin.buildModelFromUrdf(str(g1_assets().urdf))
        q_full = pin.neutral(full)
        default = dict(zip(g1.JOINTS, g1.DEFAULT_POSE, strict=True))
        lock = []
        for jid in range(1, full.njoints):
            name = full.names[jid]
            if name in g1.ARM_JOINTS:
                continue
            lock.append(jid)
            if name in default:
                q_full[full.idx_qs[jid]] = default[name]
        self.model = pin.buildReducedModel(full, lock, q_full)
        self.data = self.model.createData()
        # index of each g1.ARM_JOINTS entry in the reduced model's q vector
        self._order = np.array(
            [self.model.idx_qs[self.model.getJointId(n)] for n in g1.ARM_JOINTS], dtype=np.int64
        )
        missing = [n for n in g1.ARM_JOINTS if not self.model.existJointName(n)]
        if missing:
            raise RobotConfigError(f"URDF lacks arm joints {missing}; reinstall holosoma")
        c = self.config
        self._left = pink.tasks.FrameTask(
            g1.LEFT_WRIST_BODY,
            position_cost=c.position_cost,
            orientation_cost=c.orientation_cost,
            lm_damping=c.lm_damping,
        )
        self._right = pink.tasks.FrameTask(
            g1.RIGHT_WRIST_BODY,
            position_cost=c.position_cost,
            orientation_cost=c.orientation_cost,
            lm_damping=c.lm_damping,
        )
        self._posture = pink.tasks.PostureTask(cost=c.posture_cost)
        self._limits = [
            pink.limits.ConfigurationLimit(self.model, c.config_limit_gain),
            pink.limits.VelocityLimit(self.model),
        ]
        self._frame_ids = [
            self.model.getFrameId(f) for f in (g1.LEFT_WRIST_BODY, g1.RIGHT_WRIST_BODY)
        ]
        self._weight = np.array([c.position_cost] * 3 + [c.orientation_cost] * 3)
        self._dq_max = c.dt * self.model.velocityLimit.copy()
        self._eye = np.eye(self.model.nv)
        self._no_rows = np.zeros((0, self.model.nv))
        self._sense = np.zeros(self.model.nv, dtype=np.intc)
        self._lower = self.model.lowerPositionLimit.copy()
        self._upper = self.model.upperPositionLimit.copy()
        # pelvis_T_torso of the IK model (waist locked at zero)
        pin.forwardKinematics(full, full.createData(), q_full)
        full_data = full.createData()
        pin.framesForwardKinematics(full, full_data, q_full)
        self.pelvis_T_torso = _se3_to_matrix(full_data.oMf[full.getFrameId(g1.TORSO_BODY)])
        self._configuration = None
        self.reset(g1.DEFAULT_POSE[g1.ARMS])

    def _to_pin(self, q_arm: np.ndarray) -> np.ndarray:
        q = np.zeros(self.model.nq)
        q[self._order] = q_arm
        return q

    @property
    def q(self) -> np.ndarray:
        """The IK's commanded arm joints (14,), in ``g1.ARM_JOINTS`` order."""
        return self._configuration.q[self._order].copy()

    def reset(self, q_arm: np.ndarray, posture: np.ndarray | None = None) -> None:
        """Start the IK state at the measured arm joints (clipped into the joint limits).

        The posture task pulls towards ``posture`` (default: ``q_arm``, the episode's start
        pose), so a held target holds the whole arm, not only the wrists.
        """
        q = np.clip(self._to_pin(np.asarray(q_arm, float)), self._lower, self._upper)
        self._posture.set_target(q if posture is None else self._to_pin(posture))
        self._configuration = self._pink.Configuration(self.model, self.data, q)
        self._left.set_target(self._configuration.get_transform_frame_to_world(g1.LEFT_WRIST_BODY))
        self._right.set_target(
            self._configuration.get_transform_frame_to_world(g1.RIGHT_WRIST_BODY)
        )

    def forward(self, q_arm: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``pelvis_T_left_wrist``, ``pelvis_T_right_wrist`` (4x4) for arm joints ``q_arm``."""
        pin = self._pin
        q = self._to_pin(np.asarray(q_arm, float))
        pin.framesForwardKinematics(self.model, self.data, q)
        left = self.data.oMf[self.model.getFrameId(g1.LEFT_WRIST_BODY)]
        right = self.data.oMf[self.model.getFrameId(g1.RIGHT_WRIST_BODY)]
        out = _se3_to_matrix(left), _se3_to_matrix(right)
        self._configuration.update()  # restore the IK state's kinematics
        return out

    def solve(self, pelvis_T_left: np.ndarray, pelvis_T_right: np.ndarray) -> np.ndarray:
        """One QP step towards the two wrist targets; returns the new arm joints (14,)."""
        pin = self._pin
        for task, target in ((self._left, pelvis_T_left), (self._right, pelvis_T_right)):
            target = np.asarray(target, dtype=np.float64)
            if target.shape == (4, 4) and np.isfinite(target).all():
                rot = target[:3, :3]
                if np.abs(rot @ rot.T - _EYE3).max() > 1e-9:
                    u, _, vt = np.linalg.svd(rot)  # nearest rotation, tolerates slight drift
                    rot = u @ vt
                if np.linalg.det(rot) < 0:
                    continue
                task.set_target(pin.SE3(rot, target[:3, 3].copy()))
        conf = self._configuration
        if self.config.backend == "direct":
            v = self._solve_direct()
            if v is None:
                return self.q
            return self._integrate(v)
        try:
            v = self._pink.solve_ik(
                conf,
                [self._left, self._right, self._posture],
                self.config.dt,
                solver=self.config.solver,
                limits=self._limits,
                safety_break=False,
            )
        except Exception:  # noqa: BLE001 - an infeasible QP keeps the last pose (documented)
            return self.q
        return self._integrate(v)

    def _integrate(self, v: np.ndarray) -> np.ndarray:
        if not np.isfinite(v).all():
            return self.q
        conf = self._configuration
        q_new = np.clip(
            self._pin.integrate(self.model, conf.q, v * self.config.dt), self._lower, self._upper
        )
        conf.update(q_new)
        return self.q

    def _solve_direct(self) -> np.ndarray | None:
        """pink's QP, assembled directly (all arm joints are revolute, so q (-) q' = q - q').

        Frame task (pink.tasks.FrameTask), with W = diag(position, orientation costs):
        ``e = log6(T_b^-1 T_t)``, ``J = -Jlog6(T_t^-1 T_b) J_b`` (body Jacobian),
        ``H += (W J)^T (W J) + mu I``, ``c += (W e)^T (W J)`` with ``mu = lm (W e).(W e)``.
        Posture task: ``e = q - q_post``, ``J = I``. Bounds (ConfigurationLimit and
        VelocityLimit): ``max(g (q_min - q), -v_max dt) <= dq <= min(g (q_max - q), v_max dt)``.
        """
        import daqp

        pin = self._pin
        conf = self._configuration
        model, data = conf.model, conf.data
        q = conf.q
        n = model.nv
        eye = self._eye
        hessian = 1e-12 * eye  # pink's default Tikhonov damping
        linear = np.zeros(n)
        for task, fid in zip((self._left, self._right), self._frame_ids, strict=True):
            world_T_frame = data.oMf[fid]
            target = task.transform_target_to_world
            error = pin.log(world_T_frame.actInv(target)).vector
            jac = -pin.Jlog6(target.actInv(world_T_frame)) @ pin.getFrameJacobian(
                model, data, fid, pin.ReferenceFrame.LOCAL
            )
            wj = self._weight[:, None] * jac
            we = -task.gain * self._weight * error
            hessian += wj.T @ wj + (task.lm_damping * (we @ we)) * eye
            linear -= we @ wj
        w_post = self.config.posture_cost
        we = -self._posture.gain * w_post * (q - self._posture.target_q)
        hessian += (w_post * w_post) * eye
        linear -= we * w_post
        gain = self.config.config_limit_gain
        upper = np.minimum(gain * (self._upper - q), self._dq_max)
        lower = np.maximum(gain * (self._lower - q), -self._dq_max)
        try:
            dq, _, exitflag, _ = daqp.solve(
                hessian, linear, self._no_rows, upper, lower, self._sense
            )
        except Exception:  # noqa: BLE001 - keep the last pose (documented)
            return None
        if exitflag < 1:
            return None
        return np.asarray(dq) / self.config.dt
