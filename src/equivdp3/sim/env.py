"""The G1 environment base class: command in, physics, observation and task status out.

One control step (50 Hz) of the paper's low-level controller (Algorithm 2):

1. validate the 23-d command (``spec.Command``); NaN/inf, a wrong shape or a zero quaternion
   end the episode with ``bad_command``; out-of-range entries are clipped and counted;
2. arms: wrist targets (pelvis frame) are re-expressed through the current waist transform,
   ``ik_T_wrist = pelvis_T_torso_ik @ inv(pelvis_T_torso_now) @ pelvis_T_wrist``, because the
   IK model locks the waist at zero; one PINK solve gives arm joint targets for MuJoCo's arm
   position servos, with gravity feed-forward ``qfrc_applied = qfrc_bias`` on the arm dofs
   (for a serial chain the bias force at a dof involves only the bodies beyond it; on a
   fixed base also on the legs and waist, which no leg policy corrects);
3. legs and waist: torque PD at the physics rate (``robot.pd.JointPD``). The legs hold the
   default pose (fixed base) or follow a leg controller (free base); the waist follows the
   torso roll/pitch/yaw command inside ``g1.WAIST_RPY_LIMITS``;
4. four physics substeps of 0.005 s, then the task's success/failure/subgoal hooks.

Subclasses (one file per task in ``sim/tasks``) build the scene, place objects per episode
and judge success. Index arrays are computed once at construction (docs/reference.md,
"Simulation speed").
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from equivdp3 import geometry as tf
from equivdp3.robot import g1
from equivdp3.robot.ik import ArmIKConfig
from equivdp3.robot.locomotion import trained_gains
from equivdp3.sim.camera import HEAD_CAMERA, CameraConfig, add_head_camera
from equivdp3.sim.conditions import ConditionConfig, EpisodeConditions, sample_conditions
from equivdp3.sim.exceptions import EpisodeNotStarted, InvalidConfig, SimError
from equivdp3.sim.scene import MAIN_LIGHT, OVERVIEW_CAMERA, ContactConfig
from equivdp3.spec import (
    COMMAND_DIM,
    PHYSICS_DT,
    STATE_DIM,
    SUBSTEPS,
    TASK_SPECS,
    Command,
    State,
)

C = Command


class LegController(Protocol):
    """Drives the legs of a free-base robot (Task 1: the frozen locomotion policy).

    ``compute`` is called once per control step and returns joint position targets for the
    12 leg joints, or for the 15 leg + waist joints (then the waist follows it, not the torso
    command), in ``g1.JOINTS`` order. The env applies them with torque PD at 200 Hz.
    """

    def reset(self, model, data) -> None: ...

    def compute(self, model, data, command: np.ndarray) -> np.ndarray: ...


@dataclass(frozen=True)
class EnvConfig:
    """Options shared by every task (task configs add their own)."""

    max_steps: int = 600
    fixed_base: bool = True
    # Arena ends an episode at its first successful step (evaluation). Demonstrations are
    # recorded with False, so they go on through the release and the retreat: ended at
    # success, every demo stopped with the box still squeezed on the bin floor, and planners
    # trained on them never saw a release (they hovered until the timeout)
    end_on_success: bool = True
    contact: ContactConfig = field(default_factory=ContactConfig)
    ik: ArmIKConfig = field(default_factory=ArmIKConfig)
    conditions: ConditionConfig = field(default_factory=ConditionConfig)
    # clip box for the wrist targets, pelvis frame (metres)
    wrist_low: tuple[float, float, float] = (-0.3, -0.8, -0.6)
    wrist_high: tuple[float, float, float] = (0.9, 0.8, 0.8)
    base_vel_limits: tuple[float, float, float] = (1.0, 1.0, 1.0)  # |vx|, |vy|, |wz|
    base_height_range: tuple[float, float] = (0.5, 0.9)
    render_size: tuple[int, int] = (480, 640)  # (height, width)
    # waist PD (kp, kd) override; None keeps the locomotion policy's gains (kp 40/28.5). A
    # fixed-base manipulator needs a stiff waist: on the policy's gains the arms' reaction
    # torques swing the torso by 0.5 rad, and the waist-compensated IK chases it.
    waist_gains: tuple[float, float] | None = None
    camera_options: dict[str, Any] = field(default_factory=dict)  # CameraConfig overrides

    def __post_init__(self) -> None:
        # names are accepted for the two nested configs: ik="direct", contact="robust"
        if isinstance(self.ik, str):
            object.__setattr__(self, "ik", ArmIKConfig(backend=self.ik))
        if isinstance(self.contact, str):
            object.__setattr__(self, "contact", ContactConfig.preset(self.contact))
        if self.max_steps < 1:
            raise InvalidConfig(f"max_steps must be >= 1, got {self.max_steps}")
        if not all(lo < hi for lo, hi in zip(self.wrist_low, self.wrist_high, strict=True)):
            raise InvalidConfig(
                f"wrist_low must be below wrist_high, got {self.wrist_low}, {self.wrist_high}"
            )
        if self.base_height_range[0] >= self.base_height_range[1]:
            raise InvalidConfig(f"base_height_range must be (lo, hi), got {self.base_height_range}")


@dataclass
class TaskStatus:
    """What a task's ``evaluate`` hook reports after a control step."""

    success: bool = False
    failure_reason: str | None = None
    reached: tuple[str, ...] = ()  # subgoals reached at this step (first time is recorded)


