"""Errors raised by derive: one clear line naming the file, table and key."""


class LawError(ValueError):
    """A law file is malformed or inconsistent. The message is one line that names the file,
    the table and key, and what was expected."""


class DerivationError(LawError):
    """A well-formed law cannot be derived as declared (e.g. its dimensionless form leaves
    dimensional symbols behind)."""


class SearchError(DerivationError):
    """The invariant search cannot treat a law (a construct outside the functions of time
    it handles). The message is one line naming the construct."""
