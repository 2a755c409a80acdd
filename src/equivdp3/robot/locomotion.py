"""The frozen RL locomotion policy driving the G1's legs and waist in MuJoCo.

The policy is an ONNX actor (``holosoma-inference``, PPO or FastSAC) trained in simulation; it is
queried at 50 Hz and never trained here. Its contract (docs/reference.md, "Locomotion policy
contract" and "Carrying while walking"):

* observation ``actor_obs`` [1, 100], terms in alphabetical order::

      actions (29, its own last raw output) | base_ang_vel (3, pelvis frame, x0.25)
      | command_ang_vel (1) | command_lin_vel (2, pelvis frame) | cos_phase (2)
      | dof_pos (29, q - q_default) | dof_vel (29, x0.05) | projected_gravity (3)
      | sin_phase (2)

* gait clock: phase [left, right] starts at [0, pi] and advances 2 pi dt / T (T = 1 s); it is
  frozen at [pi, pi] while |v_xy| < 0.01 and |w_z| < 0.01 (standing);
* action: ``q_target = q_default + 0.25 a`` for the 29 joints in ``dof_names`` order, tracked by
  ``tau = kp (q_target - q) - kd qd`` at 200 Hz, clipped to the effort limits.

Loco-manipulation changes two things (docs/reference.md, "Carrying while walking"): the arms
belong to the IK and their servos, so the policy is fed the *default* arm joint values
(q - q_default = 0, qd = 0) instead of the real ones (the real ones make it drift while standing
and under-walk); and only the legs and waist receive the policy's torques. Gains, joint names
and command ranges are read from the ONNX metadata; the default posture is not in the metadata
and comes from the training configuration.
"""

from __future__ import annotations

import json
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Literal

import numpy as np

from equivdp3.geometry import quat_to_mat
from equivdp3.robot import g1
from equivdp3.robot.exceptions import LocomotionConfigError, LocomotionPolicyError
from equivdp3.spec import CONTROL_HZ, PHYSICS_DT, SUBSTEPS

OBS_DIM = 100
NUM_DOF = 29

# Default posture the policy was trained around (docs/reference.md, "Locomotion policy
# contract"), by joint-name suffix.
DEFAULT_JOINT_POS = {
    "hip_pitch_joint": -0.312,
    "hip_roll_joint": 0.0,
    "hip_yaw_joint": 0.0,
    "knee_joint": 0.669,
    "ankle_pitch_joint": -0.363,
    "ankle_roll_joint": 0.0,
    "waist_yaw_joint": 0.0,
    "waist_roll_joint": 0.0,
    "waist_pitch_joint": 0.0,
    "left_shoulder_pitch_joint": 0.2,
    "left_shoulder_roll_joint": 0.2,
    "right_shoulder_pitch_joint": 0.2,
    "right_shoulder_roll_joint": -0.2,
    "shoulder_yaw_joint": 0.0,
    "elbow_joint": 0.6,
    "wrist_roll_joint": 0.0,
    "wrist_pitch_joint": 0.0,
    "wrist_yaw_joint": 0.0,
}

WAIST_JOINTS = ("waist_yaw_joint", "waist_roll_joint", "waist_pitch_joint")


def default_joint_pos(name: str) -> float:
    """The trained default angle of one joint (the longest matching suffix wins)."""
    matches = [k for k in DEFAULT_JOINT_POS if name.endswith(k)]
    if not matches:
        raise LocomotionPolicyError(
            f"no trained default angle for joint {name!r}; expected one of the G1 29-DoF joints"
        )
    return DEFAULT_JOINT_POS[max(matches, key=len)]


def is_leg_or_waist(name: str) -> bool:
    return any(k in name for k in ("hip", "knee", "ankle", "waist"))


