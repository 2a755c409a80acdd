"""Named errors for datasets: every message names the array (or attribute) and the problem."""


class DatasetError(ValueError):
    """A store that is missing, malformed, truncated, or holds non-finite values.

    ``array`` names the offending array or attribute (e.g. ``"data/state"``), or is None when
    the problem concerns the store as a whole.
    """

    def __init__(self, message: str, array: str | None = None):
        self.array = array
        super().__init__(f"{array}: {message}" if array else message)


class NotEnoughEpisodes(DatasetError):
    """A budget (n_demo) larger than the training split can supply."""


class DatasetLocked(DatasetError):
    """Another live process is appending to the same store."""


class DatasetCorrupt(DatasetError):
    """Bytes on disk that do not decode, or decode to other values than were written (a
    torn or flipped chunk, a deleted chunk, torn metadata): the store must be regenerated
    or restored."""
