"""Named errors of the sweep layer. Messages say what was expected, what came, what to do."""

from __future__ import annotations


class SweepError(Exception):
    """Base class of every sweep error."""


class GridError(SweepError, ValueError):
    """A grid file (or a built-in grid name) is malformed or names unknown values."""


class DatasetMissing(SweepError, FileNotFoundError):
    """A grid names a dataset that does not exist and gives no recipe to generate it."""


class LauncherError(SweepError, RuntimeError):
    """A launcher cannot start: unknown name, missing optional extra, bad option."""


class JobFailed(SweepError, RuntimeError):
    """A job raised; the traceback is kept in its status marker."""


class SweepLocked(SweepError, RuntimeError):
    """Another sweep process is running on the same output folder."""