@dataclass(frozen=True)
class LocomotionPolicyMeta:
    """What the ONNX file says about itself: joint order, PD gains, command ranges (+-limits)."""

    dof_names: tuple[str, ...]
    kp: np.ndarray
    kd: np.ndarray
    lin_vel_x: tuple[float, float]
    lin_vel_y: tuple[float, float]
    ang_vel_yaw: tuple[float, float]

    @classmethod
    def from_metadata(cls, meta: dict[str, str], source: str) -> LocomotionPolicyMeta:
        try:
            dof_names = tuple(json.loads(meta["dof_names"]))
            kp = np.asarray(json.loads(meta["kp"]), dtype=np.float64)
            kd = np.asarray(json.loads(meta["kd"]), dtype=np.float64)
            ranges = json.loads(meta["command_ranges"])
            out = cls(
                dof_names=dof_names,
                kp=kp,
                kd=kd,
                lin_vel_x=tuple(ranges["lin_vel_x"]),
                lin_vel_y=tuple(ranges["lin_vel_y"]),
                ang_vel_yaw=tuple(ranges["ang_vel_yaw"]),
            )
        except (KeyError, json.JSONDecodeError, TypeError) as exc:
            raise LocomotionPolicyError(
                f"{source}: ONNX metadata must carry JSON dof_names, kp, kd and command_ranges "
                f"(lin_vel_x, lin_vel_y, ang_vel_yaw); reading it failed with {exc!r}"
            ) from exc
        if not (len(dof_names) == len(kp) == len(kd) == NUM_DOF):
            raise LocomotionPolicyError(
                f"{source}: expected {NUM_DOF} dof_names/kp/kd, got "
                f"{len(dof_names)}/{len(kp)}/{len(kd)}"
            )
        return out

    @property
    def command_low(self) -> np.ndarray:
        return np.array([self.lin_vel_x[0], self.lin_vel_y[0], self.ang_vel_yaw[0]])

    @property
    def command_high(self) -> np.ndarray:
        return np.array([self.lin_vel_x[1], self.lin_vel_y[1], self.ang_vel_yaw[1]])


class OnnxLocomotionPolicy:
    """One ONNX actor on the CPU, single-threaded (the sim loop owns the other core)."""

    def __init__(self, path: str | Path):
        import onnxruntime as ort

        path = Path(path)
        if not path.exists():
            raise LocomotionPolicyError(f"no ONNX locomotion policy at {path}")
        options = ort.SessionOptions()
        options.intra_op_num_threads = 1
        options.inter_op_num_threads = 1
        self._session = ort.InferenceSession(
            str(path), sess_options=options, providers=["CPUExecutionProvider"]
        )
        inputs, outputs = self._session.get_inputs(), self._session.get_outputs()
        if len(inputs) != 1 or list(inputs[0].shape) != [1, OBS_DIM]:
            raise LocomotionPolicyError(
                f"{path.name}: expected one input of shape [1, {OBS_DIM}], "
                f"got {[(i.name, i.shape) for i in inputs]}"
            )
        if list(outputs[0].shape) != [1, NUM_DOF]:
            raise LocomotionPolicyError(
                f"{path.name}: expected an output of shape [1, {NUM_DOF}], got {outputs[0].shape}"
            )
        self._input = inputs[0].name
        self._output = outputs[0].name
        self.meta = LocomotionPolicyMeta.from_metadata(
            self._session.get_modelmeta().custom_metadata_map, path.name
        )

    @classmethod
    def from_assets(cls, name: str = "ppo") -> OnnxLocomotionPolicy:
        from equivdp3.robot.assets import g1_assets

        policies = g1_assets().loco_policies
        if name not in policies:
            raise LocomotionConfigError(
                f"unknown locomotion policy {name!r}; expected one of {sorted(policies)}"
            )
        return cls(policies[name])

    def __call__(self, obs: np.ndarray) -> np.ndarray:
        obs = np.asarray(obs, dtype=np.float32).reshape(1, OBS_DIM)
        return self._session.run([self._output], {self._input: obs})[0][0].astype(np.float64)


