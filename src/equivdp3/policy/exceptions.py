"""Named errors for the planner: bad configs, mismatched checkpoints, bad observations."""


class PolicyConfigError(ValueError):
    """A planner config field with an invalid value (the message names the field)."""


class CheckpointMismatch(ValueError):
    """A saved policy whose config or tensors do not match what the code would build."""


class InvalidObservation(ValueError):
    """An observation dict the planner cannot use (missing key, wrong shape, NaN state).
    Bad point clouds raise the encoder's ``InvalidPointCloud`` instead."""
