"""``open_recording``: read the topics in use of a recording once, into time-sorted arrays."""

from __future__ import annotations

import dataclasses
import logging
import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, TypeVar

import numpy as np
from numpy.typing import NDArray

from dwatune.errors import RecordingError, UsageError
from dwatune.recording.clock import Clock, measure_clock
from dwatune.recording.identity import RecordingFiles
from dwatune.recording.roles import TWIST_STAMPED, Roles, assign_roles, one_topic_per_frame
from dwatune.recording.source import Format, Source, TopicMeta, open_source
from dwatune.recording.streams import (
    I64,
    GridMessage,
    OdomBuilder,
    OdomStream,
    PathBuilder,
    PoseListStream,
    ScanBuilder,
    ScanStream,
    TfBuilder,
    TfStream,
    TwistBuilder,
    TwistStream,
    frame_name,
    grid_message,
)
from dwatune.recording.tf import TfBuffer, TfRows
from dwatune.recording.ticks import iter_ticks
from dwatune.recording.timed import PlanSource as PlanSource  # the CLI names it from here
from dwatune.recording.timed import Timed
from dwatune.types import Frame

log = logging.getLogger(__name__)
S = TypeVar("S")


@dataclass(frozen=True, slots=True)
class ReadOptions:
    """How to read a recording: typestore fallback, clock, topic overrides, tf defaults."""

    distro: str | None = None
    clock: str = "header"
    topics: Mapping[str, str | Sequence[str]] = field(default_factory=dict)
    static_tf: Mapping[tuple[str, str], tuple[float, float, float]] = field(default_factory=dict)
    tf_tolerance_s: float = 0.2
    read_costmap: bool = False
    fast_decode: bool = True
    """Decode the heavy types with :mod:`~dwatune.recording.fastdecode` (rosbags otherwise)."""
    scan_beams: bool = True
    """Keep every scan's beams; False keeps only their times and geometry (empty ``ranges``),
    for a replay that reads the beams a window at a time with :class:`ScanWindows`."""
    plan_poses: bool = True
    """Keep every plan's poses; False keeps their times and frames (the poses of a plan with
    NaN or infinite ones, so that the open reports it), for a replay that reads the poses a
    window at a time with :meth:`ScanWindows.plan`."""

    def __post_init__(self) -> None:
        if not (math.isfinite(self.tf_tolerance_s) and 0.0 <= self.tf_tolerance_s <= 86_400.0):
            msg = f"tf tolerance {self.tf_tolerance_s} s: expected 0 to 86400 seconds"
            raise UsageError(msg)


@dataclass(frozen=True, slots=True)
class Recording:
    """The decoded inputs of one recording, on one clock, ready to be turned into ticks.

    Only the topics of the roles in use are held, as arrays; :meth:`ticks` builds frames on
    demand, so a sweep reuses one ``Recording`` for every configuration.
    """

    paths: tuple[Path, ...]
    format: Format
    topics: dict[str, TopicMeta]
    roles: Roles
    clock: Clock
    odom: Timed[OdomStream] | None
    scans: tuple[Timed[ScanStream], ...]
    plan: Timed[PoseListStream] | None
    goal: Timed[PoseListStream] | None
    cmd: Timed[TwistStream] | None
    map: GridMessage | None
    costmaps: tuple[GridMessage, ...]
    tf: TfBuffer
    start_ns: int
    """The recording's first message, on the replay's clock."""
    end_ns: int
    """The recording's last message, on the replay's clock."""
    files: RecordingFiles = field(compare=False)
    """Its files, sizes and sha256 (hashed once, when first asked)."""

    @property
    def name(self) -> str:
        """The recording's file or folder name."""
        return self.paths[0].name

    @property
    def odom_frame(self) -> str:
        """The frame the planner works in: the odometry's header frame (``odom`` by default)."""
        return self.require_odom().stream.frame_id or "odom"

    @property
    def base_frame(self) -> str:
        """The robot's base frame: the odometry's child frame (``base_link`` by default)."""
        return self.require_odom().stream.child_frame_id or "base_link"

    def require_odom(self) -> Timed[OdomStream]:
        """The odometry stream.

        Raises:
            RecordingError: The recording has no odometry.
        """
        if self.odom is None:
            msg = (
                f"{self.name}: no odometry: no nav_msgs/Odometry topic decodes "
                f"(topics: {', '.join(sorted(self.topics)) or 'none'}); "
                "name one with --odom-topic"
            )
            raise RecordingError(msg)
        if self.odom.t.shape[0] == 0:
            msg = f"{self.name}: odometry topic {self.odom.stream.topic} has no messages"
            raise RecordingError(msg)
        return self.odom

    def ticks(
        self,
        frequency: float,
        *,
        plan: PlanSource = "recorded",
        require_scans: bool = True,
        start_ns: int | None = None,
        end_ns: int | None = None,
        plan_time: Literal["stamp", "tick"] = "stamp",
        future_horizon_m: float = 3.0,
        cmd_hold_s: float = 0.0,
        velocity_from: Literal["odometry", "poses"] = "odometry",
    ) -> Iterator[Frame]:
        """Yield a :class:`Frame` every ``1 / frequency`` s over the span where the inputs exist.

        ``plan="odom-future"`` substitutes the robot's own recorded path from each tick on, over
        ``future_horizon_m`` of path (then straight on, off the costmap, unless the recording
        ends first: only its last pose is a goal). ``plan_time="stamp"`` moves a plan into odom
        with the transform at the plan's stamp; ``"tick"`` uses the transform at the tick, as
        move_base's plan transform does. The recorded command is the nearest within one tick,
        else the last one at most ``cmd_hold_s`` old. ``velocity_from="poses"`` gives the
        velocity the odometry's poses imply instead of its twist (a warning says when the two
        disagree).

        Raises:
            RecordingError: A needed input is missing, or the span is empty.
            TransformError: A frame cannot be transformed into the odom frame.
        """
        return iter_ticks(
            self,
            frequency,
            plan=plan,
            require_scans=require_scans,
            start_ns=start_ns,
            end_ns=end_ns,
            plan_time=plan_time,
            future_horizon_m=future_horizon_m,
            cmd_hold_s=cmd_hold_s,
            velocity_from=velocity_from,
        )