@cache
def trained_gains(name: str = "ppo") -> tuple[np.ndarray, np.ndarray]:
    """The joint PD gains (kp, kd) the named policy was trained with, from its ONNX metadata,
    in ``g1.JOINTS`` order: the env's joint PD uses them on a fixed base too."""
    meta = OnnxLocomotionPolicy.from_assets(name).meta
    index = [meta.dof_names.index(n) for n in g1.JOINTS]
    return meta.kp[index].copy(), meta.kd[index].copy()


@dataclass(frozen=True)
class LocomotionConfig:
    """How the policy is wired to the robot.

    ``torque_joints``: "legs_waist" (loco-manipulation: an arm controller owns the arms) or
    "all" (the policy's native set-up: its arm outputs are tracked by the same torque PD).
    ``arm_observation``: "default" feeds the policy the trained default arm posture (needed when
    the arms do something else; docs/reference.md, "Carrying while walking"), "measured" the
    real arm joints.
    ``torso_limits``: |roll|, |pitch|, |yaw| (rad) allowed for the torso command, which offsets
    the waist targets; (0, 0, 0) ignores the torso command.
    """

    policy: str = "ppo"
    torque_joints: Literal["legs_waist", "all"] = "legs_waist"
    arm_observation: Literal["default", "measured"] = "default"
    action_scale: float = 0.25
    ang_vel_scale: float = 0.25
    dof_vel_scale: float = 0.05
    gait_period_s: float = 1.0
    stand_threshold: float = 0.01
    torso_limits: tuple[float, float, float] = (0.0, 0.0, 0.0)
    fall_height: float = 0.5
    fall_tilt_deg: float = 60.0
    control_dt: float = 1.0 / CONTROL_HZ
    physics_dt: float = PHYSICS_DT
    substeps: int = SUBSTEPS

    def __post_init__(self):
        if self.torque_joints not in ("legs_waist", "all"):
            raise LocomotionConfigError(
                f"torque_joints must be 'legs_waist' or 'all', got {self.torque_joints!r}"
            )
        if self.arm_observation not in ("default", "measured"):
            raise LocomotionConfigError(
                f"arm_observation must be 'default' or 'measured', got {self.arm_observation!r}"
            )
        joint_range = (0.52, 0.52, 2.618)  # waist roll, pitch, yaw joint limits (rad)
        if len(self.torso_limits) != 3 or any(
            not 0 <= v <= r for v, r in zip(self.torso_limits, joint_range, strict=True)
        ):
            raise LocomotionConfigError(
                f"torso_limits must be (roll, pitch, yaw) within [0, {joint_range}] rad (the "
                f"waist joint ranges), got {self.torso_limits!r}"
            )
        if abs(self.physics_dt * self.substeps - self.control_dt) > 1e-9:
            raise LocomotionConfigError(
                f"physics_dt * substeps must equal control_dt: {self.physics_dt} * "
                f"{self.substeps} != {self.control_dt}"
            )
        for name in ("action_scale", "gait_period_s", "fall_height", "fall_tilt_deg"):
            if getattr(self, name) <= 0:
                raise LocomotionConfigError(f"{name} must be > 0, got {getattr(self, name)}")


class GaitClock:
    """Two-leg gait phase: phi <- phi + 2 pi dt / T while walking, pinned to [pi, pi] standing."""

    START = np.array([0.0, np.pi])
    STAND = np.array([np.pi, np.pi])

    def __init__(self, period_s: float, dt: float):
        self._step = 2.0 * np.pi * dt / period_s
        self.reset()

    def reset(self) -> None:
        self.phase = self.STAND.copy()
        self.walking = False

    def advance(self, walking: bool) -> np.ndarray:
        if not walking:
            self.phase = self.STAND.copy()
        elif not self.walking:
            self.phase = self.START.copy()
        else:
            self.phase = np.mod(self.phase + self._step, 2.0 * np.pi)
        self.walking = walking
        return self.phase


@dataclass
class LegCommand:
    """The part of the 23-d command the legs consume, after clipping."""

    base_vel: np.ndarray = field(default_factory=lambda: np.zeros(3))  # vx, vy, wz
    base_height: float | None = None  # accepted and recorded, not acted on
    torso_rpy: np.ndarray = field(default_factory=lambda: np.zeros(3))


