"""Named errors for the robot layer."""

SETUP_HINT = (
    "install them with: .venv/bin/pip install --no-deps holosoma==0.0.3 holosoma-inference==0.1.3 "
    "(scripts/setup.sh does this)"
)


class RobotAssetsMissing(FileNotFoundError):
    """The PyPI packages that ship the G1 model or the locomotion policy are not installed."""


class LocomotionPolicyError(ValueError):
    """The ONNX locomotion policy or the robot model does not match the policy's contract."""


class LocomotionConfigError(ValueError):
    """A locomotion configuration or command value is out of its valid range."""


class RobotConfigError(ValueError):
    """A robot-layer config (IK, PD, leg controller) has an invalid field."""
