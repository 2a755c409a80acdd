"""Named errors for point-cloud input."""


class InvalidPointCloud(ValueError):
    """A cloud of the wrong shape, empty, non-finite, or on the wrong device."""


class UnknownEncoder(KeyError):
    """An encoder name that is not in the registry."""
