"""Named errors for the simulation layer (camera, runners, rendering)."""


class CameraConfigError(ValueError):
    """A camera configuration field out of its valid range."""


class CameraMountError(KeyError):
    """The camera's mount or base body is not in the MuJoCo model."""


class PolicyContractError(TypeError):
    """A policy that does not follow the contract in docs/architecture.md (methods, shapes)."""


class RenderBackendError(RuntimeError):
    """No headless OpenGL backend (EGL or OSMesa) could create an offscreen context."""
