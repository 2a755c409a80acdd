"""Re-targeting math: identity for an unchanged object, equivariance under rigid motions."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from equivdp3.geometry import inv_T, planar
from equivdp3.mimicgen import retarget as rt
from equivdp3.mimicgen.annotation import SubtaskSpec, annotate
from equivdp3.mimicgen.exceptions import AnnotationError
from equivdp3.spec import Command

C = Command


def _random_T(rng, n=None, planar=False):
    shape = () if n is None else (n,)
    out = np.zeros((*shape, 4, 4))
    if planar:
        yaw = rng.uniform(-np.pi, np.pi, size=shape)
        rot = Rotation.from_euler("z", yaw[..., None] if n is not None else yaw)
    else:
        rot = Rotation.random(n, random_state=rng)
    out[..., :3, :3] = rot.as_matrix()
    out[..., :3, 3] = rng.uniform(-1, 1, size=(*shape, 3))
    out[..., 3, 3] = 1.0
    return out


def _random_commands(rng, t):
    cmds = rng.normal(size=(t, 23))
    for sl in (C.LEFT_WRIST_QUAT, C.RIGHT_WRIST_QUAT):
        q = cmds[:, sl] / np.linalg.norm(cmds[:, sl], axis=1, keepdims=True)
        cmds[:, sl] = np.where(q[:, :1] < 0, -q, q)
    return cmds


def test_identity_unchanged_object_gives_source_targets():
    rng = np.random.default_rng(1)
    world_T_obj = _random_T(rng)
    world_T_eef = _random_T(rng, 30)
    np.testing.assert_allclose(
        rt.retarget(world_T_obj, world_T_obj, world_T_eef), world_T_eef, atol=1e-12
    )


def test_identity_at_command_level_with_a_moving_pelvis():
    """Source commands (pelvis frame, pelvis moving) -> world -> re-targeted with the object
    unchanged -> commanded through the same pelvis poses: the source commands come back."""
    rng = np.random.default_rng(2)
    cmds = _random_commands(rng, 25)
    world_T_pelvis = _random_T(rng, 25, planar=True)
    world_T_obj = _random_T(rng, planar=True)
    left, right = rt.command_wrists_world(cmds, world_T_pelvis)
    left_new = rt.retarget(world_T_obj, world_T_obj, left)
    right_new = rt.retarget(world_T_obj, world_T_obj, right)
    for t in range(25):
        out = rt.wrists_in_pelvis(cmds[t], left_new[t], right_new[t], world_T_pelvis[t])
        np.testing.assert_allclose(out, cmds[t], atol=1e-10)


def test_equivariance_rigid_motion_of_the_object_moves_the_targets():
    rng = np.random.default_rng(3)
    world_T_obj_src = _random_T(rng)
    world_T_eef = _random_T(rng, 40)
    for _ in range(5):
        g = _random_T(rng)
        moved = rt.retarget(g @ world_T_obj_src, world_T_obj_src, world_T_eef)
        np.testing.assert_allclose(moved, g @ world_T_eef, atol=1e-10)
        # and re-targeting commutes with a common motion of the new object pose
        other = _random_T(rng)
        np.testing.assert_allclose(
            rt.retarget(g @ other, world_T_obj_src, world_T_eef),
            g @ rt.retarget(other, world_T_obj_src, world_T_eef),
            atol=1e-10,
        )
    # relative pose to the object is what is kept
    g = _random_T(rng)
    moved = rt.retarget(g @ world_T_obj_src, world_T_obj_src, world_T_eef)
    np.testing.assert_allclose(
        inv_T(g @ world_T_obj_src) @ moved, inv_T(world_T_obj_src) @ world_T_eef, atol=1e-10
    )


def test_stance_retarget_moves_with_a_planar_motion():
    rng = np.random.default_rng(4)
    world_T_obj = _random_T(rng, planar=True)
    world_T_pelvis = _random_T(rng, planar=True)
    yaw, dx, dy = 0.4, 0.3, -0.2
    g = np.eye(4)
    g[:3, :3] = Rotation.from_euler("z", yaw).as_matrix()
    g[:2, 3] = dx, dy
    same = rt.retarget_stance(world_T_obj, world_T_obj, world_T_pelvis)
    np.testing.assert_allclose(same, planar(world_T_pelvis), atol=1e-12)
    moved = rt.retarget_stance(g @ world_T_obj, world_T_obj, world_T_pelvis)
    np.testing.assert_allclose(moved, planar(g @ world_T_pelvis), atol=1e-12)


def test_interpolation_ends_and_pose_distance():
    rng = np.random.default_rng(5)
    a, b = _random_T(rng), _random_T(rng)
    path = rt.interpolate_T(a, b, np.array([0.0, 0.5, 1.0]))
    np.testing.assert_allclose(path[0], a, atol=1e-12)
    np.testing.assert_allclose(path[-1], b, atol=1e-12)
    assert rt.pose_distance(a, a) == pytest.approx(0.0, abs=1e-7)
    shifted = a.copy()
    shifted[:3, 3] += [0.3, 0.4, 0.0]
    assert rt.pose_distance(a, shifted) == pytest.approx(0.5)


def test_annotation_tiles_the_episode_and_names_mismatches():
    specs = (
        SubtaskSpec("approach", "box"),
        SubtaskSpec("grasp", "box"),
        SubtaskSpec("place", "bin"),
    )
    log = [
        ["above", "approach", 1, 30],
        ["beside", "approach", 31, 50],
        ["squeeze", "grasp", 51, 70],
        ["lower", "place", 71, 120],  # planned beyond the episode's 100 steps
    ]
    spans = annotate(log, 100, specs)
    assert [(s.spec.name, s.start, s.stop) for s in spans] == [
        ("approach", 0, 50),
        ("grasp", 50, 70),
        ("place", 70, 100),
    ]
    with pytest.raises(AnnotationError, match="matches no segment"):
        annotate(log[:2] + log[3:], 100, specs)
    with pytest.raises(AnnotationError, match="belong to no subtask"):
        annotate([*log, ["extra", "other", 101, 110]], 120, specs)