def _sorted(stream: S, t: I64) -> Timed[S]:
    """``stream`` with every per-message field reordered by ``t`` (stable)."""
    if np.all(t[:-1] <= t[1:]):
        return Timed(stream, t)
    order = np.argsort(t, kind="stable")
    changes: dict[str, Any] = {}
    n = t.shape[0]
    for f in dataclasses.fields(stream):  # type: ignore[arg-type]
        value = getattr(stream, f.name)
        if isinstance(value, np.ndarray) and value.shape[:1] == (n,):
            changes[f.name] = value[order]
        elif isinstance(value, tuple) and len(value) == n:
            changes[f.name] = tuple(value[i] for i in order)
    return Timed(dataclasses.replace(stream, **changes), t[order])  # type: ignore[type-var]


def open_recording(paths: Sequence[Path | str], options: ReadOptions | None = None) -> Recording:
    """Read the topics a replay uses from a recording (one file, split bags, or a bag folder).

    Raises:
        RecordingError: The recording is missing, damaged, or an override does not fit it.
    """
    opts = options or ReadOptions()
    with open_source([Path(p) for p in paths], distro=opts.distro) as src:
        roles = assign_roles(src.topics, opts.topics, recording=src.name)
        stamped = bool(roles.cmd) and src.topics[roles.cmd or ""].msgtype == TWIST_STAMPED

        def builders() -> dict[str, Any]:
            made: dict[str, Any] = {}
            if roles.odom:
                made[roles.odom] = OdomBuilder(roles.odom)
            for topic in roles.scans:
                made[topic] = ScanBuilder(topic) if opts.scan_beams else _ScanGeometry(topic)
            if roles.plan:
                made[roles.plan] = PathBuilder(roles.plan, keep_poses=opts.plan_poses)
            if roles.goal:
                made[roles.goal] = PathBuilder(roles.goal, single=True)
            if roles.cmd:
                made[roles.cmd] = TwistBuilder(roles.cmd, stamped)
            if roles.tf:
                made[roles.tf] = TfBuilder(static=False)
            if roles.tf_static:
                made[roles.tf_static] = TfBuilder(static=True)
            return made

        grids: dict[str, list[GridMessage]] = {}
        for grid_topic in (roles.map, roles.costmap if opts.read_costmap else None):
            if grid_topic:
                grids[grid_topic] = []
        streams = _read_sliced(src, builders, grids, opts.fast_decode)
        span = (src.start_ns, src.end_ns)
        paths_t, fmt, topics = src.paths, src.format, src.topics
    return _assemble(paths_t, fmt, topics, roles, streams, grids, opts, span)


# Receive time read and built into arrays per slice: a builder's per-message Python objects
# live for one slice only, so the memory of a read is that of its arrays.
_SLICE_NS = 60_000_000_000
_LAST_NS = 2**63 - 2


