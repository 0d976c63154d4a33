"""What the simulated robot publishes, as a reader of its recording decodes it, and the frames
the tick engine plans on.

A move_base node sees the robot only through its messages; so does the simulator's planner.
The robot publishes, at every event (a scan or a control tick), ``/odom`` and
``odom -> base_link`` on ``/tf``, stamped with the event's time; ``map -> odom`` on ``/tf`` at
each control tick; each scan on ``/scan``; each global plan on ``/plan`` (map frame); the
command sent to the base on ``/cmd_vel`` at each tick; and once, at the start, ``/tf_static``
(``base_link -> laser``), ``/map`` and the goal (``/move_base_simple/goal``).

:class:`Published` keeps each message as :mod:`dwatune.recording` reads it back: scan
geometry as float32, every yaw through its quaternion, scan origins and plans moved into
``odom`` by the transforms published so far, looked up as a
:class:`~dwatune.recording.tf.TfBuffer` over them does (lookups fall on published stamps, so
only the last two transforms of an edge matter): the same arithmetic on one time, in floats
(the tests compare the two on many inputs). Its :meth:`Published.frame` is a tick's
:class:`~dwatune.types.Frame`, made from those, so a replay of the run's recording plans on the
same frames, bit for bit, and a planner's commands in the replay are the simulation's.

With a :class:`~dwatune.recording.writer.RecordingWriter` every message is also written
(receive time = header stamp), with dwatune's decision topics at each planned tick:
``/dwatune/cmd_vel`` (TwistStamped in base_link: the planner's command), ``/dwatune/status``
(std_msgs/String: ``status mode``) and ``/dwatune/local_plan`` (Path in odom: the chosen
rollout, when the planner has one).
"""

from __future__ import annotations

import math
from bisect import bisect_left
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from dwatune.errors import RecordingError
from dwatune.geometry import compose, yaw_from_quaternion
from dwatune.recording.tf import Edge, TfBuffer
from dwatune.recording.writer import Format, RecordingWriter
from dwatune.simulate.config import LaserSpec
from dwatune.simulate.world import OccupancyMap
from dwatune.types import F64, Decision, Frame, Path2D, Scan

ODOM, BASE, MAP = "odom", "base_link", "map"
SCAN_TOPIC, PLAN_TOPIC, CMD_TOPIC = "/scan", "/plan", "/cmd_vel"
GOAL_TOPIC = "/move_base_simple/goal"
DECISION_CMD, DECISION_STATUS = "/dwatune/cmd_vel", "/dwatune/status"
LOCAL_PLAN = "/dwatune/local_plan"
SIM_START_NS = 1_700_000_000 * 1_000_000_000
"""Where a simulation's clock starts (a header stamp of 0 would read as unset)."""

FORMATS: dict[str, Format] = {".bag": "ros1", ".mcap": "mcap"}


def open_writer(path: Path) -> RecordingWriter:
    """A writer for ``path``: a ROS 1 bag for ``.bag``, a plain MCAP (ROS 2) for ``.mcap``.

    Raises:
        RecordingError: Another suffix, or the file exists or cannot be made.
    """
    fmt = FORMATS.get(path.suffix.lower())
    if fmt is None:
        msg = f"--record {path}: expected a .bag or .mcap file name"
        raise RecordingError(msg)
    return RecordingWriter(path, fmt)


def decoded_yaw(yaw: ArrayLike) -> F64:
    """``yaw`` after the writer's quaternion (``sin``, ``cos`` of the half angle, as it
    computes them) and the reader's :func:`~dwatune.geometry.yaw_from_quaternion`."""
    y = np.asarray(yaw, dtype=np.float64).reshape(-1)
    if y.shape[0] > 1:
        # A plan's yaws repeat (navfn's are 0 but the goal's): each distinct one once, told
        # apart by its bits so that -0.0 stays -0.0.
        bits, where = np.unique(y.view(np.int64), return_inverse=True)
        return _decoded_each(bits.view(np.float64))[where.reshape(-1)]
    return _decoded_each(y)


def _decoded_each(y: F64) -> F64:
    z = np.array([math.sin(v / 2.0) for v in y.tolist()])
    w = np.array([math.cos(v / 2.0) for v in y.tolist()])
    return np.asarray(yaw_from_quaternion(0.0, 0.0, z, w))


def decoded_poses(poses: ArrayLike) -> F64:
    """Poses (N, 3) as a reader gets them back from messages (the yaw through its quaternion)."""
    p = np.array(poses, dtype=np.float64).reshape(-1, 3)
    p[:, 2] = decoded_yaw(p[:, 2])
    return p


Pose = tuple[float, float, float]
_ZERO: Pose = (0.0, 0.0, 0.0)
_TOLERANCE_NS = 200_000_000  # TfBuffer's default


def _decoded(pose: ArrayLike) -> Pose:
    """One pose as :func:`decoded_poses` gives it back."""
    x, y, yaw = np.asarray(pose, dtype=np.float64).tolist()
    z, w = math.sin(yaw / 2.0), math.cos(yaw / 2.0)
    return x, y, float(np.arctan2(2.0 * (w * z + 0.0 * 0.0), 1.0 - 2.0 * (0.0 * 0.0 + z * z)))


