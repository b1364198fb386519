"""The one error type of the bag tools."""


class BagError(RuntimeError):
    """A bag that cannot be written or read, with a one-line reason for the user."""
