"""Fast path for the heavy message types: the needed numbers straight out of serialized bytes.

rosbags' generic deserializer builds a Python object per nested message, which dominates the
time spent reading a recording (a ``nav_msgs/Path`` of 200 poses is 200 ``PoseStamped``
objects). dwatune only needs a few fields as numbers, so the decoders here read them directly
from ROS 2 CDR (little-endian plain CDR only) or ROS 1 bytes, with ``struct`` and numpy views
instead of per-message objects.

rosbags stays the reference and the fallback: a decoder returns ``None`` whenever the bytes
do not fit its assumptions (other encapsulation, a length pointing past the end, bytes left
over, a frame id that is not UTF-8) and never raises; the caller then deserializes with rosbags.
Where a decoder succeeds, its numbers and strings equal what rosbags would give, except that
ROS 1 secs are read as the uint32 that format defines (rosbags reads an int32).
"""

from __future__ import annotations

import struct
from collections.abc import Callable

import numpy as np
from numpy.typing import NDArray

OdomFields = tuple[int, str, str, tuple[float, ...], tuple[float, ...]]
"""(stamp_ns, frame_id, child_frame_id, pose [x, y, qx, qy, qz, qw], twist [vx, vy, wz])."""
ScanFields = tuple[int, str, float, float, float, float, NDArray[np.float32]]
"""(stamp_ns, frame_id, angle_min, angle_increment, range_min, range_max, ranges)."""
PathFields = tuple[int, str, str, NDArray[np.float64]]
"""(stamp_ns, frame_id, first pose's frame_id or '', poses (K, 6) [x, y, qx, qy, qz, qw])."""
TfFields = tuple[NDArray[np.int64], list[str], list[str], NDArray[np.float64]]
"""(stamps (K,), parent frame_ids, child frame_ids, transforms (K, 6) [tx, ty, qx, qy, qz, qw])."""

_NS = 1_000_000_000
_U32 = struct.Struct("<I")
_STAMP_ROS1 = struct.Struct("<4x2I")  # seq (skipped), secs, nsecs
_STAMP_CDR = struct.Struct("<iI")  # sec, nanosec
# Point + Quaternion (or Vector3 + Quaternion) without z: x, y, qx, qy, qz, qw.
_POSE = struct.Struct("<2d8x4d")
# PoseWithCovariance + TwistWithCovariance: pose x, y, quaternion; linear x, y; angular z.
_ODOM_TAIL = struct.Struct("<2d8x4d288x2d24xd288x")
# angle_min, angle_max, angle_increment, time_increment, scan_time, range_min, range_max, count.
_SCAN = struct.Struct("<7fI")
_POSE_BYTES = 56  # 7 float64
_ROS1_LEN_AT = 12  # offset of frame_id's length in a ROS 1 Header
_CDR_LEN_AT = 8  # ... and in a ROS 2 Header


def _body(data: bytes | memoryview, ros1: bool) -> memoryview | None:
    """The bytes to parse: all of a ROS 1 message, CDR without its header; None if not CDR LE."""
    view = memoryview(data)
    if ros1:
        return view
    if len(view) < 4 or view[0] != 0 or view[1] != 1:
        return None
    # CDR aligns relative to the byte after the encapsulation header: offsets start there.
    return view[4:]


def _align(off: int, size: int, ros1: bool) -> int:
    """``off`` rounded up to a multiple of ``size`` in CDR; unchanged in ROS 1 (packed)."""
    return off if ros1 else (off + size - 1) & -size


def _string(buf: memoryview, off: int, ros1: bool) -> tuple[str, int]:
    """The string at ``off`` and the offset after it; ValueError if it does not fit."""
    off = _align(off, 4, ros1)
    (size,) = _U32.unpack_from(buf, off)
    start = off + 4
    end = start + size
    if end > len(buf):
        raise ValueError("string past the end")
    if ros1:
        return str(buf[start:end], "utf-8"), end
    if size == 0 or buf[end - 1] != 0:
        raise ValueError("CDR string without its terminating NUL")
    return str(buf[start : end - 1], "utf-8"), end


def _header(buf: memoryview, off: int, ros1: bool) -> tuple[int, str, int]:
    """(stamp_ns, frame_id, offset after) of the std_msgs/Header at ``off``."""
    if ros1:
        sec, nsec = _STAMP_ROS1.unpack_from(buf, off)
        off += _STAMP_ROS1.size
    else:
        off = _align(off, 4, ros1)
        sec, nsec = _STAMP_CDR.unpack_from(buf, off)
        off += _STAMP_CDR.size
    frame, off = _string(buf, off, ros1)
    return sec * _NS + nsec, frame, off


