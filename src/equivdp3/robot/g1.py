"""Unitree G1 29-DoF constants: joint order, default pose, effort limits, arm servo settings.

The joint order is the locomotion policy's ``dof_names`` (docs/reference.md, "Locomotion
policy contract"): left leg 6, right leg 6, waist yaw/roll/pitch, left arm 7, right arm 7. The
joint PD gains are the policy's, read from its ONNX metadata
(``robot.locomotion.trained_gains``); the arm servo gains are the measured recipe of
docs/reference.md, "Palm friction grasp" and "Carrying while walking" (implicit position
servos, kp 100 / kv 3, wrist pitch and yaw 60 / 2).
"""

from __future__ import annotations

import numpy as np

LEG_JOINTS = tuple(
    f"{side}_{name}_joint"
    for side in ("left", "right")
    for name in ("hip_pitch", "hip_roll", "hip_yaw", "knee", "ankle_pitch", "ankle_roll")
)
WAIST_JOINTS = ("waist_yaw_joint", "waist_roll_joint", "waist_pitch_joint")
ARM_JOINT_NAMES = (
    "shoulder_pitch",
    "shoulder_roll",
    "shoulder_yaw",
    "elbow",
    "wrist_roll",
    "wrist_pitch",
    "wrist_yaw",
)
LEFT_ARM_JOINTS = tuple(f"left_{n}_joint" for n in ARM_JOINT_NAMES)
RIGHT_ARM_JOINTS = tuple(f"right_{n}_joint" for n in ARM_JOINT_NAMES)
ARM_JOINTS = LEFT_ARM_JOINTS + RIGHT_ARM_JOINTS
JOINTS = LEG_JOINTS + WAIST_JOINTS + ARM_JOINTS  # 29, the policy's dof order

LEGS = slice(0, 12)
WAIST = slice(12, 15)
ARMS = slice(15, 29)
TORQUE_JOINTS = slice(0, 15)  # legs + waist: explicit torque PD at the physics rate

# Frames (bodies) shared by the IK targets, the observed state and the camera.
PELVIS_BODY = "pelvis"
TORSO_BODY = "torso_link"
LEFT_WRIST_BODY = "left_wrist_yaw_link"
RIGHT_WRIST_BODY = "right_wrist_yaw_link"
LEFT_HAND_GEOM = "left_hand_collision"
RIGHT_HAND_GEOM = "right_hand_collision"
PELVIS_FREEJOINT = "floating_base_joint"

STANDING_HEIGHT = 0.793  # pelvis z in the default standing pose (metres)

_LEG_DEFAULT = (-0.312, 0.0, 0.0, 0.669, -0.363, 0.0)
DEFAULT_POSE = np.array(
    _LEG_DEFAULT * 2
    + (0.0, 0.0, 0.0)
    + (0.2, 0.2, 0.0, 0.6, 0.0, 0.0, 0.0)
    + (0.2, -0.2, 0.0, 0.6, 0.0, 0.0, 0.0),
    dtype=np.float64,
)

# Effort limits as trained (docs/reference.md, "Locomotion policy contract"), in JOINTS order.
_EFFORT_LEG = (88.0, 139.0, 88.0, 139.0, 50.0, 50.0)
_EFFORT_ARM = (25.0, 25.0, 25.0, 25.0, 25.0, 5.0, 5.0)
EFFORT_LIMITS = np.array(_EFFORT_LEG * 2 + (88.0, 50.0, 50.0) + _EFFORT_ARM * 2)

# Arm position servos (docs/reference.md, "Palm friction grasp" and "Carrying while walking"):
# (kp, kv) per arm joint, in ARM_JOINT_NAMES order.
ARM_SERVO_KP = (100.0, 100.0, 100.0, 100.0, 100.0, 60.0, 60.0)
ARM_SERVO_KV = (3.0, 3.0, 3.0, 3.0, 3.0, 2.0, 2.0)

# Safe waist limits for the torso roll/pitch/yaw command (rad), inside the joint ranges
# (roll/pitch +-0.52, yaw +-2.618): wide enough to lean and turn, far from the stops.
WAIST_RPY_LIMITS = np.array([0.35, 0.35, 1.2])
