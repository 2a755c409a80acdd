"""Task 2: fixed-base bimanual pick-and-place (re-creating the paper's G1 pick-and-place).

The pelvis is fixed at standing height; a light box (0.3-0.5 kg) stands on a table in front,
an open bin stands on the table to the robot's right. The robot squeezes the box between its
palm capsules (a friction grasp, no weld), lifts it, carries it over the bin and lowers it in.

Success (as IsaacLab Arena defines it): the box centre inside the bin's inner footprint, in
contact with the bin (normal force > 0.5 N) and slower than 0.1 m/s. Failures: the box
dropped (below the table top), timeout. Subgoals: ``pick`` (box more than 0.05 m above its
start height), ``place`` (success).

Geometry (world frame = pelvis frame at reset, the pelvis at z = 0.793) was chosen from IK
reachability with level wrists: at x about 0.2 m the hands reach y in [-0.39, 0.39] for
z in [0.13, 0.25] above the pelvis. The box is tall (0.24 m) so the palms grasp it 0.13 m
above the pelvis, the bin's walls are low (0.035 m) so the right palm, beside the box, clears
them, and the box is lowered into the bin at the height it was picked from. The arms start
raised above the table (``ready_left_wrist``); the waist is stiffened (``waist_gains``).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from equivdp3.robot import g1
from equivdp3.sim import scene
from equivdp3.sim import transforms as tf
from equivdp3.sim.conditions import EpisodeConditions
from equivdp3.sim.env import EnvConfig, G1Env, TaskStatus
from equivdp3.sim.exceptions import InvalidConfig


@dataclass(frozen=True)
class PickPlaceConfig:
    """Scene and randomisation ranges (metres, radians, kilograms)."""

    env: EnvConfig = field(
        default_factory=lambda: EnvConfig(max_steps=500, fixed_base=True, waist_gains=(400.0, 15.0))
    )
    table_height: float = 0.80
    table_center_xy: tuple[float, float] = (0.45, 0.0)  # front edge at x 0.15
    table_size_xy: tuple[float, float] = (0.6, 1.2)
    box_size: tuple[float, float, float] = (0.16, 0.20, 0.24)  # y is the squeezed side
    box_mass: tuple[float, float] = (0.3, 0.5)
    box_x: tuple[float, float] = (0.265, 0.29)
    box_y: tuple[float, float] = (0.14, 0.17)
    box_yaw: tuple[float, float] = (-0.26, 0.26)  # training range (about +-15 deg)
    box_yaw_ood: tuple[float, float] = (0.30, 0.50)  # |yaw| beyond training (17-29 deg)
    bin_xy: tuple[float, float] = (0.28, -0.18)  # back wall just on the table
    bin_inner_xy: tuple[float, float] = (0.22, 0.30)
    bin_wall_height: float = 0.035
    bin_wall_thickness: float = 0.015
    success_force: float = 0.5  # N
    success_speed: float = 0.1  # m/s
    pick_height: float = 0.05  # m above the start height
    # the episode starts with both wrists level at this pelvis-frame point (left; right
    # mirrored), above the table: the default pose's hands would sit in the table's edge
    ready_left_wrist: tuple[float, float, float] = (0.08, 0.28, 0.34)  # above the box top

    def __post_init__(self) -> None:
        for name in ("box_mass", "box_x", "box_y", "box_yaw", "box_yaw_ood"):
            lo, hi = getattr(self, name)
            if lo > hi:
                raise InvalidConfig(f"PickPlaceConfig.{name} must be (lo, hi), got {(lo, hi)}")
        if self.box_mass[0] <= 0:
            raise InvalidConfig(f"box_mass must be positive, got {self.box_mass}")
        if not self.env.fixed_base:
            raise InvalidConfig("Task 2 is fixed-base: env.fixed_base must be True")
        if self.box_yaw_ood[0] < max(abs(self.box_yaw[0]), abs(self.box_yaw[1])):
            raise InvalidConfig(
                f"box_yaw_ood {self.box_yaw_ood} must lie beyond the training range {self.box_yaw}"
            )


class PickPlaceEnv(G1Env):
    """``equivdp3.sim.make("pick_place", condition=...)``."""

    task = "pick_place"
    SUBGOALS = ("pick", "place")

    def __init__(self, config: PickPlaceConfig | None = None, condition: str = "id") -> None:
        self.task_config = config or PickPlaceConfig()
        super().__init__(self.task_config.env, condition)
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

    def initial_pose(self) -> np.ndarray:
        """The default pose with the arms at the ready wrist targets (100 IK iterations)."""
        left = tf.make_T(self.task_config.ready_left_wrist, np.eye(3))
        right = tf.make_T(np.multiply(self.task_config.ready_left_wrist, (1, -1, 1)), np.eye(3))
        self.ik.reset(g1.DEFAULT_POSE[g1.ARMS])
        for _ in range(100):
            q_arm = self.ik.solve(left, right)
        q = g1.DEFAULT_POSE.copy()
        q[g1.ARMS] = q_arm
        return q

    def build_scene(self, spec) -> None:
        c = self.task_config
        scene.add_table(
            spec, center_xy=c.table_center_xy, size_xy=c.table_size_xy, height=c.table_height
        )
        scene.add_box(spec, size=c.box_size, mass=float(np.mean(c.box_mass)), contact=c.env.contact)
        scene.add_bin(
            spec,
            pos=(*c.bin_xy, c.table_height + c.bin_wall_thickness),
            yaw=0.0,
            inner_size_xy=c.bin_inner_xy,
            wall_height=c.bin_wall_height,
            wall=c.bin_wall_thickness,
        )
        scene.add_overview_camera(spec, pos=(1.45, -0.95, 1.55), target=(0.3, 0.0, 0.85))

    def reset_task(self, rng: np.random.Generator, conditions: EpisodeConditions) -> dict:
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
        z = c.table_height + c.box_size[2] / 2
        d.qpos[self._box_qadr : self._box_qadr + 7] = [
            x,
            y,
            z,
            np.cos(yaw / 2),
            0,
            0,
            np.sin(yaw / 2),
        ]
        self._box_start_z = z
        return {"box_start": [float(x), float(y), float(z), yaw], "box_mass": mass}

    def _box_bin_force(self) -> float:
        """Total normal force between the box and any bin geom (N)."""
        mj = self._mj
        d = self.data
        total = 0.0
        ncon = d.ncon
        if ncon == 0:
            return 0.0
        g1_, g2_ = d.contact.geom1[:ncon], d.contact.geom2[:ncon]
        box = (g1_ == self._box_geom) | (g2_ == self._box_geom)
        other = np.where(g1_ == self._box_geom, g2_, g1_)
        hits = np.nonzero(box & np.isin(other, self._bin_geoms))[0]
        for i in hits:
            mj.mj_contactForce(self.model, d, int(i), self._force)
            total += abs(self._force[0])
        return total

    def box_in_bin_footprint(self) -> bool:
        c = self.task_config
        world_T_bin = tf.make_T(self.data.xpos[self._bin], self.data.xmat[self._bin].reshape(3, 3))
        local = tf.inv_T(world_T_bin) @ np.append(self.data.xpos[self._box], 1.0)
        return bool(abs(local[0]) < c.bin_inner_xy[0] / 2 and abs(local[1]) < c.bin_inner_xy[1] / 2)

    def evaluate(self) -> TaskStatus:
        c = self.task_config
        d = self.data
        box_pos = d.xpos[self._box]
        reached = []
        if box_pos[2] > self._box_start_z + c.pick_height:
            reached.append("pick")
        speed = float(np.linalg.norm(d.qvel[self._box_dadr : self._box_dadr + 3]))
        success = (
            speed < c.success_speed
            and self.box_in_bin_footprint()
            and self._box_bin_force() > c.success_force
        )
        if success:
            reached.append("place")
            return TaskStatus(success=True, reached=tuple(reached))
        if box_pos[2] < c.table_height - 0.02 and not self.box_in_bin_footprint():
            return TaskStatus(failure_reason="box_dropped", reached=tuple(reached))
        return TaskStatus(reached=tuple(reached))

    def task_privileged(self) -> dict:
        d = self.data
        world_R_box = d.xmat[self._box].reshape(3, 3)
        # gravity-aligned box frame; the box is symmetric under a half turn, so its heading
        # is wrapped to (-pi/2, pi/2]: the squeezed (y) faces stay the robot's left/right
        yaw = (tf.yaw_of(world_R_box) + np.pi / 2) % np.pi - np.pi / 2
        return {
            "world_T_box": tf.make_T(d.xpos[self._box], world_R_box),
            "world_T_box_upright": tf.make_T(d.xpos[self._box], tf.rot_z(yaw)),
            "world_T_bin": tf.make_T(d.xpos[self._bin], d.xmat[self._bin].reshape(3, 3)),
            "box_velocity": d.qvel[self._box_dadr : self._box_dadr + 6].copy(),
            "box_size": np.array(self.task_config.box_size),
            "bin_inner_size": np.array(
                [*self.task_config.bin_inner_xy, self.task_config.bin_wall_height]
            ),
            "box_start_z": self._box_start_z,
            "table_height": self.task_config.table_height,
        }


def make_pick_place(condition: str = "id", **options) -> PickPlaceEnv:
    """Factory for ``sim.make``: ``options`` override PickPlaceConfig fields; EnvConfig fields
    (``max_steps``, ``contact`` or a preset name, ``ik`` or a backend name, ...) go to its
    EnvConfig."""
    import dataclasses

    env_fields = {f.name for f in dataclasses.fields(EnvConfig)}
    env_options = {k: options.pop(k) for k in list(options) if k in env_fields}
    known = {f.name for f in dataclasses.fields(PickPlaceConfig)}
    unknown = set(options) - known
    if unknown:
        raise InvalidConfig(
            f"unknown pick_place options {sorted(unknown)}; known: {sorted(known | env_fields)}"
        )
    base = PickPlaceConfig()
    env_config = dataclasses.replace(base.env, **env_options)
    return PickPlaceEnv(PickPlaceConfig(env=env_config, **options), condition=condition)