class LocomotionController:
    """Drives the G1's legs and waist with the frozen locomotion policy.

    Implements the env's leg-controller protocol (``sim.env.LegController``): ``reset(model,
    data)`` at episode start and ``compute(model, data, command)`` once per 50 Hz control step,
    returning position targets for the 15 leg + waist joints (``g1.JOINTS`` order) that the env
    tracks with torque PD at 200 Hz. From the 23-d command it consumes ``[16:19]`` (vx, vy, wz,
    clipped to the policy's command range), ``[20:23]`` (torso roll, pitch, yaw: offsets of the
    waist targets within ``config.torso_limits``) and records ``[19]`` (base height: the policy
    has no height input, so it is accepted and not acted on).

    Without the env (tests, benchmarks), ``step_targets(data, base_vel)`` plus ``apply(data)``
    per physics substep run the same loop with the policy's own ONNX gains.
    """

    def __init__(self, config: LocomotionConfig | None = None, policy=None):

        self.config = config or LocomotionConfig()
        self.policy = policy or OnnxLocomotionPolicy.from_assets(self.config.policy)
        meta = self.policy.meta
        self.meta = meta
        self.q_default = np.array([default_joint_pos(n) for n in meta.dof_names])
        self.is_arm = np.array([not is_leg_or_waist(n) for n in meta.dof_names])
        self.num_returned = int(np.count_nonzero(~self.is_arm))
        if not np.all(~self.is_arm[: self.num_returned]):
            raise LocomotionPolicyError(
                f"expected the policy's dof_names to list legs and waist before the arms, got "
                f"{meta.dof_names}"
            )
        self.waist_idx = np.array([meta.dof_names.index(n) for n in WAIST_JOINTS])  # y, r, p
        all_joints = self.config.torque_joints == "all"
        self.driven = np.arange(NUM_DOF) if all_joints else np.flatnonzero(~self.is_arm)
        self._pd_gains = (meta.kp[self.driven], meta.kd[self.driven])
        self.clock = GaitClock(self.config.gait_period_s, self.config.control_dt)
        self._model_id: int | None = None
        self.base_height: float | None = None
        self._clear()

    # ------------------------------------------------------------------ binding
    def _bind(self, model) -> None:
        """Index arrays for this model, computed once (docs/reference.md, "Simulation speed")."""
        import mujoco

        from equivdp3.robot.pd import JointPD

        if self._model_id == id(model):
            return
        if abs(model.opt.timestep - self.config.physics_dt) > 1e-12:
            raise LocomotionConfigError(
                f"the model's timestep is {model.opt.timestep}, the policy runs at "
                f"physics_dt {self.config.physics_dt}; set model.opt.timestep"
            )
        jid = []
        for name in self.meta.dof_names:
            j = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
            if j < 0:
                raise LocomotionPolicyError(f"the model has no joint {name!r} the policy drives")
            jid.append(j)
        base = _root_free_joint(model, int(model.jnt_bodyid[jid[0]]))
        self.base_qadr = int(model.jnt_qposadr[base])
        self.base_dadr = int(model.jnt_dofadr[base])
        self.qpos_adr = model.jnt_qposadr[jid].astype(int)
        self.dof_adr = model.jnt_dofadr[jid].astype(int)
        act = []
        for i in self.driven:
            a = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_ACTUATOR, self.meta.dof_names[i])
            if a < 0 or model.actuator_biastype[a] != mujoco.mjtBias.mjBIAS_NONE:
                raise LocomotionPolicyError(
                    f"expected a torque motor named {self.meta.dof_names[i]!r}; the policy's "
                    "joints need one plain motor each"
                )
            act.append(a)
        self.actuator_ids = np.asarray(act, dtype=int)
        self._pd = JointPD(*self._pd_gains, model.actuator_ctrlrange[self.actuator_ids, 1])
        self._model_id = id(model)

    # ------------------------------------------------------------------ state
    def _clear(self) -> None:
        self.last_action = np.zeros(NUM_DOF)
        self.q_target = self.q_default.copy()
        self.command = LegCommand()
        self.clipped: list[str] = []
        self.clock.reset()

    def reset(self, model, data) -> None:
        """Start an episode: zero last action, gait clock standing, command hold."""
        self._bind(model)
        self._clear()

    def set_command(
        self,
        base_vel: np.ndarray,
        base_height: float | None = None,
        torso_rpy: np.ndarray | None = None,
    ) -> list[str]:
        """Clip (vx, vy, wz) to the policy's command range; returns the names clipped."""
        base_vel = np.asarray(base_vel, dtype=np.float64).reshape(3)
        if not np.all(np.isfinite(base_vel)):
            raise LocomotionConfigError(f"base velocity command must be finite, got {base_vel}")
        clipped_vel = np.clip(base_vel, self.meta.command_low, self.meta.command_high)
        names = [
            n for n, a, b in zip(("vx", "vy", "wz"), base_vel, clipped_vel, strict=True) if a != b
        ]
        limits = np.asarray(self.config.torso_limits)
        rpy = np.zeros(3) if torso_rpy is None else np.asarray(torso_rpy, dtype=np.float64)
        rpy_clipped = np.clip(rpy, -limits, limits)
        if np.any(limits > 0):
            axes = ("torso_roll", "torso_pitch", "torso_yaw")
            names += [n for n, a, b in zip(axes, rpy, rpy_clipped, strict=True) if a != b]
        self.command = LegCommand(clipped_vel, base_height, rpy_clipped)
        self.base_height = base_height
        self.clipped = names
        return names

    # ------------------------------------------------------------ observation
    def observation(self, data) -> np.ndarray:
        """The 100-d actor observation from the current MuJoCo state (alphabetical terms)."""
        q = data.qpos[self.qpos_adr] - self.q_default
        qd = data.qvel[self.dof_adr].copy()
        if self.config.arm_observation == "default":
            q[self.is_arm] = 0.0
            qd[self.is_arm] = 0.0
        b = self.base_qadr
        world_R_pelvis = quat_to_mat(data.qpos[b + 3 : b + 7])
        gravity_pelvis = world_R_pelvis.T @ np.array([0.0, 0.0, -1.0])
        ang_vel_pelvis = data.qvel[self.base_dadr + 3 : self.base_dadr + 6]  # body frame
        v = self.command.base_vel
        phase = self.clock.phase
        return np.concatenate(
            [
                self.last_action,
                ang_vel_pelvis * self.config.ang_vel_scale,
                v[2:3],
                v[0:2],
                np.cos(phase),
                q,
                qd * self.config.dof_vel_scale,
                gravity_pelvis,
                np.sin(phase),
            ]
        )

    def walking(self) -> bool:
        v = self.command.base_vel
        thr = self.config.stand_threshold
        return bool(np.hypot(v[0], v[1]) >= thr or abs(v[2]) >= thr)

    # ---------------------------------------------------------------- control
    def update(self, data) -> np.ndarray:
        """One 50 Hz policy step: advance the gait clock, query the policy, set q_target (29)."""
        self.clock.advance(self.walking())
        action = self.policy(self.observation(data))
        self.last_action = action
        q_target = self.q_default + self.config.action_scale * action
        if np.any(np.asarray(self.config.torso_limits) > 0):
            yaw, roll, pitch = self.waist_idx
            r, p, y = self.command.torso_rpy
            q_target[[roll, pitch, yaw]] += (r, p, y)
        self.q_target = q_target
        return q_target

    def compute(self, model, data, command: np.ndarray) -> np.ndarray:
        """The env hook: 23-d command in, 15 leg + waist position targets out."""
        from equivdp3.spec import Command

        self._bind(model)
        command = np.asarray(command, dtype=np.float64)
        self.set_command(
            command[Command.BASE_VEL],
            float(command[Command.BASE_HEIGHT][0]),
            command[Command.TORSO_RPY],
        )
        return self.update(data)[: self.num_returned].copy()

    def step_targets(self, model, data, base_vel) -> np.ndarray:
        """Stand-alone use: set (vx, vy, wz), run one policy step; returns q_target (29)."""
        self._bind(model)
        self.set_command(base_vel)
        return self.update(data)

    def apply(self, data) -> None:
        """Stand-alone use: this substep's PD torques into the driven joints' motors."""
        i = self.driven
        q, qd = data.qpos[self.qpos_adr[i]], data.qvel[self.dof_adr[i]]
        data.ctrl[self.actuator_ids] = self._pd.torque(self.q_target[i], q, qd)

    def init_posture(self, model, data, pelvis_xy=(0.0, 0.0), yaw: float = 0.0) -> None:
        """Stand-alone use: default posture, at rest, feet on the floor (z = 0)."""
        self._bind(model)
        data.qvel[:] = 0.0
        data.qpos[self.qpos_adr] = self.q_default
        stand_on_floor(model, data, self.base_qadr, pelvis_xy, yaw)
        self._clear()

    def fallen(self, data, floor_z: float = 0.0) -> bool:
        b = self.base_qadr
        return fall_check(data.qpos[b : b + 7], self.config, floor_z)