def _wrap(a: float) -> float:
    """:func:`~dwatune.geometry.wrap_angle` of one float (the same IEEE operations)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def _compose(a: Pose, b: Pose) -> Pose:
    """:func:`~dwatune.geometry.compose` of one pose by one, as on (1, 3) arrays."""
    c, s = float(np.cos(a[2])), float(np.sin(a[2]))
    return a[0] + c * b[0] - s * b[1], a[1] + s * b[0] + c * b[1], _wrap(a[2] + b[2])


def _inverse(a: Pose) -> Pose:
    """:func:`~dwatune.geometry.inverse` of one pose, as on a (1, 3) array."""
    c, s = float(np.cos(a[2])), float(np.sin(a[2]))
    return -(c * a[0] + s * a[1]), s * a[0] - c * a[1], _wrap(-a[2])


def _edge_at(entries: list[tuple[int, Pose]], t_ns: int) -> Pose | None:
    """:meth:`~dwatune.recording.tf.Edge.at_many` of a dynamic edge at one time (None where it
    is not known)."""
    times = [t for t, _ in entries]
    last = len(times) - 1
    if not times[0] - _TOLERANCE_NS <= t_ns <= times[last] + _TOLERANCE_NS:
        return None
    hi = min(max(bisect_left(times, t_ns), 0), last)
    lo = min(max(hi - 1, 0), last)
    span = float(times[hi] - times[lo])
    ratio = min(max((t_ns - times[lo]) / span if span > 0 else 0.0, 0.0), 1.0)
    a, b = entries[lo][1], entries[hi][1]
    return (
        a[0] + ratio * (b[0] - a[0]),
        a[1] + ratio * (b[1] - a[1]),
        _wrap(a[2] + ratio * _wrap(b[2] - a[2])),
    )


def _f32(value: float) -> float:
    return float(np.float32(value))


class Published:
    """The robot's messages so far, decoded, and the frames made from them (module docstring).

    ``writer`` (optional) receives every message as it is published.
    """

    def __init__(self, laser: LaserSpec, writer: RecordingWriter | None = None) -> None:
        self.laser = laser
        self.writer = writer
        self._mount = _decoded(laser.pose)
        self._dynamic: dict[str, tuple[str, list[tuple[int, Pose]]]] = {
            BASE: (ODOM, []),
            ODOM: (MAP, []),
        }
        self.odom_ns = -1
        self.odom_pose = np.zeros(3)
        self.twist = np.zeros(3)
        self.scan: Scan | None = None
        self.plan: tuple[int, F64] | None = None  # stamp, poses in map
        self._decoded_plan: tuple[tuple[tuple[int, ...], bytes], F64] | None = None
        self._scan_geometry = (
            _f32(laser.angle_min), _f32(laser.angle_increment), _f32(laser.range_min),
            _f32(laser.range_max),
        )  # fmt: skip

    def start(self, t_ns: int, world: OccupancyMap, goal: ArrayLike) -> None:
        """The latched messages: the laser's mount, the map and the goal (written only)."""
        w = self.writer
        if w is None:
            return
        w.tf("/tf_static", t_ns, [(t_ns, BASE, self.laser.frame_id, self.laser.pose)])
        w.occupancy_grid(
            "/map", t_ns, stamp_ns=t_ns, frame_id=MAP, resolution=world.resolution,
            origin=world.origin, data=world.data,
        )  # fmt: skip
        w.pose_stamped(GOAL_TOPIC, t_ns, stamp_ns=t_ns, frame_id=MAP, pose=goal)

    def _transform(self, child: str, t_ns: int, pose: F64, decoded: Pose) -> None:
        parent, entries = self._dynamic[child]
        entries.append((t_ns, decoded))
        del entries[:-2]
        if self.writer is not None:
            self.writer.tf("/tf", t_ns, [(t_ns, parent, child, pose)])

    def odometry(self, t_ns: int, pose: ArrayLike, twist: ArrayLike) -> None:
        """``/odom`` (pose in odom, twist in base_link) and ``odom -> base_link`` at ``t_ns``."""
        p = np.asarray(pose, dtype=np.float64)
        v = np.asarray(twist, dtype=np.float64)
        decoded = _decoded(p)
        self.odom_ns, self.odom_pose, self.twist = t_ns, np.array(decoded), v.copy()
        if self.writer is not None:
            self.writer.odometry(
                "/odom", t_ns, stamp_ns=t_ns, frame_id=ODOM, child_frame_id=BASE, pose=p, twist=v
            )
        self._transform(BASE, t_ns, p, decoded)

    def map_to_odom(self, t_ns: int, pose: ArrayLike) -> None:
        """``map -> odom`` (the localisation's correction) at ``t_ns``."""
        p = np.asarray(pose, dtype=np.float64)
        self._transform(ODOM, t_ns, p, _decoded(p))

    def tf(self) -> TfBuffer:
        """The transforms kept so far as a tf buffer (what :meth:`lookup` answers from)."""
        mount = np.array([self._mount])
        edges = [Edge(BASE, self.laser.frame_id, True, np.zeros(1, np.int64), mount)]
        for child, (parent, entries) in self._dynamic.items():
            if entries:
                times = np.array([t for t, _ in entries], dtype=np.int64)
                edges.append(Edge(parent, child, False, times, np.array([p for _, p in entries])))
        return TfBuffer(edges)

    def lookup(self, source: str, t_ns: int) -> F64:
        """``tf().lookup(ODOM, source, t_ns)`` for the two lookups a frame needs, ``source``
        the laser's frame or MAP, walked edge by edge as the buffer walks them.

        Raises:
            TransformError: A transform is not known near ``t_ns`` (the buffer's error).
        """
        if source == MAP:  # map's chain to itself, then odom's up to map
            step = self._known(ODOM, t_ns)
            in_source, in_target = _ZERO, _ZERO if step is None else _compose(step, _ZERO)
        else:  # the laser's chain up to odom, then odom's to itself
            step = self._known(BASE, t_ns)
            in_source = _ZERO if step is None else _compose(step, _compose(self._mount, _ZERO))
            in_target = _ZERO
        if step is None:
            return self.tf().lookup(ODOM, source, t_ns)
        return np.array(_compose(_inverse(in_target), in_source))

    def _known(self, child: str, t_ns: int) -> Pose | None:
        entries = self._dynamic[child][1]
        return _edge_at(entries, t_ns) if entries else None

    def scan_ranges(self, t_ns: int, ranges: ArrayLike) -> None:
        """``/scan`` at ``t_ns`` (after the odometry of that instant): float32 ranges, +inf
        where nothing was hit."""
        laser = self.laser
        beams = np.asarray(ranges, dtype=np.float32)
        if self.writer is not None:
            self.writer.laser_scan(
                SCAN_TOPIC, t_ns, stamp_ns=t_ns, frame_id=laser.frame_id,
                angle_min=laser.angle_min, angle_increment=laser.angle_increment,
                range_min=laser.range_min, range_max=laser.range_max, ranges=beams,
            )  # fmt: skip
        origin = self.lookup(laser.frame_id, t_ns)
        a_min, a_inc, r_min, r_max = self._scan_geometry
        self.scan = Scan(
            SCAN_TOPIC, laser.frame_id, t_ns, origin, a_min, a_inc, r_min, r_max, beams
        )

    def global_plan(self, t_ns: int, poses: ArrayLike) -> None:
        """``/plan`` (poses in map) at ``t_ns``."""
        p = np.asarray(poses, dtype=np.float64)
        if self.writer is not None:
            self.writer.path(PLAN_TOPIC, t_ns, stamp_ns=t_ns, frame_id=MAP, poses=p)
        # A replan from the same cells is the same plan: decoded once (bits compared).
        key = (p.shape, p.tobytes())
        if self._decoded_plan is None or self._decoded_plan[0] != key:
            decoded = decoded_poses(p)
            decoded.setflags(write=False)
            self._decoded_plan = (key, decoded)
        self.plan = (t_ns, self._decoded_plan[1])

    def command(self, t_ns: int, twist: ArrayLike) -> None:
        """``/cmd_vel``: what the base was sent at ``t_ns`` (written only)."""
        if self.writer is not None:
            self.writer.twist(CMD_TOPIC, t_ns, np.asarray(twist, dtype=np.float64))

    def decision(self, t_ns: int, decision: Decision) -> None:
        """dwatune's decision topics of a planned tick (written only)."""
        w = self.writer
        if w is None:
            return
        cmd = np.nan_to_num(decision.command)
        w.twist_stamped(DECISION_CMD, t_ns, stamp_ns=t_ns, frame_id=BASE, twist=cmd)
        text = f"{decision.status.value} {decision.mode}"
        w.message(DECISION_STATUS, t_ns, "std_msgs/msg/String", data=text)
        rollout = None if decision.samples is None else decision.samples.chosen_rollout
        if rollout is not None and len(rollout) and np.isfinite(rollout).all():
            w.path(LOCAL_PLAN, t_ns, stamp_ns=t_ns, frame_id=ODOM, poses=rollout)

    def frame(self, index: int, t_ns: int) -> Frame:
        """The engine's frame of the tick at ``t_ns``: the latest odometry, scan and plan, the
        plan moved into odom at ``t_ns``, as a replay of the recording makes it.

        Raises:
            RuntimeError: Nothing was published yet (a bug of the caller).
        """
        if self.odom_ns < 0 or self.plan is None:
            msg = "a frame needs odometry and a plan published first"
            raise RuntimeError(msg)
        stamp, poses = self.plan
        plan = Path2D(compose(self.lookup(MAP, t_ns), poses), MAP, stamp)
        scans = () if self.scan is None else (self.scan,)
        return Frame(
            index, t_ns, self.odom_pose.copy(), self.twist.copy(), scans, plan, None, None,
            self.odom_ns,
        )  # fmt: skip
