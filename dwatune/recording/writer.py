"""Write real ROS recordings: ROS 1 bags, ROS 2 bags (mcap or sqlite3) and plain MCAP files.

Used by the sample generator and by the tests to make fixtures. Every method takes the receive
time ``t_ns`` (the bag's own timestamp) first; header stamps are separate. Poses are planar
``(x, y, yaw)`` and become quaternions about z; twists are ``(vx, vy, wz)``. Output depends only
on the input (and the library versions): no wall-clock time is written.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from types import TracebackType
from typing import IO, TYPE_CHECKING, Literal, get_args

import numpy as np
from mcap.writer import CompressionType
from mcap.writer import Writer as McapFileWriter
from numpy.typing import ArrayLike
from rosbags import rosbag1, rosbag2
from rosbags.interfaces import (
    Connection,
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2.storage_mcap import McapWriter, Schema, write_schema
from rosbags.rosbag2.storage_sqlite3 import Sqlite3Writer
from rosbags.typesys import Stores, TypesysError, get_types_from_msg, get_typestore
from rosbags.typesys.msg import denormalize_msgtype
from rosbags.typesys.store import Typestore

from dwatune.errors import RecordingError
from dwatune.recording.source import ROS1_TFMESSAGE

if TYPE_CHECKING:
    from rosbags.typesys.store import Msg, Msgarg

Format = Literal["ros1", "ros2-mcap", "ros2-sqlite3", "mcap", "mcap-ros1"]
FORMATS: tuple[Format, ...] = get_args(Format)

# Topics that ROS latches (ROS 1) or offers transient-local (ROS 2).
LATCHED_TOPICS = frozenset({"/tf_static", "/map"})

# rosbags requires a type hash; a type without a definition has none to compute.
_UNKNOWN_RIHS01 = "RIHS01_" + "0" * 64
_MCAP, _SQLITE3 = rosbag2.StoragePlugin.MCAP, rosbag2.StoragePlugin.SQLITE3
_ZSTD = rosbag2.CompressionFormat.ZSTD


class _Sqlite3Storage(Sqlite3Writer):
    """rosbags' sqlite3 storage that records no definition for a type whose text is empty."""

    def add_msgtype(self, connection: Connection) -> None:
        if connection.msgdef.data:
            super().add_msgtype(connection)


class _McapStorage(McapWriter):
    """rosbags' mcap storage that writes an encoding-less schema for a type whose text is empty."""

    def add_msgtype(self, connection: Connection) -> None:
        if connection.msgdef.data:
            super().add_msgtype(connection)
            return
        self.schemas.append(Schema(len(self.schemas) + 1, connection.msgtype, "", ""))
        write_schema(self.chunk.bio, self.schemas[-1])


class _Rosbag2Writer(rosbag2.Writer):
    STORAGE_PLUGINS = {  # noqa: RUF012  (overrides the base class's mapping)
        _SQLITE3: _Sqlite3Storage,
        _MCAP: _McapStorage,
    }


