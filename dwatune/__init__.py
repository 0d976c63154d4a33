"""dwatune: offline tuning of mobile-robot local planners on ROS recordings."""

from dwatune.errors import DwatuneError, PlannerError, ProfileError, RecordingError, TransformError

# The one place the version is written (pyproject.toml reads it): no importlib.metadata at
# start-up, which costs about 0.1 s.
__version__ = "0.1.0"

__all__ = [
    "DwatuneError",
    "PlannerError",
    "ProfileError",
    "RecordingError",
    "TransformError",
    "__version__",
]
