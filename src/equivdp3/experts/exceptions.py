"""Named errors for the scripted experts."""


class ExpertError(ValueError):
    """An expert's configuration or segment is invalid, or it was given the wrong env."""


class UnknownExpert(ExpertError, KeyError):
    """``experts.make`` got a task that has no scripted expert."""
