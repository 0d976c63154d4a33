"""Decoded topics as arrays: what a recording holds once the topics in use are read.

Each ``*Stream`` is frozen and keeps one row per message, sorted by receive time, with both the
receive time and the header stamp (0 where the message has none or it is unset). The clock that
turns them into one time line is applied later (:mod:`dwatune.recording.clock`), so the same
streams serve either clock. The ``_Builder`` classes accumulate rows from decoded messages in
typed ``array.array`` buffers: a read makes no Python object per message or transform but the
arrays a message brings (a scan's beams, a path's poses); frames of transforms are small
integer codes into a table of names.
"""

from __future__ import annotations

from array import array
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dwatune.errors import RecordingError
from dwatune.geometry import yaw_from_quaternion

I64 = NDArray[np.int64]
F64 = NDArray[np.float64]
F32 = NDArray[np.float32]
I32 = NDArray[np.int32]


def stamp_ns(header: Any) -> int:
    """Nanoseconds of a header's stamp (0 means unset)."""
    stamp = header.stamp
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def frame_name(frame_id: str) -> str:
    """A tf frame name without the leading slash ROS 1 allowed (``/odom`` is ``odom``)."""
    return frame_id.lstrip("/")


def pose_xyyaw(pose: Any) -> tuple[float, float, float]:
    """``(x, y, yaw)`` of a geometry_msgs/Pose."""
    q = pose.orientation
    yaw = float(yaw_from_quaternion(q.x, q.y, q.z, q.w))
    return float(pose.position.x), float(pose.position.y), yaw


def _check_times(receive: I64, stamp: I64) -> None:
    if receive.shape != stamp.shape or receive.ndim != 1:
        msg = f"receive {receive.shape} and stamp {stamp.shape} must be equal 1-D arrays"
        raise ValueError(msg)


@dataclass(frozen=True, slots=True)
class OdomStream:
    """nav_msgs/Odometry: pose in ``frame_id``, twist in ``child_frame_id`` (the robot base)."""

    topic: str
    frame_id: str
    child_frame_id: str
    receive: I64
    stamp: I64
    pose: F64  # (N, 3) x, y, yaw
    twist: F64  # (N, 3) vx, vy, omega

    def __post_init__(self) -> None:
        _check_times(self.receive, self.stamp)
        n = self.receive.shape[0]
        if self.pose.shape != (n, 3) or self.twist.shape != (n, 3):
            msg = f"pose {self.pose.shape} and twist {self.twist.shape} must be ({n}, 3)"
            raise ValueError(msg)


@dataclass(frozen=True, slots=True)
class ScanStream:
    """sensor_msgs/LaserScan of one scanner. ``ranges[i]`` has the beams of message ``i``."""

    topic: str
    frame_id: str
    receive: I64
    stamp: I64
    angle_min: F64
    angle_increment: F64
    range_min: F64
    range_max: F64
    ranges: tuple[F32, ...]

    def __post_init__(self) -> None:
        _check_times(self.receive, self.stamp)
        n = self.receive.shape[0]
        for name in ("angle_min", "angle_increment", "range_min", "range_max"):
            if getattr(self, name).shape != (n,):
                msg = f"{name} must have shape ({n},)"
                raise ValueError(msg)
        if len(self.ranges) != n:
            msg = f"ranges must hold {n} scans, not {len(self.ranges)}"
            raise ValueError(msg)


@dataclass(frozen=True, slots=True)
class PoseListStream:
    """nav_msgs/Path (``poses[i]`` is (K, 3)) or single poses (``poses[i]`` is (1, 3))."""

    topic: str
    receive: I64
    stamp: I64
    frame_ids: tuple[str, ...]
    poses: tuple[F64, ...]

    def __post_init__(self) -> None:
        _check_times(self.receive, self.stamp)
        n = self.receive.shape[0]
        if len(self.frame_ids) != n or len(self.poses) != n:
            msg = f"frame_ids and poses must hold {n} entries"
            raise ValueError(msg)
        for p in self.poses:
            if p.ndim != 2 or p.shape[1] != 3:
                msg = f"each pose list must be (K, 3), got {p.shape}"
                raise ValueError(msg)


