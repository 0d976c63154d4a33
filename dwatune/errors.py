"""The errors dwatune raises for user mistakes and bad data.

Each carries a one-line message that names the file, topic, key or frame, what was expected, what
was found and, where there is one, a hint. The CLI prints it and exits with code 2; anything that
is not a :class:`DwatuneError` is a bug and keeps its traceback.
"""


class DwatuneError(Exception):
    """Base of every error that is the user's input, not dwatune's fault."""


class RecordingError(DwatuneError):
    """A recording is missing, unreadable, or lacks what the command needs."""


class TransformError(RecordingError):
    """A transform between two frames is not available at the time asked."""


class ProfileError(DwatuneError):
    """A parameter file or override is invalid."""


class PlannerError(DwatuneError):
    """A planner cannot be found or built."""


class UsageError(DwatuneError):
    """A command-line value is out of range, or an output cannot be written."""
