"""Errors of the runtime: each message is one line that names what is wrong."""


class SleighError(ValueError):
    """A user's mistake: an unknown law, a missing file, a bad option."""


class ParameterError(SleighError):
    """A parameter is missing, unknown, not finite, or outside the physical region."""
