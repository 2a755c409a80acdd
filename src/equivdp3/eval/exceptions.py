"""Named errors of the evaluation layer. Messages say what was expected, what came, what to do."""

from __future__ import annotations


class EvalError(Exception):
    """Base class of every evaluation error."""


class EvalConfigError(EvalError, ValueError):
    """An evaluation option is out of range or options contradict each other."""


class PolicyNotFound(EvalError, FileNotFoundError):
    """--policy names neither ``expert``, a run directory, nor a policy directory."""


class RecordMismatch(EvalError):
    """An episode log holds a record from another policy, task, condition or seed schedule;
    appending to it would mix two evaluations in one file."""


class EvalLocked(EvalError, RuntimeError):
    """Another process is evaluating into the same output directory right now."""


class EvalWorkerError(EvalError, RuntimeError):
    """A parallel evaluation worker raised or died; its traceback is in the message."""
