"""The game's error types; the CLI turns each into one line on stderr and exit status 2."""


class DataError(Exception):
    """A data file is missing, unreadable or has a bad value; the message says where."""


class UsageError(Exception):
    """A flag or argument cannot be honoured; the message names it."""
