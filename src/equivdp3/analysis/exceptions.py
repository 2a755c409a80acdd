"""Named errors for the report: each message says what was expected, what came, and what to do."""


class AnalysisError(ValueError):
    """Base class for every error raised while building a report from run logs."""


class StatsInputError(AnalysisError):
    """Counts that no proportion can come from (negative, or more successes than trials)."""


class RunsNotFound(AnalysisError):
    """The runs directory does not exist or holds no ``eval/<condition>/episodes.jsonl``."""


class MalformedRun(AnalysisError):
    """A run directory whose config.json or episodes.jsonl cannot be trusted.

    ``path`` names the offending file. Discovery skips such runs with a warning (listed in the
    report) unless it runs in strict mode, where this error is raised instead.
    """

    def __init__(self, message: str, path: object = None):
        self.path = path
        super().__init__(f"{path}: {message}" if path is not None else message)


class MixedSimulations(AnalysisError):
    """Evaluation logs written by more than one simulation version (their stamps' ``sim``)."""