class _BagSink:
    """A rosbags bag writer (ROS 1, or ROS 2 with either storage) and its connections."""

    def __init__(self, path: Path, fmt: Format) -> None:
        self._writer: rosbag1.Writer | _Rosbag2Writer
        if fmt == "ros1":
            self._writer = rosbag1.Writer(path)
            self._writer.set_compression(rosbag1.Writer.CompressionFormat.BZ2)
        elif fmt == "ros2-mcap":
            self._writer = _Rosbag2Writer(path, version=9, storage_plugin=_MCAP)
            self._writer.set_compression(rosbag2.CompressionMode.STORAGE, _ZSTD)
        else:
            self._writer = _Rosbag2Writer(path, version=9, storage_plugin=_SQLITE3)
        self._writer.open()
        self._connections: dict[str, Connection] = {}

    def connect(
        self, topic: str, msgtype: str, msgdef: str | None, digest: str | None, latched: bool
    ) -> None:
        if isinstance(self._writer, rosbag1.Writer):
            if msgdef is None or digest is None:
                raise RecordingError(f"{topic}: a ROS 1 bag needs the definition of {msgtype}")
            conn = self._writer.add_connection(
                topic, msgtype, msgdef=msgdef, md5sum=digest, latching=1 if latched else None
            )
        else:
            durability = QosDurability.TRANSIENT_LOCAL if latched else QosDurability.VOLATILE
            zero = QosTime(0, 0)
            qos = Qos(
                QosHistory.UNKNOWN,
                0,
                QosReliability.RELIABLE,
                durability,
                zero,
                zero,
                QosLiveliness.AUTOMATIC,
                zero,
                False,
            )
            conn = self._writer.add_connection(
                topic,
                msgtype,
                msgdef=msgdef or "",
                rihs01=digest or _UNKNOWN_RIHS01,
                offered_qos_profiles=[qos],
            )
        self._connections[topic] = conn

    def write(self, topic: str, t_ns: int, data: bytes) -> None:
        self._writer.write(self._connections[topic], t_ns, data)

    def close(self) -> None:
        self._writer.close()

    def abort(self) -> None:
        if isinstance(self._writer, rosbag1.Writer):
            self._writer.close()
        else:
            self._writer.abort()


class _McapSink:
    """mcap's own writer: a plain .mcap file with the ROS 1 or ROS 2 profile."""

    def __init__(self, path: Path, ros1: bool) -> None:
        self._ros1 = ros1
        self._stream: IO[bytes] = path.open("xb")
        self._writer = McapFileWriter(self._stream, compression=CompressionType.ZSTD)
        self._writer.start(profile="ros1" if ros1 else "ros2", library="dwatune")
        self._schemas: dict[tuple[str, str | None], int] = {}
        self._channels: dict[str, int] = {}
        self._sequence: dict[str, int] = {}

    def connect(
        self, topic: str, msgtype: str, msgdef: str | None, digest: str | None, latched: bool
    ) -> None:
        key = (msgtype, msgdef)
        if key not in self._schemas:
            name = denormalize_msgtype(msgtype) if self._ros1 else msgtype
            encoding = "" if msgdef is None else ("ros1msg" if self._ros1 else "ros2msg")
            data = (msgdef or "").encode()
            self._schemas[key] = self._writer.register_schema(name, encoding, data)
        metadata = {"latching": "1"} if self._ros1 and latched else {}
        encoding = "ros1" if self._ros1 else "cdr"
        self._channels[topic] = self._writer.register_channel(
            topic, encoding, self._schemas[key], metadata
        )
        self._sequence[topic] = 0

    def write(self, topic: str, t_ns: int, data: bytes) -> None:
        self._writer.add_message(self._channels[topic], t_ns, data, t_ns, self._sequence[topic])
        self._sequence[topic] += 1

    def close(self) -> None:
        try:
            self._writer.finish()  # type: ignore[no-untyped-call]
        finally:
            self._stream.close()

    abort = close


def _pose(value: ArrayLike, what: str, finite: bool = True) -> tuple[float, float, float]:
    arr = np.asarray(value, dtype=np.float64)
    if arr.shape != (3,) or (finite and not np.all(np.isfinite(arr))):
        raise RecordingError(f"{what} must be 3 finite numbers (x, y, yaw), got {value!r}")
    return float(arr[0]), float(arr[1]), float(arr[2])


