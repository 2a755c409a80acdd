"""What both tasks share: a light box to move into an open bin, judged as IsaacLab Arena does.

Success: the box centre inside the bin's inner footprint, touching the bin (total normal
force above ``success_force``) and slower than ``success_speed``. The box start pose is drawn
per episode from the task config's ranges (``box_x``, ``box_y``, ``box_yaw``; under the OOD
condition ``|yaw|`` from ``box_yaw_ood``, beyond the training range) and its mass from
``box_mass``.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from equivdp3 import geometry as tf
from equivdp3.sim import scene
from equivdp3.sim.conditions import EpisodeConditions
from equivdp3.sim.env import EnvConfig, G1Env
from equivdp3.sim.exceptions import InvalidConfig

RANGES = ("box_mass", "box_x", "box_y", "box_yaw", "box_yaw_ood")
HELD_CLEARANCE = 0.02  # box centre this far above its start height: off its support


def check_box_ranges(config) -> None:
    """Validate the box ranges every box-in-bin task config carries."""
    name = type(config).__name__
    for field in RANGES:
        lo, hi = getattr(config, field)
        if lo > hi:
            raise InvalidConfig(f"{name}.{field} must be (lo, hi), got {(lo, hi)}")
    if config.box_mass[0] <= 0:
        raise InvalidConfig(f"{name}.box_mass must be positive, got {config.box_mass}")
    if config.box_yaw_ood[0] < max(abs(config.box_yaw[0]), abs(config.box_yaw[1])):
        raise InvalidConfig(
            f"{name}.box_yaw_ood {config.box_yaw_ood} must lie beyond the training range "
            f"{config.box_yaw}"
        )
    for field in ("success_force", "success_speed"):
        if getattr(config, field) <= 0:
            raise InvalidConfig(f"{name}.{field} must be > 0, got {getattr(config, field)}")


class BoxInBinEnv(G1Env):
    """A G1Env whose scene holds ``scene.add_box`` and ``scene.add_bin``; subclasses set
    ``task_config`` before calling ``super().__init__`` and call ``_bind_box_and_bin`` after."""

    def _bind_box_and_bin(self) -> None:
        m = self.model
        self._box = m.body(scene.BOX_BODY).id
        self._box_geom = m.geom(scene.BOX_GEOM).id
        self._box_qadr = m.jnt_qposadr[m.joint("box_freejoint").id]
        self._box_dadr = m.jnt_dofadr[m.joint("box_freejoint").id]
        self._bin = m.body(scene.BIN_BODY).id
        self._bin_geoms = np.array([g for g in range(m.ngeom) if m.geom_bodyid[g] == self._bin])
        self._mass0 = m.body_mass[self._box]
        self._inertia0 = m.body_inertia[self._box].copy()
        self._force = np.zeros(6)

    def _place_box(self, rng: np.random.Generator, conditions: EpisodeConditions, z: float):
        """Draw the episode's box pose and mass (in this order, so seeds keep their scenes)."""
        c = self.task_config
        m, d = self.model, self.data
        x = rng.uniform(*c.box_x)
        y = rng.uniform(*c.box_y)
        yaw_id = rng.uniform(*c.box_yaw)
        yaw_ood = rng.choice([-1.0, 1.0]) * rng.uniform(*c.box_yaw_ood)
        yaw = float(yaw_ood if conditions.object_out_of_range else yaw_id)
        mass = float(rng.uniform(*c.box_mass))
        m.body_mass[self._box] = mass
        m.body_inertia[self._box] = self._inertia0 * (mass / self._mass0)
        d.qpos[self._box_qadr : self._box_qadr + 7] = [
            x,
            y,
            z,
            np.cos(yaw / 2),
            0,
            0,
            np.sin(yaw / 2),
        ]
        return {"box_start": [float(x), float(y), float(z), yaw], "box_mass": mass}

    def _box_bin_force(self) -> float:
        """Total normal force between the box and any bin geom (N)."""
        d = self.data
        ncon = d.ncon
        if ncon == 0:
            return 0.0
        g1_, g2_ = d.contact.geom1[:ncon], d.contact.geom2[:ncon]
        box = (g1_ == self._box_geom) | (g2_ == self._box_geom)
        other = np.where(g1_ == self._box_geom, g2_, g1_)
        total = 0.0
        for i in np.nonzero(box & np.isin(other, self._bin_geoms))[0]:
            self._mj.mj_contactForce(self.model, d, int(i), self._force)
            total += abs(self._force[0])
        return total

    LIFT_SUBGOAL = "pick"  # the subgoal that says the box was lifted (Task 1: sg2)

    def end_stage(self, info: dict) -> str:
        """Where an episode ended, one of ``records.END_STAGES``, from its last ``info`` and
        the box's pose now: what a failure taxonomy counts."""
        if info.get("success"):
            return "placed"
        if info.get("failure_reason") == "fell":
            return "fell"
        if info.get("subgoals", {}).get(self.LIFT_SUBGOAL) is None:
            return "never_lifted"
        if self.box_in_bin_footprint():
            return "held_over_bin"
        if info.get("failure_reason") == "box_dropped":
            return "dropped"
        if self.data.xpos[self._box, 2] > self._box_start_z + HELD_CLEARANCE:
            return "held_short_of_bin"
        return "missed_bin"

    def box_in_bin_footprint(self) -> bool:
        c = self.task_config
        world_T_bin = tf.make_T(self.data.xpos[self._bin], self.data.xmat[self._bin].reshape(3, 3))
        local = tf.inv_T(world_T_bin) @ np.append(self.data.xpos[self._box], 1.0)
        return bool(abs(local[0]) < c.bin_inner_xy[0] / 2 and abs(local[1]) < c.bin_inner_xy[1] / 2)

    def box_placed(self) -> bool:
        """Arena's success: in the bin's footprint, touching it, and (nearly) at rest."""
        c = self.task_config
        speed = float(np.linalg.norm(self.data.qvel[self._box_dadr : self._box_dadr + 3]))
        return (
            speed < c.success_speed
            and self.box_in_bin_footprint()
            and self._box_bin_force() > c.success_force
        )

    def _box_bin_privileged(self, reference_yaw: float) -> dict:
        """World poses of the box and bin for experts. ``world_T_box_upright`` is the
        gravity-aligned box frame; the box is symmetric under a half turn, so its heading is
        taken within a quarter turn of ``reference_yaw``: the squeezed (y) faces stay the
        robot's left and right."""
        c = self.task_config
        d = self.data
        world_R_box = d.xmat[self._box].reshape(3, 3)
        offset = (tf.yaw_of(world_R_box) - reference_yaw + np.pi / 2) % np.pi - np.pi / 2
        return {
            "world_T_box": tf.make_T(d.xpos[self._box], world_R_box),
            "world_T_box_upright": tf.make_T(d.xpos[self._box], tf.rot_z(reference_yaw + offset)),
            "world_T_bin": tf.make_T(d.xpos[self._bin], d.xmat[self._bin].reshape(3, 3)),
            "box_velocity": d.qvel[self._box_dadr : self._box_dadr + 6].copy(),
            "box_size": np.array(c.box_size),
            "bin_inner_size": np.array([*c.bin_inner_xy, c.bin_wall_height]),
            "box_start_z": self._box_start_z,
        }


def make_task_env(env_cls, config_cls, condition: str, options: dict):
    """Build ``env_cls(config_cls(...))`` for ``sim.make``: ``options`` override the task
    config's fields, EnvConfig fields (``max_steps``, ``contact``, ``ik``, ...) its ``env``."""
    env_fields = {f.name for f in dataclasses.fields(EnvConfig)}
    env_options = {k: options.pop(k) for k in list(options) if k in env_fields}
    known = {f.name for f in dataclasses.fields(config_cls)}
    unknown = set(options) - known
    if unknown:
        raise InvalidConfig(
            f"unknown {env_cls.task} options {sorted(unknown)}; known: {sorted(known | env_fields)}"
        )
    env_config = dataclasses.replace(config_cls().env, **env_options)
    return env_cls(config_cls(env=env_config, **options), condition=condition)