def _read_sliced(
    src: Source,
    builders: Callable[[], dict[str, Any]],
    grids: Mapping[str, list[GridMessage]],
    fast_decode: bool,
) -> dict[str, Any]:
    """The streams of the topics of ``builders()`` (and the grids, into ``grids``), read a
    slice of receive time at a time; the same streams as one read of the whole recording."""
    parts: dict[str, list[Any]] = {}
    lo = 0
    while True:
        # The last slice is open-ended: a file's summary may lack the last message's time.
        hi = lo + _SLICE_NS - 1 if lo + _SLICE_NS <= src.end_ns else _LAST_NS
        made = builders()
        _read(src, made, grids, fast_decode, (lo, hi))
        for topic, builder in made.items():
            parts.setdefault(topic, []).append(builder.build())
        if hi == _LAST_NS:
            return {topic: _concat(streams) for topic, streams in parts.items()}
        lo = max(hi + 1, src.start_ns) if lo == 0 else hi + 1


def _concat(parts: list[S]) -> S:
    """One stream of the messages of ``parts`` (streams of one topic, in receive order).

    Empties ``parts``: each part's arrays are let go once copied, so that a concatenation
    needs the memory of its result and of one part, not of both in full.
    """
    if len(parts) == 1:
        return parts.pop()
    first = next((p for p in parts if p.receive.shape[0]), parts[0])  # type: ignore[attr-defined]
    changes: dict[str, Any] = {}
    remaps = None
    if isinstance(first, TfStream):
        changes["frames"], remaps = _merged_frames(parts)  # type: ignore[arg-type]
    columns = {
        f.name: [getattr(p, f.name) for p in parts]
        for f in dataclasses.fields(first)  # type: ignore[arg-type]
        if f.name not in changes
    }
    parts.clear()
    for name, values in columns.items():
        if isinstance(values[0], np.ndarray):
            codes_of = remaps if name in ("parent", "child") else None
            changes[name] = _fill(values, codes_of)
        elif isinstance(values[0], tuple):
            changes[name] = tuple(x for v in values for x in v)
    return dataclasses.replace(first, **changes)  # type: ignore[type-var]


def _merged_frames(parts: list[TfStream]) -> tuple[tuple[str, ...], list[NDArray[np.int32]]]:
    """One table of the frames of ``parts``, and each part's codes to that table's."""
    table: dict[str, int] = {}
    remaps = [
        np.asarray([table.setdefault(f, len(table)) for f in p.frames], np.int32) for p in parts
    ]
    return tuple(table), remaps


def _fill(values: list[Any], remaps: list[NDArray[np.int32]] | None) -> NDArray[Any]:
    """``np.concatenate(values)`` (codes of part ``k`` through ``remaps[k]``), with each of
    ``values`` dropped from the list once copied."""
    out = np.empty((sum(v.shape[0] for v in values), *values[0].shape[1:]), np.result_type(*values))
    at = 0
    for k, v in enumerate(values):
        n = v.shape[0]
        out[at : at + n] = v if remaps is None else remaps[k][v]
        values[k] = None
        at += n
    return out


def _read(
    src: Source,
    builders: Mapping[str, Any],
    grids: Mapping[str, list[GridMessage]],
    fast_decode: bool,
    window_ns: tuple[int, int] | None = None,
) -> None:
    """Decode the messages of the builders' and grids' topics (received within ``window_ns``)
    into them.

    Raises:
        RecordingError: A message does not decode, or its type is not the standard one.
    """
    fast = {t: d for t in builders if fast_decode and (d := src.fast_decoder(t))}
    for topic, receive, data in src.raw([*builders, *grids], window_ns):
        decoder = fast.get(topic)
        fields = decoder(data) if decoder is not None else None
        if fields is not None:
            builders[topic].add_fields(receive, *fields)
            continue
        msg = src.decode(topic, data)
        try:
            if topic in grids:
                grids[topic].append(grid_message(receive, msg))
            else:
                builders[topic].add(receive, msg)
        except (AttributeError, TypeError) as err:
            msgtype = src.topics[topic].msgtype
            text = (
                f"{src.name}: topic {topic}: the recording's own definition of {msgtype} "
                f"is not the standard one ({err}); name another topic for this role"
            )
            raise RecordingError(text) from err


_NO_BEAMS = np.zeros(0, np.float32)


@dataclass(slots=True)
class _ScanGeometry(ScanBuilder):
    """A :class:`ScanBuilder` that keeps each scan's times and geometry but not its beams."""

    def add_fields(
        self,
        receive: int,
        stamp: int,
        frame_id: str,
        angle_min: float,
        angle_increment: float,
        range_min: float,
        range_max: float,
        ranges: Any,
    ) -> None:
        """Add one message given as its fields; its ranges are left out."""
        if not self.ranges:
            self.frame_id = frame_name(frame_id)
        self.times.add(receive, stamp)
        self.scalars.extend((angle_min, angle_increment, range_min, range_max))
        self.ranges.append(_NO_BEAMS)