def _ends_at(buf: memoryview, end: int, ros1: bool) -> bool:
    """True if the parse consumed the message: exactly, or up to 3 bytes of CDR padding."""
    slack = len(buf) - end
    return slack == 0 or (not ros1 and 0 < slack <= 3)


def decode_odometry(data: bytes | memoryview, ros1: bool) -> OdomFields | None:
    """Stamp, frames, planar pose with orientation and planar twist of a nav_msgs/Odometry.

    Returns None, never raises, if ``data`` is not a well-formed Odometry in that encoding.
    """
    buf = _body(data, ros1)
    if buf is None:
        return None
    try:
        stamp, frame, off = _header(buf, 0, ros1)
        child, off = _string(buf, off, ros1)
        off = _align(off, 8, ros1)
        values = _ODOM_TAIL.unpack_from(buf, off)
    except (struct.error, ValueError):
        return None
    if not _ends_at(buf, off + _ODOM_TAIL.size, ros1):
        return None
    return stamp, frame, child, values[:6], values[6:]


def decode_laser_scan(data: bytes | memoryview, ros1: bool) -> ScanFields | None:
    """Stamp, frame, beam geometry, range limits and ranges of a sensor_msgs/LaserScan.

    ``ranges`` is a float32 view into ``data`` (no copy; read-only if ``data`` is bytes).
    Returns None, never raises, if ``data`` is not a well-formed LaserScan in that encoding.
    """
    buf = _body(data, ros1)
    if buf is None:
        return None
    try:
        stamp, frame, off = _header(buf, 0, ros1)
        off = _align(off, 4, ros1)
        angle_min, _, angle_inc, _, _, range_min, range_max, count = _SCAN.unpack_from(buf, off)
        off += _SCAN.size
        # frombuffer checks the count against the buffer: ValueError if it runs past the end.
        ranges = np.frombuffer(buf, dtype="<f4", count=count, offset=off)
        off += 4 * count
        (n_intensities,) = _U32.unpack_from(buf, off)
        off += 4 + 4 * n_intensities
    except (struct.error, ValueError):
        return None
    if not _ends_at(buf, off, ros1):
        return None
    return stamp, frame, angle_min, angle_inc, range_min, range_max, ranges


def _pose_at(buf: memoryview, off: int, ros1: bool) -> int:
    """Offset of the 7 doubles of the geometry_msgs/PoseStamped at ``off``, frame_id skipped."""
    off = _align(off, 4, ros1) + (_ROS1_LEN_AT if ros1 else _CDR_LEN_AT)
    (size,) = _U32.unpack_from(buf, off)
    # A size past the end makes the caller's unpack of the doubles fail.
    return _align(off + 4 + size, 8, ros1)


def _same_stride_poses(
    buf: memoryview, off: int, count: int, ros1: bool
) -> tuple[NDArray[np.float64], int] | None:
    """The ``count`` PoseStamped from ``off`` as (count, 6) and the end, in one vectorised read.

    Holds only if every record's frame_id has the byte length of the record at ``off``, which
    gives all records one layout and a constant stride; None otherwise. ``off`` must be
    8-aligned in CDR so that the padding before the doubles is the same in every record.
    """
    len_at = _ROS1_LEN_AT if ros1 else _CDR_LEN_AT
    (size,) = _U32.unpack_from(buf, off + len_at)
    doubles_at = _align(len_at + 4 + size, 8, ros1)
    stride = doubles_at + _POSE_BYTES
    end = off + count * stride
    if end > len(buf):
        return None
    sizes = np.ndarray((count,), "<u4", buffer=buf, offset=off + len_at, strides=(stride,))
    if not (sizes == size).all():
        return None
    poses = np.empty((count, 6))
    at = off + doubles_at
    poses[:, :2] = np.ndarray((count, 2), "<f8", buffer=buf, offset=at, strides=(stride, 8))
    poses[:, 2:] = np.ndarray((count, 4), "<f8", buffer=buf, offset=at + 24, strides=(stride, 8))
    return poses, end


