"""ROS 2 CDR (little-endian) bytes of the messages ``replay.mcap`` writes in bulk, built directly.

Building these messages as rosbags objects (one object per point) costs ten times the planning;
here the few fixed fields are packed one by one and the long arrays are copied in one block.
The bytes are exactly rosbags' ``serialize_cdr(..., little_endian=True)`` of the same message
(the tests compare them). Layout: a 4-byte encapsulation header ``00 01 00 00``; every field
aligned to its own size counted from after that header; strings as uint32 length (with the NUL),
the UTF-8 bytes and a NUL; sequences as a uint32 count then the elements.
"""

from __future__ import annotations

import math
import struct
from functools import lru_cache
from typing import Final

import numpy as np
from numpy.typing import NDArray

from dwatune.errors import RecordingError

# The ``.msg`` text of each type, as the writer needs to register it; the full definition
# recorded in the file comes from the writer's typestore, as for every other message.
MARKER_ARRAY: Final = (
    "visualization_msgs/msg/MarkerArray",
    "visualization_msgs/Marker[] markers\n",
)
PATH: Final = (
    "nav_msgs/msg/Path",
    "std_msgs/Header header\ngeometry_msgs/PoseStamped[] poses\n",
)

LINE_LIST: Final = 5
ADD: Final = 0
DELETEALL: Final = 3

_HEADER = b"\x00\x01\x00\x00"
_U32 = struct.Struct("<I")
_TIME = struct.Struct("<iI")
_MARKER_KIND = struct.Struct("<iii")
# pose (identity), scale (0.01, 0, 0), colour (white), lifetime 0, frame_locked False
_MARKER_FIXED = struct.pack("<10d", 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.01, 0.0, 0.0)
_MARKER_FIXED_TAIL = struct.pack("<4f", 1.0, 1.0, 1.0, 1.0) + _TIME.pack(0, 0) + b"\x00"
_POSE = struct.Struct("<7d")


@lru_cache(maxsize=16)
def _header_bytes(t_ns: int, frame_id: str) -> bytes:
    """A std_msgs/Header from a 4-aligned position on (all its parts are 4-aligned then)."""
    if t_ns < 0:
        msg = f"negative header stamp {t_ns}"
        raise RecordingError(msg)
    raw = frame_id.encode()
    return _TIME.pack(*divmod(t_ns, 1_000_000_000)) + _U32.pack(len(raw) + 1) + raw + b"\x00"


class CdrBuffer:
    """A CDR message being built; :meth:`data` joins the pieces once."""

    __slots__ = ("_parts", "_pos")

    def __init__(self) -> None:
        self._parts: list[bytes | memoryview] = [_HEADER]
        self._pos = 0

    def align(self, size: int) -> None:
        """Pad with zeros to a multiple of ``size`` bytes (counted from after the header)."""
        pad = -self._pos % size
        if pad:
            self.put(bytes(pad))

    def put(self, data: bytes | memoryview) -> None:
        """Append ``data`` as it is (the caller has aligned)."""
        self._parts.append(data)
        self._pos += len(data)

    def u32(self, value: int) -> None:
        """Append an aligned uint32 (sequence counts)."""
        self.align(4)
        self.put(_U32.pack(value))

    def string(self, text: str) -> None:
        """Append an aligned string."""
        raw = text.encode()
        self.u32(len(raw) + 1)
        self.put(raw + b"\x00")

    def header(self, t_ns: int, frame_id: str) -> None:
        """Append a std_msgs/Header (stamp ``t_ns``).

        Raises:
            RecordingError: The stamp is negative.
        """
        self.align(4)
        self.put(_header_bytes(t_ns, frame_id))

    def array(self, values: NDArray[np.generic], size: int) -> None:
        """Append a sequence of fixed-size elements held by ``values`` (little-endian, C order),
        aligned to ``size`` when there is at least one."""
        self.u32(values.shape[0])
        if values.shape[0]:
            self.align(size)
            self.put(np.ascontiguousarray(values).data.cast("B"))

    def data(self) -> bytes:
        """The message's bytes."""
        return b"".join(self._parts)


def line_list_marker(
    buf: CdrBuffer,
    t_ns: int,
    frame_id: str,
    ns: str,
    ident: int,
    action: int,
    points: NDArray[np.float64],
    colours: NDArray[np.float32],
) -> None:
    """Append a visualization_msgs/Marker: a LINE_LIST of ``points`` (M, 3) coloured per point
    by ``colours`` (M, 4), pose identity, width 0.01 m, white, forever, no texture or mesh."""
    buf.header(t_ns, frame_id)
    buf.string(ns)
    buf.align(4)
    buf.put(_MARKER_KIND.pack(ident, LINE_LIST, action))
    buf.align(8)
    buf.put(_MARKER_FIXED)
    buf.put(_MARKER_FIXED_TAIL)
    buf.array(points.astype("<f8", copy=False), 8)
    buf.array(colours.astype("<f4", copy=False), 4)
    buf.string("")  # texture_resource
    buf.header(t_ns, frame_id)  # texture (an empty CompressedImage)
    buf.string("")
    buf.u32(0)
    buf.u32(0)  # uv_coordinates
    buf.string("")  # text
    buf.string("")  # mesh_resource
    buf.string("")  # mesh_file (empty)
    buf.u32(0)
    buf.put(b"\x00")  # mesh_use_embedded_materials


def path_message(t_ns: int, frame_id: str, poses: NDArray[np.float64]) -> bytes:
    """A nav_msgs/Path of planar ``poses`` (K, 3) ``(x, y, yaw)``, each stamped like the path.

    Raises:
        RecordingError: A pose is not finite (as the writer refuses it).
    """
    finite = np.isfinite(poses).all(axis=1)
    if not finite.all():
        bad = poses[np.argmin(finite)].tolist()
        msg = f"path pose {bad} is not finite; expected (x, y, yaw) numbers"
        raise RecordingError(msg)
    buf = CdrBuffer()
    buf.header(t_ns, frame_id)
    buf.u32(poses.shape[0])
    for x, y, yaw in poses.tolist():
        buf.header(t_ns, frame_id)
        buf.align(8)
        buf.put(_POSE.pack(x, y, 0.0, 0.0, 0.0, math.sin(yaw / 2.0), math.cos(yaw / 2.0)))
    return buf.data()