@dataclass(frozen=True, slots=True)
class TwistStream:
    """geometry_msgs/Twist or TwistStamped: the recorded commands (``stamp`` 0 if unstamped)."""

    topic: str
    stamped: bool
    receive: I64
    stamp: I64
    twist: F64  # (N, 3) vx, vy, omega

    def __post_init__(self) -> None:
        _check_times(self.receive, self.stamp)
        if self.twist.shape != (self.receive.shape[0], 3):
            msg = f"twist must be ({self.receive.shape[0]}, 3), got {self.twist.shape}"
            raise ValueError(msg)


@dataclass(frozen=True, slots=True)
class TfStream:
    """Every transform of ``/tf`` or ``/tf_static``, one row per transform (not per message).

    Row ``i`` is the pose of frame ``frames[child[i]]`` in frame ``frames[parent[i]]``.
    """

    static: bool
    receive: I64
    stamp: I64
    frames: tuple[str, ...]
    """The frame names the codes in ``parent`` and ``child`` stand for."""
    parent: I32
    child: I32
    pose: F64  # (N, 3)

    def __post_init__(self) -> None:
        _check_times(self.receive, self.stamp)
        n = self.receive.shape[0]
        if self.parent.shape != (n,) or self.child.shape != (n,) or self.pose.shape != (n, 3):
            msg = f"parent, child and pose must hold {n} transforms"
            raise ValueError(msg)
        for codes in (self.parent, self.child):
            if n and not (
                codes.dtype == np.int32 and 0 <= codes.min() <= codes.max() < len(self.frames)
            ):
                msg = f"frame codes must be int32 indices into the {len(self.frames)} frames"
                raise ValueError(msg)


@dataclass(frozen=True, slots=True)
class GridMessage:
    """One nav_msgs/OccupancyGrid: ``data`` int8 (H, W), row 0 at the origin's y."""

    receive: int
    stamp: int
    frame_id: str
    resolution: float
    origin: F64  # (3,)
    data: NDArray[np.int8]


def _xyq(pose: Any) -> tuple[float, float, float, float, float, float]:
    """``(x, y, qx, qy, qz, qw)`` of a geometry_msgs/Pose; yaw is computed later, in bulk."""
    p, q = pose.position, pose.orientation
    return (p.x, p.y, q.x, q.y, q.z, q.w)


def _to_xyyaw(xyq: F64) -> F64:
    """(N, 6) ``[x, y, qx, qy, qz, qw]`` rows to (N, 3) ``[x, y, yaw]``."""
    q = xyq[:, 2:6]
    yaw = yaw_from_quaternion(q[:, 0], q[:, 1], q[:, 2], q[:, 3])
    return np.column_stack([xyq[:, 0], xyq[:, 1], yaw]).reshape(-1, 3)


def _ints() -> array[int]:
    return array("q")


def _floats() -> array[float]:
    return array("d")


def _copy(values: array[Any], dtype: type[np.generic]) -> NDArray[Any]:
    """The values of a typed buffer as a numpy array of their own (the buffer stays free)."""
    return np.frombuffer(values, dtype).copy()


@dataclass(slots=True)
class _Times:
    receive: array[int] = field(default_factory=_ints)
    stamp: array[int] = field(default_factory=_ints)

    def add(self, receive: int, stamp: int) -> None:
        self.receive.append(receive)
        self.stamp.append(stamp)

    def arrays(self) -> tuple[I64, I64]:
        return _copy(self.receive, np.int64), _copy(self.stamp, np.int64)


@dataclass(slots=True)
class _Names:
    """Frame names as given (``/odom``) to their normalised form (``odom``) and its code."""

    codes: dict[str, int] = field(default_factory=dict)
    names: dict[str, int] = field(default_factory=dict)

    def code(self, frame_id: str) -> int:
        """The code of ``frame_id``'s normalised name (the next free code for a new name)."""
        code = self.codes.get(frame_id)
        if code is None:
            name = frame_name(frame_id)
            code = self.codes[frame_id] = self.names.setdefault(name, len(self.names))
        return code

    def table(self) -> tuple[str, ...]:
        return tuple(self.names)