def decode_path(data: bytes | memoryview, ros1: bool) -> PathFields | None:
    """Stamp, frame, first pose's frame and all poses (x, y, quaternion) of a nav_msgs/Path.

    Vectorised when all pose frame_ids have the same byte length (the usual case), a loop
    otherwise. Only the first pose's frame_id is decoded; the others are skipped by their
    length, unchecked. Returns None, never raises, if ``data`` is not a well-formed Path.
    """
    buf = _body(data, ros1)
    if buf is None:
        return None
    try:
        stamp, frame, off = _header(buf, 0, ros1)
        off = _align(off, 4, ros1)
        (count,) = _U32.unpack_from(buf, off)
        off += 4
        if count == 0:
            empty = np.empty((0, 6))
            return (stamp, frame, "", empty) if _ends_at(buf, off, ros1) else None
        # The first record may start 4- but not 8-aligned in CDR, so its padding can differ.
        _, first_frame, at = _header(buf, off, ros1)
        at = _align(at, 8, ros1)
        first = _POSE.unpack_from(buf, at)
        off = at + _POSE_BYTES
        rest = _same_stride_poses(buf, off, count - 1, ros1) if count > 1 else None
        if rest is not None:
            poses = np.empty((count, 6))
            poses[0] = first
            poses[1:], off = rest
        else:
            values = list(first)
            for _ in range(count - 1):
                at = _pose_at(buf, off, ros1)
                values += _POSE.unpack_from(buf, at)
                off = at + _POSE_BYTES
            poses = np.array(values).reshape(count, 6)
    except (struct.error, ValueError):
        return None
    if not _ends_at(buf, off, ros1):
        return None
    return stamp, frame, first_frame, poses


def decode_tf(data: bytes | memoryview, ros1: bool) -> TfFields | None:
    """Stamps, parent and child frames and planar-relevant transforms of a tf2_msgs/TFMessage.

    A loop with precompiled structs: each transform has its own frame strings to decode.
    Returns None, never raises, if ``data`` is not a well-formed TFMessage.
    """
    buf = _body(data, ros1)
    if buf is None:
        return None
    stamps: list[int] = []
    parents: list[str] = []
    children: list[str] = []
    values: list[float] = []
    try:
        (count,) = _U32.unpack_from(buf, 0)
        off = 4
        # A corrupt count cannot run long: every iteration consumes bytes or raises.
        for _ in range(count):
            stamp, parent, off = _header(buf, off, ros1)
            child, off = _string(buf, off, ros1)
            off = _align(off, 8, ros1)
            values += _POSE.unpack_from(buf, off)
            off += _POSE_BYTES
            stamps.append(stamp)
            parents.append(parent)
            children.append(child)
    except (struct.error, ValueError):
        return None
    if not _ends_at(buf, off, ros1):
        return None
    transforms = np.array(values, dtype=np.float64).reshape(count, 6)
    return np.array(stamps, dtype=np.int64), parents, children, transforms


FAST_DECODERS: dict[str, Callable[..., object]] = {
    "nav_msgs/msg/Odometry": decode_odometry,
    "sensor_msgs/msg/LaserScan": decode_laser_scan,
    "nav_msgs/msg/Path": decode_path,
    "tf2_msgs/msg/TFMessage": decode_tf,
}
"""Fast decoder per rosbags message type name; each takes ``(data, ros1)``."""

STANDARD_DIGESTS: dict[int, dict[str, str]] = {
    1: {
        "nav_msgs/msg/Odometry": "cd5e73d190d741a2f92e81eda573aca7",
        "sensor_msgs/msg/LaserScan": "90c7ef2dc6895d81024acba2ac42f369",
        "nav_msgs/msg/Path": "6227e2b7e9cce15051f669a5e197bbf7",
        "tf2_msgs/msg/TFMessage": "94810edda583a504dfda3829e70d7eec",
    },
    2: {
        "nav_msgs/msg/Odometry": "7d13133659beedef5fbafd61a6288fbe",
        "sensor_msgs/msg/LaserScan": "74d1ff8cca260280d68caf223b174a40",
        "nav_msgs/msg/Path": "8ca90f27f5084414e7f87268323b896e",
        "tf2_msgs/msg/TFMessage": "70ffc0bc3c839d1cfd586f7c7916d88b",
    },
}
"""Per ROS version, the md5 digest (rosbags' ``Typestore.generate_msgdef``) of the standard
definition each fast decoder reads: noetic's for ROS 1 (with the standard tf2_msgs/TFMessage),
humble's for ROS 2. Kept as constants so that checking a recording's definitions does not build
a distro typestore (a third of a small recording's ``info``); the tests derive them anew."""
