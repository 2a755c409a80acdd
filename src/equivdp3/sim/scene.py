"""Programmatic MuJoCo scenes (MjSpec): the G1 plus floor, lights, table, box, bin.

The robot keeps the shipped armature and the trained effort limits (robot/assets.py). What
this module changes, and why (docs/reference.md, "Palm friction grasp", "Carrying while
walking" and "Simulation speed"):

- Arms become implicit position servos (kp 100 / kv 3; wrist pitch and yaw 60 / 2), force
  limited to the effort limits. Explicit Python PD on the arms saturates the hand-box
  friction and drops the box; implicit damping does not.
- Contact: elliptic cone, condim 4 with torsional friction 0.03 on the hands and the box (the
  torsional term stops the two single-point palm contacts acting as a hinge), noslip
  iterations. MuJoCo's defaults drop a squeezed box.
- Collision bits: the hand capsules, the box, the floor and the furniture share bit 1 (the
  grasp); the rest of the robot's collision capsules (legs, pelvis, torso, head, upper arms)
  are on bit 2, which only the static furniture (table or shelf, its legs, the bin) accepts.
  The robot cannot walk or reach through furniture, while the body neither collides with
  itself nor with the carried box, and the feet meet the floor only through the model's
  explicit pairs: fewer contact candidates, a faster step.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from equivdp3.robot import g1
from equivdp3.sim.exceptions import InvalidConfig

OVERVIEW_CAMERA = "overview"
BOX_BODY = "box"
BOX_GEOM = "box_geom"
BIN_BODY = "bin"
TABLE_GEOM = "table_top"
TABLE_BODY = "table"  # only where the table moves per episode (add_table(movable=True))
FLOOR_GEOM = "floor"
MAIN_LIGHT = "main_light"

GRASP_BIT = 1  # hands, box, floor, furniture
BODY_BIT = 2  # the rest of the robot; only furniture accepts it
FURNITURE_AFFINITY = GRASP_BIT | BODY_BIT


@dataclass(frozen=True)
class ContactConfig:
    """Solver and friction settings for a palm friction grasp.

    After docs/reference.md, "Palm friction grasp" and "Simulation speed".

    The ``fast`` preset (impratio 1, noslip 2) held 0.5-1.0 kg boxes through a walk-and-turn
    schedule at twice the speed of the ``robust`` preset (impratio 10, noslip 10).
    """

    impratio: float = 1.0
    noslip_iterations: int = 2
    friction: tuple[float, float, float] = (1.0, 0.03, 0.0001)

    def __post_init__(self) -> None:
        if self.impratio < 1.0:
            raise InvalidConfig(f"impratio must be >= 1, got {self.impratio}")
        if self.noslip_iterations < 0:
            raise InvalidConfig(f"noslip_iterations must be >= 0, got {self.noslip_iterations}")
        if len(self.friction) != 3 or min(self.friction) < 0:
            raise InvalidConfig(f"friction must be 3 non-negative numbers, got {self.friction}")

    @classmethod
    def preset(cls, name: str) -> ContactConfig:
        presets = {"fast": cls(), "robust": cls(impratio=10.0, noslip_iterations=10)}
        if name not in presets:
            raise InvalidConfig(f"contact preset must be one of {sorted(presets)}, got {name!r}")
        return presets[name]


def look_at_xyaxes(pos, target) -> list[float]:
    """MuJoCo camera ``xyaxes`` for a camera at ``pos`` looking at ``target`` (z up)."""
    forward = np.asarray(target, float) - np.asarray(pos, float)
    forward /= np.linalg.norm(forward)
    x = np.cross(forward, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(x, forward)
    return [*x, *y]


def build_robot_spec(*, fixed_base: bool, contact: ContactConfig | None = None):
    """The G1 in a scene with floor and lights; ``fixed_base`` removes the pelvis freejoint.

    With a fixed base the pelvis stays at standing height and the feet-floor pairs are
    dropped (the legs only hold their pose).
    """
    import mujoco

    from equivdp3.robot.assets import load_g1_spec

    contact = contact or ContactConfig()
    spec = load_g1_spec()
    opt = spec.option
    opt.timestep = 0.005
    opt.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    opt.impratio = contact.impratio
    opt.noslip_iterations = contact.noslip_iterations

    pelvis = spec.body(g1.PELVIS_BODY)
    pelvis.pos = [0.0, 0.0, g1.STANDING_HEIGHT]
    if fixed_base:
        spec.delete(spec.joint(g1.PELVIS_FREEJOINT))
        for pair in list(spec.pairs):
            spec.delete(pair)

    hands = {g1.LEFT_HAND_GEOM, g1.RIGHT_HAND_GEOM}
    for geom in spec.geoms:
        if geom.name in hands:
            geom.contype, geom.conaffinity = GRASP_BIT, GRASP_BIT
            geom.condim = 4
            geom.friction = list(contact.friction)
        elif geom.contype or geom.conaffinity:
            geom.contype, geom.conaffinity = BODY_BIT, 0  # feet keep their explicit floor pairs

    arm_names = set(g1.ARM_JOINTS)
    servo = dict(
        zip(g1.ARM_JOINT_NAMES, zip(g1.ARM_SERVO_KP, g1.ARM_SERVO_KV, strict=True), strict=False)
    )
    for actuator in spec.actuators:
        if actuator.target not in arm_names:
            continue
        short = actuator.target.split("_", 1)[1].removesuffix("_joint")
        kp, kv = servo[short]
        joint = spec.joint(actuator.target)
        effort = float(g1.EFFORT_LIMITS[g1.JOINTS.index(actuator.target)])
        actuator.set_to_position(kp=kp, kv=kv)
        actuator.ctrlrange = list(joint.range)
        actuator.ctrllimited = True
        actuator.forcerange = [-effort, effort]
        actuator.forcelimited = True

    _add_environment(spec)
    return spec


def _add_environment(spec) -> None:
    import mujoco

    spec.add_texture(
        name="grid",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        rgb1=[0.25, 0.27, 0.3],
        rgb2=[0.32, 0.34, 0.38],
        width=256,
        height=256,
    )
    grid = spec.add_material(name="grid", texrepeat=[8, 8])
    grid.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "grid"
    world = spec.worldbody
    world.add_geom(
        name=FLOOR_GEOM,
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0.0, 0.0, 0.05],
        material="grid",
        contype=GRASP_BIT,
        conaffinity=GRASP_BIT,
    )
    world.add_light(
        name=MAIN_LIGHT,
        pos=[0.5, 0.0, 3.0],
        dir=[0.0, 0.0, -1.0],
        diffuse=[0.8, 0.8, 0.8],
        specular=[0.2, 0.2, 0.2],
        castshadow=False,
    )
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.visual.headlight.diffuse = [0.4, 0.4, 0.4]


def add_table(
    spec, *, center_xy, size_xy, height: float, thickness: float = 0.05, movable: bool = False
) -> None:
    """A static table: a top slab whose upper face is at ``height`` on four legs; the legs
    block the robot's body only (the box never reaches them on a successful episode).
    ``movable``: the geoms hang on a jointless body ``TABLE_BODY`` at the table's centre, so
    a task can move the table per episode through ``model.body_pos``."""
    import mujoco

    cx, cy = center_xy
    if movable:
        world = spec.worldbody.add_body(name=TABLE_BODY, pos=[cx, cy, 0.0])
        cx = cy = 0.0
    else:
        world = spec.worldbody
    hx, hy = size_xy[0] / 2, size_xy[1] / 2
    world.add_geom(
        name=TABLE_GEOM,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[hx, hy, thickness / 2],
        pos=[cx, cy, height - thickness / 2],
        rgba=[0.55, 0.42, 0.3, 1.0],
        contype=GRASP_BIT,
        conaffinity=FURNITURE_AFFINITY,
    )
    leg_h = (height - thickness) / 2
    for sx in (-1, 1):
        for sy in (-1, 1):
            world.add_geom(
                type=mujoco.mjtGeom.mjGEOM_BOX,
                size=[0.025, 0.025, leg_h],
                pos=[cx + sx * (hx - 0.04), cy + sy * (hy - 0.04), leg_h],
                rgba=[0.4, 0.3, 0.2, 1.0],
                contype=0,
                conaffinity=BODY_BIT,
            )


def add_box(spec, *, size, mass: float, contact: ContactConfig | None = None) -> None:
    """A free box (full edge lengths ``size``) with the grasp friction.

    The friction is that of docs/reference.md, "Palm friction grasp".
    """
    import mujoco

    contact = contact or ContactConfig()
    body = spec.worldbody.add_body(name=BOX_BODY, pos=[0.0, 0.0, 1.0])
    body.add_freejoint(name="box_freejoint")
    body.add_geom(
        name=BOX_GEOM,
        type=mujoco.mjtGeom.mjGEOM_BOX,
        size=[s / 2 for s in size],
        mass=mass,
        rgba=[0.62, 0.43, 0.24, 1.0],
        condim=4,
        friction=list(contact.friction),
        contype=GRASP_BIT,
        conaffinity=GRASP_BIT,
    )


def add_bin(spec, *, pos, yaw: float, inner_size_xy, wall_height: float, wall: float = 0.02):
    """A static open bin: a floor plate and four walls, body frame at the plate's top centre."""
    import mujoco

    body = spec.worldbody.add_body(
        name=BIN_BODY, pos=list(pos), quat=[np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)]
    )
    ix, iy = inner_size_xy[0] / 2, inner_size_xy[1] / 2
    color = [0.2, 0.35, 0.6, 1.0]
    parts = {
        "bin_floor": ([ix + wall, iy + wall, wall / 2], [0.0, 0.0, -wall / 2]),
        "bin_wall_px": (
            [wall / 2, iy + wall, wall_height / 2],
            [ix + wall / 2, 0, wall_height / 2],
        ),
        "bin_wall_nx": (
            [wall / 2, iy + wall, wall_height / 2],
            [-ix - wall / 2, 0, wall_height / 2],
        ),
        "bin_wall_py": ([ix, wall / 2, wall_height / 2], [0, iy + wall / 2, wall_height / 2]),
        "bin_wall_ny": ([ix, wall / 2, wall_height / 2], [0, -iy - wall / 2, wall_height / 2]),
    }
    for name, (half, offset) in parts.items():
        body.add_geom(
            name=name,
            type=mujoco.mjtGeom.mjGEOM_BOX,
            size=half,
            pos=offset,
            rgba=color,
            contype=GRASP_BIT,
            conaffinity=FURNITURE_AFFINITY,
        )


def add_overview_camera(spec, *, pos, target) -> None:
    """A fixed world camera for ``env.render()``."""
    spec.worldbody.add_camera(
        name=OVERVIEW_CAMERA, pos=list(pos), xyaxes=look_at_xyaxes(pos, target), fovy=50.0
    )
