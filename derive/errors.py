"""Errors raised by derive: one clear line naming the file, table and key."""


class LawError(ValueError):
    """A law file is malformed or inconsistent. The message is one line that names the file,
    the table and key, and what was expected."""


class DerivationError(LawError):
    """A well-formed law cannot be derived as declared (e.g. its dimensionless form leaves
    dimensional symbols behind)."""