@dataclass(slots=True)
class OdomBuilder:
    """Accumulates nav_msgs/Odometry messages into an :class:`OdomStream`."""

    topic: str
    times: _Times = field(default_factory=_Times)
    rows: array[float] = field(default_factory=_floats)
    frames: tuple[str, str] = ("", "")

    def add(self, receive: int, msg: Any) -> None:
        """Add a decoded message."""
        lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
        self.add_fields(
            receive,
            stamp_ns(msg.header),
            msg.header.frame_id,
            msg.child_frame_id,
            _xyq(msg.pose.pose),
            (lin.x, lin.y, ang.z),
        )

    def add_fields(
        self, receive: int, stamp: int, frame_id: str, child: str, xyq: Any, twist: Any
    ) -> None:
        """Add one message given as its fields (see :mod:`dwatune.recording.fastdecode`)."""
        if not self.rows:
            self.frames = (frame_name(frame_id), frame_name(child))
        self.times.add(receive, stamp)
        self.rows.extend(xyq)
        self.rows.extend(twist)

    def build(self) -> OdomStream:
        receive, stamp = self.times.arrays()
        rows = _copy(self.rows, np.float64).reshape(-1, 9)
        return OdomStream(self.topic, *self.frames, receive, stamp, _to_xyyaw(rows), rows[:, 6:])


@dataclass(slots=True)
class ScanBuilder:
    """Accumulates sensor_msgs/LaserScan messages into a :class:`ScanStream`."""

    topic: str
    times: _Times = field(default_factory=_Times)
    scalars: array[float] = field(default_factory=_floats)
    """angle_min, angle_increment, range_min, range_max of each message in turn."""
    ranges: list[F32] = field(default_factory=list)
    frame_id: str = ""

    def add(self, receive: int, msg: Any) -> None:
        """Add a decoded message."""
        self.add_fields(
            receive,
            stamp_ns(msg.header),
            msg.header.frame_id,
            msg.angle_min,
            msg.angle_increment,
            msg.range_min,
            msg.range_max,
            msg.ranges,
        )

    def add_fields(
        self,
        receive: int,
        stamp: int,
        frame_id: str,
        angle_min: float,
        angle_increment: float,
        range_min: float,
        range_max: float,
        ranges: F32,
    ) -> None:
        """Add one message given as its fields."""
        if not self.ranges:
            self.frame_id = frame_name(frame_id)
        self.times.add(receive, stamp)
        self.scalars.extend((angle_min, angle_increment, range_min, range_max))
        # A copy: a view would keep the message's whole (decompressed chunk) buffer alive.
        self.ranges.append(np.array(ranges, dtype=np.float32))

    def build(self) -> ScanStream:
        receive, stamp = self.times.arrays()
        s = _copy(self.scalars, np.float64).reshape(-1, 4)
        return ScanStream(
            self.topic, self.frame_id, receive, stamp, s[:, 0], s[:, 1], s[:, 2], s[:, 3],
            tuple(self.ranges),
        )  # fmt: skip


_NO_XYQ = np.zeros((0, 6))
_NO_XYQ.setflags(write=False)


@dataclass(slots=True)
class PathBuilder:
    """Accumulates nav_msgs/Path (or PoseStamped when ``single``) into a :class:`PoseListStream`."""

    topic: str
    single: bool = False
    keep_poses: bool = True
    """False keeps each message's time and frame but not its poses (an empty array instead),
    except for a message with NaN or infinite poses, so that it can still be refused."""
    times: _Times = field(default_factory=_Times)
    frames: list[str] = field(default_factory=list)
    poses: list[F64] = field(default_factory=list)
    names: dict[str, str] = field(default_factory=dict)
    """Each frame id seen to its normalised name: messages of one frame share one string."""

    def add(self, receive: int, msg: Any) -> None:
        """Add a decoded message."""
        if self.single:
            rows, first = [_xyq(msg.pose)], ""
        else:
            rows = [_xyq(p.pose) for p in msg.poses]
            first = msg.poses[0].header.frame_id if msg.poses else ""
        xyq = np.asarray(rows, np.float64).reshape(-1, 6)
        self.add_fields(receive, stamp_ns(msg.header), msg.header.frame_id, first, xyq)

    def add_fields(
        self, receive: int, stamp: int, frame_id: str, first_pose_frame: str, xyq: F64
    ) -> None:
        """Add one message given as its fields; a path without a frame takes its first pose's."""
        self.times.add(receive, stamp)
        frame = frame_id or first_pose_frame
        name = self.names.get(frame)
        if name is None:
            name = self.names[frame] = frame_name(frame)
        self.frames.append(name)
        if self.keep_poses or not np.isfinite(_to_xyyaw(xyq)).all():
            self.poses.append(xyq)
        else:
            self.poses.append(_NO_XYQ)

    def build(self) -> PoseListStream:
        receive, stamp = self.times.arrays()
        sizes = [p.shape[0] for p in self.poses]
        flat = _to_xyyaw(np.concatenate(self.poses)) if self.poses else np.zeros((0, 3))
        poses = tuple(np.split(flat, np.cumsum(sizes)[:-1])) if self.poses else ()
        return PoseListStream(self.topic, receive, stamp, tuple(self.frames), poses)


