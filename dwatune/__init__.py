"""dwatune: offline tuning of mobile-robot local planners on ROS recordings."""

from importlib.metadata import PackageNotFoundError, version

from dwatune.errors import DwatuneError, PlannerError, ProfileError, RecordingError, TransformError

try:
    __version__ = version("dwatune")
except PackageNotFoundError:  # running from a source tree that is not installed
    __version__ = "0.0.0"

__all__ = [
    "DwatuneError",
    "PlannerError",
    "ProfileError",
    "RecordingError",
    "TransformError",
    "__version__",
]