class RecordingWriter:
    """A recording being written; use it as a context manager, which closes it.

    ``fmt`` picks the container (see :data:`Format`). The path must not exist. Connections are
    made at the first message of a topic; a topic keeps the type of its first message. With
    ``with_definitions=False`` (ROS 2 bags only) no message definitions are stored, as in
    Humble-era bags, so readers must know the types from a distro's typestore. With
    ``finite=False`` poses and twists may hold NaN or inf, to write the bad data that robots
    sometimes record.
    """

    def __init__(
        self, path: Path, fmt: Format, *, with_definitions: bool = True, finite: bool = True
    ) -> None:
        if fmt not in FORMATS:
            raise RecordingError(f"unknown recording format {fmt!r}; expected one of {FORMATS}")
        if not with_definitions and fmt not in ("ros2-sqlite3", "ros2-mcap"):
            raise RecordingError(f"{fmt}: only ROS 2 bags can be written without definitions")
        path = Path(path)
        if path.exists():
            raise RecordingError(f"{path} exists already; not overwriting it")
        self.output = path
        self.format = fmt
        self._ros1 = fmt in ("ros1", "mcap-ros1")
        self._with_definitions = with_definitions
        self._finite = finite
        self._store: Typestore = get_typestore(
            Stores.ROS1_NOETIC if self._ros1 else Stores.ROS2_HUMBLE
        )
        if self._ros1:
            self._store.register(get_types_from_msg(ROS1_TFMESSAGE, "tf2_msgs/msg/TFMessage"))
        self._topics: dict[str, str] = {}
        self._seq: dict[str, int] = {}
        self._sink: _BagSink | _McapSink | None = None
        try:
            ros1 = fmt == "mcap-ros1"
            self._sink = _McapSink(path, ros1) if fmt.startswith("mcap") else _BagSink(path, fmt)
        except (rosbag1.WriterError, rosbag2.WriterError, OSError) as err:
            raise RecordingError(f"cannot create {path}: {err}") from err

    def __enter__(self) -> RecordingWriter:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        if exc_type is None:
            self.close()
        elif self._sink is not None:
            sink, self._sink = self._sink, None
            sink.abort()

    def close(self) -> None:
        """Finish the file: write its indexes and summary. Closing twice is harmless."""
        if self._sink is not None:
            sink, self._sink = self._sink, None
            sink.close()

    # -- messages -------------------------------------------------------------------------------

    def odometry(
        self,
        topic: str,
        t_ns: int,
        *,
        stamp_ns: int,
        frame_id: str,
        child_frame_id: str,
        pose: ArrayLike,
        twist: ArrayLike,
    ) -> None:
        """Write a nav_msgs/Odometry; ``twist`` is ``(vx, vy, wz)`` in ``child_frame_id``."""
        cov = np.zeros(36)
        p = self.new("geometry_msgs/msg/PoseWithCovariance", pose=self._pose(pose), covariance=cov)
        v = self.new(
            "geometry_msgs/msg/TwistWithCovariance", twist=self._twist(twist), covariance=cov
        )
        header = self._header(topic, stamp_ns, frame_id)
        msgtype = "nav_msgs/msg/Odometry"
        self._send(
            topic, t_ns, msgtype, header=header, child_frame_id=child_frame_id, pose=p, twist=v
        )

    def laser_scan(
        self,
        topic: str,
        t_ns: int,
        *,
        stamp_ns: int,
        frame_id: str,
        angle_min: float,
        angle_increment: float,
        range_min: float,
        range_max: float,
        ranges: ArrayLike,
    ) -> None:
        """Write a sensor_msgs/LaserScan whose last beam is at ``angle_min + (n-1)*increment``."""
        values = np.asarray(ranges, dtype=np.float32)
        if values.ndim != 1 or values.size == 0:
            raise RecordingError(f"{topic}: ranges must be a non-empty 1-D array")
        self._send(
            topic,
            t_ns,
            "sensor_msgs/msg/LaserScan",
            header=self._header(topic, stamp_ns, frame_id),
            angle_min=float(angle_min),
            angle_max=float(angle_min + (values.size - 1) * angle_increment),
            angle_increment=float(angle_increment),
            time_increment=0.0,
            scan_time=0.0,
            range_min=float(range_min),
            range_max=float(range_max),
            ranges=values,
            intensities=np.zeros(0, dtype=np.float32),
        )

    def path(
        self, topic: str, t_ns: int, *, stamp_ns: int, frame_id: str, poses: ArrayLike
    ) -> None:
        """Write a nav_msgs/Path; every pose gets the path's ``frame_id`` and stamp."""
        arr = np.asarray(poses, dtype=np.float64)
        if arr.ndim != 2 or arr.shape[1] != 3:
            raise RecordingError(f"{topic}: poses must be an (N, 3) array, got {arr.shape}")
        header = self._header(topic, stamp_ns, frame_id)
        stamped = [
            self.new("geometry_msgs/msg/PoseStamped", header=header, pose=self._pose(p))
            for p in arr
        ]
        self._send(topic, t_ns, "nav_msgs/msg/Path", header=header, poses=stamped)

    def twist(self, topic: str, t_ns: int, twist: ArrayLike) -> None:
        """Write an unstamped geometry_msgs/Twist ``(vx, vy, wz)``."""
        self._emit(topic, "geometry_msgs/msg/Twist", t_ns, self._serialize(self._twist(twist)))

    def twist_stamped(
        self, topic: str, t_ns: int, *, stamp_ns: int, frame_id: str, twist: ArrayLike
    ) -> None:
        """Write a geometry_msgs/TwistStamped ``(vx, vy, wz)`` in ``frame_id``."""
        header = self._header(topic, stamp_ns, frame_id)
        msgtype = "geometry_msgs/msg/TwistStamped"
        self._send(topic, t_ns, msgtype, header=header, twist=self._twist(twist))

    def pose_stamped(
        self, topic: str, t_ns: int, *, stamp_ns: int, frame_id: str, pose: ArrayLike
    ) -> None:
        """Write a geometry_msgs/PoseStamped."""
        header = self._header(topic, stamp_ns, frame_id)
        self._send(
            topic, t_ns, "geometry_msgs/msg/PoseStamped", header=header, pose=self._pose(pose)
        )

    def tf(
        self, topic: str, t_ns: int, transforms: Sequence[tuple[int, str, str, ArrayLike]]
    ) -> None:
        """Write a tf2_msgs/TFMessage of ``(stamp_ns, parent, child, (x, y, yaw))`` transforms."""
        items: list[Msg] = []
        for stamp_ns, parent, child, pose in transforms:
            x, y, yaw = _pose(pose, f"{topic} transform {parent}->{child}", self._finite)
            shift = self.new("geometry_msgs/msg/Vector3", x=x, y=y, z=0.0)
            turn = self._quaternion(yaw)
            tf = self.new("geometry_msgs/msg/Transform", translation=shift, rotation=turn)
            header = self._header(topic, stamp_ns, parent)
            msgtype = "geometry_msgs/msg/TransformStamped"
            items.append(self.new(msgtype, header=header, child_frame_id=child, transform=tf))
        self._send(topic, t_ns, "tf2_msgs/msg/TFMessage", transforms=items)

    def occupancy_grid(
        self,
        topic: str,
        t_ns: int,
        *,
        stamp_ns: int,
        frame_id: str,
        resolution: float,
        origin: ArrayLike,
        data: ArrayLike,
    ) -> None:
        """Write a nav_msgs/OccupancyGrid; ``data`` is int8 (H, W) with row 0 at the origin's y."""
        cells = np.asarray(data)
        if cells.ndim != 2 or cells.size == 0 or cells.min() < -128 or cells.max() > 127:
            raise RecordingError(f"{topic}: data must be a non-empty (H, W) array of int8 values")
        info = self.new(
            "nav_msgs/msg/MapMetaData",
            map_load_time=self._stamp(stamp_ns),
            resolution=float(resolution),
            width=cells.shape[1],
            height=cells.shape[0],
            origin=self._pose(origin),
        )
        header = self._header(topic, stamp_ns, frame_id)
        flat = np.ascontiguousarray(cells, dtype=np.int8).reshape(-1)
        self._send(topic, t_ns, "nav_msgs/msg/OccupancyGrid", header=header, info=info, data=flat)

    def raw(
        self, topic: str, msgtype: str, t_ns: int, data: bytes, *, msgdef: str | None = None
    ) -> None:
        """Write already-serialized ``data`` of type ``msgtype`` (e.g. a custom type).

        ``msgdef`` is the type's own ``.msg`` text; it is registered so that the full
        definition is recorded. Without it no definition is recorded (not possible in ROS 1 bags).
        """
        if topic not in self._topics and msgdef is not None:
            try:
                self._store.register(get_types_from_msg(msgdef, msgtype))
            except TypesysError as err:
                raise RecordingError(f"{topic}: bad definition of {msgtype}: {err}") from err
        self._emit(topic, msgtype, t_ns, bytes(data), known=msgdef is not None)

    # -- helpers --------------------------------------------------------------------------------

    def new(self, typename: str, **fields: Msgarg) -> Msg:
        """Return a message object of ``typename`` (for :meth:`message`)."""
        return self._store.types[typename](**fields)

    def _stamp(self, stamp_ns: int) -> Msg:
        if stamp_ns < 0:
            raise RecordingError(f"negative header stamp {stamp_ns}")
        sec, nanosec = divmod(int(stamp_ns), 1_000_000_000)
        return self.new("builtin_interfaces/msg/Time", sec=sec, nanosec=nanosec)

    def _header(self, topic: str, stamp_ns: int, frame_id: str) -> Msg:
        stamp = self._stamp(stamp_ns)
        if self._ros1:
            seq = self._seq.get(topic, 0)
            return self.new("std_msgs/msg/Header", seq=seq, stamp=stamp, frame_id=frame_id)
        return self.new("std_msgs/msg/Header", stamp=stamp, frame_id=frame_id)

    def _quaternion(self, yaw: float) -> Msg:
        z, w = math.sin(yaw / 2.0), math.cos(yaw / 2.0)
        return self.new("geometry_msgs/msg/Quaternion", x=0.0, y=0.0, z=z, w=w)

    def _pose(self, value: ArrayLike) -> Msg:
        x, y, yaw = _pose(value, "pose", self._finite)
        position = self.new("geometry_msgs/msg/Point", x=x, y=y, z=0.0)
        return self.new(
            "geometry_msgs/msg/Pose", position=position, orientation=self._quaternion(yaw)
        )

    def _twist(self, value: ArrayLike) -> Msg:
        vx, vy, wz = _pose(value, "twist", self._finite)
        linear = self.new("geometry_msgs/msg/Vector3", x=vx, y=vy, z=0.0)
        angular = self.new("geometry_msgs/msg/Vector3", x=0.0, y=0.0, z=wz)
        return self.new("geometry_msgs/msg/Twist", linear=linear, angular=angular)

    def _serialize(self, msg: Msg) -> bytes:
        if self._ros1:
            return bytes(self._store.serialize_ros1(msg, msg.__msgtype__))
        return bytes(self._store.serialize_cdr(msg, msg.__msgtype__, little_endian=True))

    def message(self, topic: str, t_ns: int, typename: str, **fields: Msgarg) -> None:
        """Write a message of any type the typestore knows, built from ``fields``."""
        self._send(topic, t_ns, typename, **fields)

    def _send(self, topic: str, t_ns: int, typename: str, **fields: Msgarg) -> None:
        data = self._serialize(self.new(typename, **fields))
        self._emit(topic, typename, t_ns, data)

    def _emit(
        self, topic: str, msgtype: str, t_ns: int, data: bytes, *, known: bool = True
    ) -> None:
        if self._sink is None:
            raise RecordingError(f"{self.output} is closed; cannot write {topic}")
        if t_ns < 0:
            raise RecordingError(f"{topic}: negative receive time {t_ns}")
        have = self._topics.get(topic)
        if have is None:
            msgdef, digest = self._definition(msgtype) if known else (None, None)
            self._sink.connect(topic, msgtype, msgdef, digest, topic in LATCHED_TOPICS)
            self._topics[topic] = msgtype
        elif have != msgtype:
            raise RecordingError(f"topic {topic} has type {have}, cannot write a {msgtype}")
        self._sink.write(topic, t_ns, data)
        self._seq[topic] = self._seq.get(topic, 0) + 1

    def _definition(self, msgtype: str) -> tuple[str | None, str]:
        if self._ros1:
            return self._store.generate_msgdef(msgtype)
        digest = self._store.hash_rihs01(msgtype)
        if not self._with_definitions:
            return None, digest
        return self._store.generate_msgdef(msgtype, ros_version=2)[0], digest
