"""Named errors for training runs."""


class TrainConfigError(ValueError):
    """A training config field with an invalid value (the message names the field)."""


class RunExists(FileExistsError):
    """The run directory already holds a run; pass --resume to continue it or --force."""


class ResumeMismatch(ValueError):
    """--resume with a config that differs from the one the run was started with."""


class RunLocked(RuntimeError):
    """Another process is training into the same run directory right now."""


class CheckpointCorrupt(RuntimeError):
    """A training checkpoint that cannot be read back (truncated, damaged, missing)."""


class ReplicaFailed(RuntimeError):
    """A data-parallel training process failed, or the processes disagree (the run's last
    checkpoint is intact: resume it)."""
