"""Recordings in: any ROS recording turned into time-aligned planner inputs in the odom frame.

``open_recording(paths)`` reads the topics in use once; ``Recording.ticks(frequency)`` yields a
:class:`~dwatune.types.Frame` per controller tick; ``describe(paths)`` summarises a recording.

The names are imported from their modules when first used, so that ``dwatune info`` does not
import the tick stream and the tf buffer it never uses.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from dwatune.recording.info import RecordingInfo, describe
    from dwatune.recording.load import ReadOptions, Recording, open_recording
    from dwatune.recording.roles import Roles, assign_roles
    from dwatune.recording.source import Source, TopicMeta, open_source
    from dwatune.recording.tf import TfBuffer

_MODULE = {
    "ReadOptions": "load",
    "Recording": "load",
    "RecordingInfo": "info",
    "Roles": "roles",
    "Source": "source",
    "TfBuffer": "tf",
    "TopicMeta": "source",
    "assign_roles": "roles",
    "describe": "info",
    "open_recording": "load",
    "open_source": "source",
}

__all__ = [
    "ReadOptions",
    "Recording",
    "RecordingInfo",
    "Roles",
    "Source",
    "TfBuffer",
    "TopicMeta",
    "assign_roles",
    "describe",
    "open_recording",
    "open_source",
]


def __getattr__(name: str) -> Any:
    module = _MODULE.get(name)
    if module is None:
        msg = f"module {__name__!r} has no attribute {name!r}"
        raise AttributeError(msg)
    value = getattr(importlib.import_module(f"{__name__}.{module}"), name)
    globals()[name] = value
    return value