def _assemble(
    paths: tuple[Path, ...],
    fmt: Format,
    topics: dict[str, TopicMeta],
    roles: Roles,
    streams: dict[str, Any],
    grids: dict[str, list[GridMessage]],
    opts: ReadOptions,
    span: tuple[int, int],
) -> Recording:
    name = paths[0].name
    samples = {t: (s.receive, s.stamp) for t, s in streams.items() if t != roles.tf_static}
    clock = measure_clock(opts.clock, samples, roles.clock_preference())
    del samples

    def timed(topic: str | None) -> Timed[Any] | None:
        if topic is None or topic not in streams:
            return None
        s = streams[topic]
        return _sorted(s, clock.times(topic, s.receive, s.stamp))

    odom = timed(roles.odom)
    if odom is not None:
        _check_finite(name, odom.stream.topic, odom.stream.pose, "pose")
        _check_finite(name, odom.stream.topic, odom.stream.twist, "twist")
    for topic in (roles.plan, roles.goal):
        for k, poses in enumerate(streams[topic].poses if topic in streams else ()):
            if not np.isfinite(poses).all():
                msg = f"{name}: {topic} message {k} has NaN or infinite poses; expected finite"
                raise RecordingError(msg)
    if cmd := streams.get(roles.cmd or ""):
        _check_finite(name, cmd.topic, cmd.twist, "twist")
    tf = _tf_buffer(
        {t: streams.pop(t) for t in (roles.tf, roles.tf_static) if t}, clock, opts, odom
    )
    if "scans" not in opts.topics:
        frames = {t: streams[t].frame_id for t in roles.scans if streams[t].receive.size}
        roles = dataclasses.replace(roles, scans=one_topic_per_frame(roles.scans, frames))
    scans = tuple(x for t in roles.scans if (x := timed(t)) is not None)
    map_msgs = grids.get(roles.map or "", [])
    return Recording(
        paths=paths,
        format=fmt,
        topics=topics,
        roles=roles,
        clock=clock,
        odom=odom,
        scans=scans,
        plan=timed(roles.plan),
        goal=timed(roles.goal),
        cmd=timed(roles.cmd),
        map=map_msgs[-1] if map_msgs else None,
        costmaps=tuple(grids.get(roles.costmap or "", [])),
        tf=tf,
        start_ns=int(clock.moved(np.array([span[0]], np.int64))[0]),
        end_ns=int(clock.moved(np.array([span[1]], np.int64))[0]),
        files=RecordingFiles(paths),
    )


def _check_finite(name: str, topic: str, values: np.ndarray[Any, Any], what: str) -> None:
    bad = ~np.isfinite(values).all(axis=1)
    if bad.any():
        msg = (
            f"{name}: {topic} has {int(bad.sum())} NaN or infinite {what} values "
            f"(first in row {int(np.argmax(bad))}); expected finite numbers"
        )
        raise RecordingError(msg)


def _tf_buffer(
    tf_streams: dict[str, TfStream],
    clock: Clock,
    opts: ReadOptions,
    odom: Timed[OdomStream] | None,
) -> TfBuffer:
    """The tf tree on the replay's clock, with the odometry as ``odom -> base`` if tf lacks it.

    Empties ``tf_streams``: a stream's times are let go once they are on the replay's clock.
    """
    blocks: list[TfRows] = []
    children: set[str] = set()
    dropped = 0
    for topic in list(tf_streams):
        s = tf_streams.pop(topic)
        children.update(s.frames[c] for c in np.flatnonzero(np.bincount(s.child)))
        block = TfRows(
            s.frames, clock.times(topic, s.receive, s.stamp), s.parent, s.child, s.pose, s.static
        )
        del s
        finite = np.isfinite(block.poses).all(axis=1)
        if not finite.all():
            dropped += int((~finite).sum())
            block = TfRows(
                block.frames,
                block.times[finite],
                block.parent[finite],
                block.child[finite],
                block.poses[finite],
                block.static,
            )
        blocks.append(block)
    if dropped:
        # tf2 rejects NaN transforms (TF_NAN_INPUT) and keeps the rest; so does this buffer
        log.warning("tf: %d transforms with NaN or inf values ignored", dropped)
    if odom is not None:
        o = odom.stream
        frame, base = o.frame_id or "odom", o.child_frame_id or "base_link"
        if base not in children:
            codes = np.zeros(odom.t.shape[0], np.int32)
            blocks.append(TfRows((frame, base), odom.t, codes, codes + 1, o.pose, static=False))
    tolerance = int(opts.tf_tolerance_s * 1e9)
    return TfBuffer.from_rows(blocks, tolerance_ns=tolerance).with_defaults(opts.static_tf)