def _as_slice(idx: np.ndarray) -> slice | np.ndarray:
    """A contiguous index array as a slice (views instead of copies in the step loop)."""
    idx = np.asarray(idx)
    if idx.size and np.array_equal(idx, np.arange(idx[0], idx[0] + idx.size)):
        return slice(int(idx[0]), int(idx[0]) + idx.size)
    return idx


def _body_T(data, body_id: int) -> np.ndarray:
    return tf.make_T(data.xpos[body_id], data.xmat[body_id].reshape(3, 3))


class G1Env:
    """Base class: a G1 scene with the arm stack; tasks subclass and fill in the hooks."""

    task: str = ""
    SUBGOALS: tuple[str, ...] = ()

    @property
    def base_command(self) -> str:
        """What command entries 16-18 are on this task (``spec.TaskSpec.base_command``)."""
        spec = TASK_SPECS.get(self.task)
        return spec.base_command if spec is not None else "velocity"

    # ---- hooks for tasks ----------------------------------------------------------------
    def build_scene(self, spec) -> None:
        """Add the task's objects and an overview camera to the robot spec."""
        raise NotImplementedError

    def reset_task(self, rng: np.random.Generator, conditions: EpisodeConditions) -> dict:
        """Place objects for a new episode (qpos of free bodies); return episode metadata."""
        raise NotImplementedError

    def evaluate(self) -> TaskStatus:
        """Judge success, failure and subgoals after a control step."""
        raise NotImplementedError

    def initial_pose(self) -> np.ndarray:
        """The 29 joint angles (``g1.JOINTS`` order) an episode starts from."""
        return g1.DEFAULT_POSE.copy()

    def task_privileged(self) -> dict[str, Any]:
        """Task-specific privileged state (object poses) for experts and MimicGen."""
        return {}

    # ---- construction -------------------------------------------------------------------
    def __init__(
        self,
        config: EnvConfig,
        condition: str = "id",
        leg_controller: LegController | None = None,
    ) -> None:
        import mujoco

        from equivdp3.robot.ik import ArmIK
        from equivdp3.robot.pd import JointPD
        from equivdp3.sim.scene import build_robot_spec

        if condition not in ("id", "ood", "camera"):
            sample_conditions(condition, np.random.default_rng(0))  # raises UnknownCondition
        if not config.fixed_base and leg_controller is None:
            raise InvalidConfig("a free-base env needs a leg_controller (e.g. the loco policy)")
        self._mj = mujoco
        self.config = config
        self.condition = condition
        self.max_steps = config.max_steps
        self.leg_controller = leg_controller
        spec = build_robot_spec(fixed_base=config.fixed_base, contact=config.contact)
        self.build_scene(spec)
        self.camera_config = CameraConfig(**config.camera_options)
        add_head_camera(spec, self.camera_config)
        self.model = spec.compile()
        self.data = mujoco.MjData(self.model)
        m = self.model
        joint_ids = [m.joint(n).id for n in g1.JOINTS]
        self._qadr = np.array([m.jnt_qposadr[j] for j in joint_ids])
        self._dadr = np.array([m.jnt_dofadr[j] for j in joint_ids])
        self._act = np.array([m.actuator(n).id for n in g1.JOINTS])
        self._tq_q = _as_slice(self._qadr[g1.TORQUE_JOINTS])
        self._tq_d = _as_slice(self._dadr[g1.TORQUE_JOINTS])
        self._tq_act = _as_slice(self._act[g1.TORQUE_JOINTS])
        self._arm_q = _as_slice(self._qadr[g1.ARMS])
        self._arm_d = _as_slice(self._dadr[g1.ARMS])
        self._arm_act = _as_slice(self._act[g1.ARMS])
        # gravity feed-forward: the arms always; the legs and waist too on a fixed base, where
        # no leg policy corrects their sag (waist pitch sags 0.3 rad on the PD gains alone)
        self._ff_d = self._arm_d if not config.fixed_base else _as_slice(self._dadr)
        kp, kd = (g[g1.TORQUE_JOINTS].copy() for g in trained_gains())
        if config.waist_gains is not None:
            kp[g1.WAIST], kd[g1.WAIST] = config.waist_gains
        self._pd = JointPD(kp, kd, g1.EFFORT_LIMITS[g1.TORQUE_JOINTS])
        self._pelvis = m.body(g1.PELVIS_BODY).id
        self._torso = m.body(g1.TORSO_BODY).id
        self._lwrist = m.body(g1.LEFT_WRIST_BODY).id
        self._rwrist = m.body(g1.RIGHT_WRIST_BODY).id
        self._light = m.light(MAIN_LIGHT).id
        self._light_diffuse0 = m.light_diffuse[self._light].copy()
        self._free_base = not config.fixed_base
        self._base_qadr = None
        if self._free_base:
            self._base_qadr = m.jnt_qposadr[m.joint(g1.PELVIS_FREEJOINT).id]
        self.ik = ArmIK(config.ik)
        self._initial_q = np.asarray(self.initial_pose(), dtype=np.float64)
        self._wrist_low = np.array(config.wrist_low)
        self._wrist_high = np.array(config.wrist_high)
        self._vel_lim = np.array(config.base_vel_limits)
        self._waist_lim = g1.WAIST_RPY_LIMITS
        self._state_buf = np.empty(STATE_DIM)
        self._pelvis_T_torso = np.eye(4)
        self._q_inv = np.empty(4)
        self._q_tmp = np.empty(4)
        self._camera = None
        self._camera_episode = None
        self._renderer = None
        self._depth_renderer = None
        self._started = False
        self._done = False
        self.episode_conditions: EpisodeConditions | None = None
        self.episode_meta: dict[str, Any] = {}

    # ---- episode ------------------------------------------------------------------------
    def reset(self, seed: int | None = None, capture_cloud: bool = True, options=None):
        """Start an episode; the same seed gives the same episode (objects, condition, cloud)."""
        mj = self._mj
        m, d = self.model, self.data
        seeds = np.random.SeedSequence(seed).spawn(3)
        cond_rng, task_rng, self._cloud_rng = (np.random.default_rng(s) for s in seeds)
        mj.mj_resetData(m, d)
        if self._free_base:
            d.qpos[self._base_qadr : self._base_qadr + 7] = [0, 0, g1.STANDING_HEIGHT, 1, 0, 0, 0]
        d.qpos[self._qadr] = self._initial_q
        d.ctrl[self._arm_act] = self._initial_q[g1.ARMS]
        self.episode_conditions = sample_conditions(
            self.condition, cond_rng, self.config.conditions
        )
        m.light_diffuse[self._light] = self._light_diffuse0 * self.episode_conditions.light_scale
        self.episode_meta = {
            "seed": seed,
            "condition": self.episode_conditions.to_json(),
            **self.reset_task(task_rng, self.episode_conditions),
        }
        mj.mj_forward(m, d)
        self.ik.reset(d.qpos[self._arm_q])
        self._q_target = self._initial_q.copy()
        if self.leg_controller is not None:
            self.leg_controller.reset(m, d)
        self._step = 0
        self._subgoals = {name: None for name in self.SUBGOALS}
        self._started, self._done = True, False
        self._last_command = self.hold_command()
        obs = self._observe(capture_cloud)
        return obs, self._info(TaskStatus(), clipped=0, warnings=obs.pop("_warnings"))

    def step(self, command, capture_cloud: bool = True):
        """Apply one 23-d command for one 50 Hz step (4 physics substeps)."""
        if not self._started:
            raise EpisodeNotStarted("call reset(seed=...) before step()")
        if self._done:
            raise SimError("the episode has ended; call reset(seed=...) to start another")
        cmd, clipped, bad = self._parse_command(command)
        if bad is not None:
            self._done = True
            status = TaskStatus(failure_reason="bad_command")
            obs = self._observe(capture_cloud)
            warnings = [bad, *obs.pop("_warnings")]
            return obs, 0.0, True, False, self._info(status, clipped, warnings)
        self._last_command = cmd
        self._apply(cmd)
        self._step += 1
        status = self.evaluate()
        for name in status.reached:
            if self._subgoals.get(name, 0) is None:
                self._subgoals[name] = self._step
        ended = status.success and self.config.end_on_success
        terminated = ended or status.failure_reason is not None
        truncated = False
        if not terminated and self._step >= self.max_steps:
            truncated = True
            status.failure_reason = "timeout"
        self._done = terminated or truncated
        obs = self._observe(capture_cloud)
        info = self._info(status, clipped, obs.pop("_warnings"))
        return obs, float(status.success), terminated, truncated, info

    # ---- command ------------------------------------------------------------------------
    def _parse_command(self, command) -> tuple[np.ndarray, int, str | None]:
        try:
            cmd = np.array(command, dtype=np.float64)
        except (TypeError, ValueError):
            return self._last_command, 0, "command is not numeric"
        if cmd.shape != (COMMAND_DIM,):
            return self._last_command, 0, f"command shape must be ({COMMAND_DIM},), got {cmd.shape}"
        if not np.isfinite(cmd).all():
            return self._last_command, 0, "command has NaN or inf entries"
        for sl in (C.LEFT_WRIST_QUAT, C.RIGHT_WRIST_QUAT):
            norm = np.linalg.norm(cmd[sl])
            if norm < 1e-6:
                return self._last_command, 0, "a wrist quaternion has zero norm"
            cmd[sl] /= norm
        raw = cmd.copy()
        cmd[C.HANDS] = np.clip(cmd[C.HANDS], 0.0, 1.0)
        for sl in (C.LEFT_WRIST_POS, C.RIGHT_WRIST_POS):
            cmd[sl] = np.clip(cmd[sl], self._wrist_low, self._wrist_high)
        if self.base_command == "velocity":  # a stance goal is a pose, not clipped
            cmd[C.BASE_VEL] = np.clip(cmd[C.BASE_VEL], -self._vel_lim, self._vel_lim)
        cmd[C.BASE_HEIGHT] = np.clip(cmd[C.BASE_HEIGHT], *self.config.base_height_range)
        cmd[C.TORSO_RPY] = np.clip(cmd[C.TORSO_RPY], -self._waist_lim, self._waist_lim)
        return cmd, int(np.count_nonzero(cmd != raw)), None

    def hold_command(self) -> np.ndarray:
        """The command that holds the current pose: observed wrists, zero velocity (or, with
        stance commands, the pelvis's planar pose as its goal), waist now."""
        state = self.state()
        cmd = np.zeros(COMMAND_DIM)
        if self.base_command == "stance":
            cmd[C.BASE_GOAL] = tf.planar(_body_T(self.data, self._pelvis))
        cmd[C.LEFT_WRIST_POS] = state[State.LEFT_WRIST_POS]
        cmd[C.LEFT_WRIST_QUAT] = state[State.LEFT_WRIST_QUAT]
        cmd[C.RIGHT_WRIST_POS] = state[State.RIGHT_WRIST_POS]
        cmd[C.RIGHT_WRIST_QUAT] = state[State.RIGHT_WRIST_QUAT]
        cmd[C.BASE_HEIGHT] = g1.STANDING_HEIGHT
        q_waist = self.data.qpos[self._qadr[g1.WAIST]]  # yaw, roll, pitch
        cmd[C.TORSO_RPY] = [q_waist[1], q_waist[2], q_waist[0]]
        return cmd

    def _apply(self, cmd: np.ndarray) -> None:
        mj = self._mj
        m, d = self.model, self.data
        world_R_pelvis = d.xmat[self._pelvis].reshape(3, 3)
        pelvis_T_torso = self._pelvis_T_torso
        pelvis_T_torso[:3, :3] = world_R_pelvis.T @ d.xmat[self._torso].reshape(3, 3)
        pelvis_T_torso[:3, 3] = (d.xpos[self._torso] - d.xpos[self._pelvis]) @ world_R_pelvis
        ik_T_pelvis = self.ik.pelvis_T_torso @ tf.inv_T(pelvis_T_torso)
        left = ik_T_pelvis @ tf.make_T(
            cmd[C.LEFT_WRIST_POS], tf.quat_to_mat(cmd[C.LEFT_WRIST_QUAT])
        )
        right = ik_T_pelvis @ tf.make_T(
            cmd[C.RIGHT_WRIST_POS], tf.quat_to_mat(cmd[C.RIGHT_WRIST_QUAT])
        )
        d.ctrl[self._arm_act] = self.ik.solve(left, right)

        roll, pitch, yaw = cmd[C.TORSO_RPY]
        q_target = self._q_target
        q_target[g1.WAIST] = (yaw, roll, pitch)
        if self.leg_controller is not None:
            legs = np.asarray(self.leg_controller.compute(m, d, cmd), dtype=np.float64)
            q_target[: legs.shape[0]] = legs
        tq_target = q_target[g1.TORQUE_JOINTS]
        for _ in range(SUBSTEPS):
            d.ctrl[self._tq_act] = self._pd.torque(
                tq_target, d.qpos[self._tq_q], d.qvel[self._tq_d]
            )
            d.qfrc_applied[self._ff_d] = d.qfrc_bias[self._ff_d]
            mj.mj_step(m, d)

    # ---- observation --------------------------------------------------------------------
    def state(self) -> np.ndarray:
        """The 28-d proprioception (``spec.State``), float32.

        Body b in the pelvis frame: ``p = R_pelvis^T (p_b - p_pelvis)``,
        ``q = conj(q_pelvis) * q_b`` (MuJoCo's unit ``xquat``), sign-canonicalised.
        """
        mj = self._mj
        d = self.data
        out = self._state_buf
        p0 = d.xpos[self._pelvis]
        world_R_pelvis = d.xmat[self._pelvis].reshape(3, 3)
        mj.mju_negQuat(self._q_inv, d.xquat[self._pelvis])
        for body, start in ((self._rwrist, 0), (self._lwrist, 7), (self._torso, 14)):
            out[start : start + 3] = (d.xpos[body] - p0) @ world_R_pelvis
            mj.mju_mulQuat(self._q_tmp, self._q_inv, d.xquat[body])
            out[start + 3 : start + 7] = self._q_tmp if self._q_tmp[0] >= 0 else -self._q_tmp
        out[State.BASE_POS] = p0
        q0 = d.xquat[self._pelvis]
        out[State.BASE_QUAT] = q0 if q0[0] >= 0 else -q0
        return out.astype(np.float32)

    def _observe(self, capture_cloud: bool) -> dict:
        cloud, warnings = (None, [])
        if capture_cloud:
            cloud, warnings = self.capture_cloud()
        return {"point_cloud": cloud, "state": self.state(), "_warnings": warnings}

    def capture_cloud(self) -> tuple[np.ndarray, list[str]]:
        """The egocentric cloud (1024, 3) float32 in the pelvis frame (or, under the
        ``camera`` condition, in the perturbed camera frame) and the camera's warnings."""
        if self._camera is None:
            self._camera = self._make_camera()
        if self._camera_episode is not self.episode_conditions:  # the episode's extrinsics
            self._camera.config = self.camera_config.with_perturbation(
                self.episode_conditions.camera
            )
            self._camera_episode = self.episode_conditions
        points, warnings = self._camera.capture(self.data, self._cloud_rng)
        return np.asarray(points, dtype=np.float32), list(warnings)

    def _make_camera(self):
        from equivdp3.sim.camera import EgocentricCamera

        return EgocentricCamera(self.model, self.camera_config)

    def _info(self, status: TaskStatus, clipped: int, warnings: list[str]) -> dict:
        return {
            "success": bool(status.success),
            "failure_reason": status.failure_reason,
            "subgoals": dict(self._subgoals),
            "step": self._step,
            "clipped": clipped,
            "warnings": warnings,
        }

    # ---- privileged state and rendering -------------------------------------------------
    def privileged(self) -> dict[str, Any]:
        """World poses (4x4, ``world_T_*``) of robot frames and the task's objects."""
        d = self.data
        out = {
            "step": self._step,
            "world_T_pelvis": _body_T(d, self._pelvis),
            "world_T_torso": _body_T(d, self._torso),
            "world_T_left_wrist": _body_T(d, self._lwrist),
            "world_T_right_wrist": _body_T(d, self._rwrist),
            "q_joints": d.qpos[self._qadr].copy(),
            "q_arm_ik": self.ik.q,
        }
        out.update(self.task_privileged())
        return out

    def mirror_robot(self, other: G1Env) -> None:
        """Put this env's robot in ``other``'s configuration (joints, and the base when it
        walks) and leave this scene's objects where they are: a cloud captured now shows the
        robot as it is in ``other`` in front of this scene (the perception probes' donors)."""
        d, o = self.data, other.data
        d.qpos[self._qadr] = o.qpos[other._qadr]
        if self._free_base:
            d.qpos[self._base_qadr : self._base_qadr + 7] = o.qpos[
                other._base_qadr : other._base_qadr + 7
            ]
        self._mj.mj_forward(self.model, d)

    def render(self, camera: str = OVERVIEW_CAMERA) -> np.ndarray:
        """An RGB frame (H, W, 3) uint8 from a scene camera (MUJOCO_GL=egl works headless)."""
        if self._renderer is None:
            height, width = self.config.render_size
            self._renderer = self._mj.Renderer(self.model, height=height, width=width)
        self._renderer.update_scene(self.data, camera=camera)
        return self._renderer.render()

    def head_camera_pose(self) -> tuple[np.ndarray, np.ndarray]:
        """``(pelvis_T_camera, gravity_R_pelvis)`` now: the head camera's link frame in the
        pelvis frame and the pelvis's tilt, what a real robot reads from its waist kinematics
        and its IMU to turn a depth image into the cloud (``perception.cloud_from_depth``)."""
        if self._camera is None:
            self._camera = self._make_camera()
        d = self.data
        world_T_pelvis = _body_T(d, self._pelvis)
        world_T_camera = self._camera.world_T_camera(d)
        world_R_gravity = self._camera.world_R_gravity(d)
        return tf.inv_T(world_T_pelvis) @ world_T_camera, world_R_gravity.T @ world_T_pelvis[:3, :3]

    def render_depth(self) -> np.ndarray:
        """The head camera's depth image (H, W) float32 metres from MuJoCo's renderer (the
        ray grid's pixels and the geom groups the rays see), 0 where nothing lies within
        [min_range, max_range], as a RealSense reports no return. The cloud's ``camera``
        perturbation and depth noise are not applied: this is the ideal sensor."""
        cfg = self.camera_config
        if self._depth_renderer is None:
            self._depth_renderer = self._mj.Renderer(self.model, height=cfg.height, width=cfg.width)
            self._depth_renderer.enable_depth_rendering()
            self._depth_option = self._mj.MjvOption()
            self._depth_option.geomgroup[:] = 0
            self._depth_option.geomgroup[list(cfg.geomgroups)] = 1
        self._depth_renderer.update_scene(
            self.data, camera=HEAD_CAMERA, scene_option=self._depth_option
        )
        depth = np.asarray(self._depth_renderer.render(), dtype=np.float32)
        depth[(depth < cfg.min_range) | (depth > cfg.max_range)] = 0.0
        return depth

    def close(self) -> None:
        for name in ("_renderer", "_depth_renderer"):
            renderer = getattr(self, name)
            if renderer is not None:
                renderer.close()
                setattr(self, name, None)

    @property
    def control_dt(self) -> float:
        return PHYSICS_DT * SUBSTEPS
