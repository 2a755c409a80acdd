"""Named errors for the simulation layer."""


class SimError(Exception):
    """Base class for simulation errors."""


class UnknownTask(SimError, KeyError):
    """``sim.make`` got a task name that no module registers."""


class UnknownCondition(SimError, KeyError):
    """``sim.make`` got a condition other than id, ood, camera."""


class InvalidConfig(SimError, ValueError):
    """A simulation config field is out of its valid range."""


class EpisodeNotStarted(SimError, RuntimeError):
    """``step`` was called before ``reset``."""


class CameraConfigError(SimError, ValueError):
    """A camera configuration field out of its valid range."""


class CameraMountError(SimError, KeyError):
    """The camera's mount or base body is not in the MuJoCo model."""


class PolicyContractError(SimError, TypeError):
    """A policy that does not follow the contract in docs/architecture.md (methods, shapes)."""


class RenderBackendError(SimError, RuntimeError):
    """No headless OpenGL backend (EGL or OSMesa) could create an offscreen context."""
