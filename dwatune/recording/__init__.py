"""Recordings in: any ROS recording turned into time-aligned planner inputs in the odom frame.

``open_recording(paths)`` reads the topics in use once; ``Recording.ticks(frequency)`` yields a
:class:`~dwatune.types.Frame` per controller tick; ``describe(paths)`` summarises a recording.
"""

from dwatune.recording.info import RecordingInfo, describe
from dwatune.recording.load import ReadOptions, Recording, open_recording
from dwatune.recording.roles import Roles, assign_roles
from dwatune.recording.source import Source, TopicMeta, open_source
from dwatune.recording.tf import TfBuffer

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