@dataclass(slots=True)
class TwistBuilder:
    """Accumulates Twist or TwistStamped messages into a :class:`TwistStream`."""

    topic: str
    stamped: bool
    times: _Times = field(default_factory=_Times)
    rows: array[float] = field(default_factory=_floats)

    def add(self, receive: int, msg: Any) -> None:
        """Add a decoded message."""
        twist = msg.twist if self.stamped else msg
        self.times.add(receive, stamp_ns(msg.header) if self.stamped else 0)
        self.rows.extend((twist.linear.x, twist.linear.y, twist.angular.z))

    def build(self) -> TwistStream:
        receive, stamp = self.times.arrays()
        rows = _copy(self.rows, np.float64).reshape(-1, 3)
        return TwistStream(self.topic, self.stamped, receive, stamp, rows)


@dataclass(slots=True)
class TfBuilder:
    """Accumulates tf2_msgs/TFMessage transforms into a :class:`TfStream`."""

    static: bool
    receive: array[int] = field(default_factory=_ints)
    """Receive time of each message."""
    counts: array[int] = field(default_factory=_ints)
    """Transforms in each message."""
    stamps: array[int] = field(default_factory=_ints)
    parent: array[int] = field(default_factory=lambda: array("i"))
    child: array[int] = field(default_factory=lambda: array("i"))
    rows: array[float] = field(default_factory=_floats)
    names: _Names = field(default_factory=_Names)

    def add(self, receive: int, msg: Any) -> None:
        """Add a decoded message."""
        trs = msg.transforms
        stamps = np.asarray([stamp_ns(tr.header) for tr in trs], np.int64)
        parents = [tr.header.frame_id for tr in trs]
        children = [tr.child_frame_id for tr in trs]
        xyq = np.asarray(
            [
                (t.x, t.y, q.x, q.y, q.z, q.w)
                for t, q in ((tr.transform.translation, tr.transform.rotation) for tr in trs)
            ],
            np.float64,
        ).reshape(-1, 6)
        self.add_fields(receive, stamps, parents, children, xyq)

    def add_fields(
        self, receive: int, stamps: I64, parents: list[str], children: list[str], xyq: F64
    ) -> None:
        """Add one message given as its fields: one entry per transform."""
        self.receive.append(receive)
        self.counts.append(stamps.shape[0])
        self.stamps.frombytes(np.ascontiguousarray(stamps, np.int64).tobytes())
        code = self.names.code
        self.parent.extend([code(p) for p in parents])
        self.child.extend([code(c) for c in children])
        self.rows.frombytes(np.ascontiguousarray(xyq, np.float64).tobytes())

    def build(self) -> TfStream:
        counts = _copy(self.counts, np.int64)
        return TfStream(
            self.static,
            np.repeat(_copy(self.receive, np.int64), counts),
            _copy(self.stamps, np.int64),
            self.names.table(),
            _copy(self.parent, np.int32),
            _copy(self.child, np.int32),
            _to_xyyaw(_copy(self.rows, np.float64).reshape(-1, 6)),
        )


def grid_message(receive: int, msg: Any) -> GridMessage:
    """Convert a nav_msgs/OccupancyGrid into a :class:`GridMessage`."""
    info = msg.info
    cells = np.asarray(msg.data, dtype=np.int8)
    if cells.size != int(info.height) * int(info.width):
        text = f"an OccupancyGrid has {cells.size} cells, not {info.width} x {info.height}"
        raise RecordingError(text)
    data = cells.reshape(int(info.height), int(info.width))
    origin = np.asarray(pose_xyyaw(info.origin), np.float64)
    return GridMessage(
        receive,
        stamp_ns(msg.header),
        frame_name(msg.header.frame_id),
        float(info.resolution),
        origin,
        data,
    )
