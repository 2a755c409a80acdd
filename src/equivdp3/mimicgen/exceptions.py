"""Named errors for MimicGen-style demonstration generation."""

from __future__ import annotations


class MimicGenError(ValueError):
    """Base class: a generation input or configuration is invalid."""


class SourceError(MimicGenError):
    """A source store lacks what re-targeting needs (privileged poses, subtask annotations)."""


class AnnotationError(MimicGenError):
    """A source demo's recorded segments do not match the task's subtask annotation."""


class ReplayMismatch(MimicGenError):
    """Replaying an attempt's commands did not reproduce its trajectory (non-determinism)."""


class GenerationIncomplete(MimicGenError):
    """The attempt budget ran out before the requested number of successful episodes."""