def stand_on_floor(model, data, base_qadr: int, pelvis_xy, yaw: float = 0.0) -> None:
    """Put the pelvis at ``pelvis_xy`` with heading ``yaw``, upright, at the height where the
    lowest foot collision point touches the floor (z = 0) for the current joint angles."""
    import mujoco

    b = base_qadr
    data.qpos[b : b + 3] = (*pelvis_xy, 1.0)
    data.qpos[b + 3 : b + 7] = [np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
    mujoco.mj_kinematics(model, data)
    data.qpos[b + 2] -= _lowest_foot_z(model, data)
    mujoco.mj_forward(model, data)


def _root_free_joint(model, body: int) -> int:
    """The free joint of the nearest ancestor of ``body`` that has one (the pelvis)."""
    import mujoco

    while body > 0:
        for j in range(model.body_jntadr[body], model.body_jntadr[body] + model.body_jntnum[body]):
            if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE:
                return j
        body = int(model.body_parentid[body])
    raise LocomotionPolicyError(
        "the locomotion policy needs a free-floating pelvis; the model's legs hang from a fixed "
        "base (build the scene with fixed_base=False)"
    )


def _lowest_foot_z(model, data) -> float:
    """Lowest point of the foot collision geoms (capsules or spheres named '*foot*')."""
    import mujoco

    lowest = np.inf
    for g in range(model.ngeom):
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or ""
        if "foot" not in name or model.geom_group[g] != 3:
            continue
        radius = model.geom_size[g, 0]
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_CAPSULE:
            half = model.geom_size[g, 1] * abs(data.geom_xmat[g].reshape(3, 3)[2, 2])
        else:
            half = 0.0
        lowest = min(lowest, data.geom_xpos[g, 2] - half - radius)
    if not np.isfinite(lowest):
        raise LocomotionPolicyError("the model has no foot collision geoms ('*foot*', group 3)")
    return float(lowest)


def fall_check(pelvis_pose: np.ndarray, config: LocomotionConfig, floor_z: float = 0.0) -> bool:
    """True when the pelvis is below ``fall_height`` above the floor or tilted beyond the limit.

    ``pelvis_pose`` = (x, y, z, qw, qx, qy, qz) in the world; tilt = angle between the pelvis
    z axis and world z, cos(tilt) = R[2, 2].
    """
    world_R_pelvis = quat_to_mat(np.asarray(pelvis_pose[3:7], dtype=np.float64))
    tilt = np.degrees(np.arccos(np.clip(world_R_pelvis[2, 2], -1.0, 1.0)))
    return bool(pelvis_pose[2] - floor_z < config.fall_height or tilt > config.fall_tilt_deg)
