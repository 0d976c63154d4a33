"""``describe``: what a recording holds and what a replay of it would use (``dwatune info``)."""

from __future__ import annotations

from array import array
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from dwatune.errors import RecordingError
from dwatune.geometry import yaw_from_quaternion
from dwatune.recording.clock import Clock, measure_clock
from dwatune.recording.odometry import check_twist
from dwatune.recording.roles import TF, Roles, assign_roles
from dwatune.recording.source import Source, open_source
from dwatune.recording.streams import I64, frame_name, stamp_ns

# Header stamps are sampled on about this many messages per topic, spread over the recording.
_HEADER_SAMPLES = 40


@dataclass(frozen=True, slots=True)
class TopicInfo:
    """One topic as ``info`` reports it."""

    name: str
    type: str
    count: int
    rate_hz: float | None
    decodes: bool
    why_not: str | None
    roles: list[str]
    frame_id: str | None
    stamp_minus_receive_s: float | None


@dataclass(frozen=True, slots=True)
class RecordingInfo:
    """The summary of one recording; :meth:`as_dict` is what ``info --json`` prints."""

    path: str
    files: list[str]
    format: str
    size_bytes: int
    definitions: str
    start_ns: int
    start_utc: str
    duration_s: float
    messages: int
    clock: dict[str, Any]
    topics: list[TopicInfo]
    roles: dict[str, Any]
    tf_frames: dict[str, dict[str, Any]]
    replay: list[str] = field(default_factory=list)

    def as_dict(self) -> dict[str, Any]:
        """Plain JSON-ready data."""
        return asdict(self)


def _size(paths: Sequence[Path]) -> int:
    total = 0
    for p in paths:
        total += (
            sum(f.stat().st_size for f in p.rglob("*") if f.is_file())
            if p.is_dir()
            else p.stat().st_size
        )
    return total


def describe(
    paths: Sequence[Path | str],
    *,
    distro: str | None = None,
    overrides: Mapping[str, str | Sequence[str]] | None = None,
) -> RecordingInfo:
    """Summarise a recording: topics, rates, decodability, roles, tf frames, replay hints.

    Every message's receive time is read; only tf and the first messages of each topic are
    decoded, so this is quick on large recordings.

    Raises:
        RecordingError: The recording cannot be opened or read.
    """
    with open_source([Path(p) for p in paths], distro=distro) as src:
        roles = assign_roles(src.topics, overrides, recording=src.name)
        # Typed buffers: no Python int per message, however long the recording.
        receive: dict[str, array[int]] = {t: array("q") for t in src.topics}
        samples: dict[str, list[Any]] = {t: [] for t in src.topics}
        failed: dict[str, str] = {}
        frames: dict[tuple[str, str], list[int]] = {}
        # Every tf message is read for the frames; the fast decoder keeps that cheap.
        tf_topics = {t: src.fast_decoder(t) for t, m in src.topics.items() if m.msgtype == TF}
        # Every odometry message too, to compare its twist with its poses.
        odom = _OdomRows(src, roles.odom) if roles.odom and roles.odom in src.topics else None
        for topic, t, data in src.raw(src.topics):
            receive[topic].append(t)
            if not src.topics[topic].decodes or topic in failed:
                continue
            if odom is not None and topic == odom.topic:
                odom.add(t, data)
            static = topic == roles.tf_static
            index = len(receive[topic]) - 1
            sampling = index % max(1, src.topics[topic].count // _HEADER_SAMPLES) == 0
            if not sampling:
                decoder = tf_topics.get(topic)
                fields = decoder(data) if decoder is not None else None
                if fields is not None:
                    _add_frames(frames, fields[1], fields[2], static=static)
                    continue
                if topic not in tf_topics:
                    continue
            try:
                msg = src.decode(topic, data)
            except RecordingError as err:
                failed[topic] = str(err).split(": ", 2)[-1]
                continue
            if topic in tf_topics:
                parents = [tr.header.frame_id for tr in msg.transforms]
                _add_frames(
                    frames, parents, [tr.child_frame_id for tr in msg.transforms], static=static
                )
            if sampling:
                samples[topic].append((t, msg))
        info = _summary(src, roles, receive, samples, failed, frames)
        if odom is not None:
            info.replay.extend(odom.check())
        return info


@dataclass(slots=True)
class _OdomRows:
    """The odometry's time, pose and twist of every message, for :func:`check_twist`."""

    src: Source
    topic: str
    rows: list[tuple[float, ...]] = field(default_factory=list)
    _fast: Callable[[bytes | memoryview], Any] | None = field(init=False, default=None)

    def __post_init__(self) -> None:
        self._fast = self.src.fast_decoder(self.topic)

    def add(self, receive: int, data: bytes | memoryview) -> None:
        fields = self._fast(data) if self._fast is not None else None
        if fields is not None:
            stamp, _, _, (x, y, qx, qy, qz, qw), (vx, vy, wz) = fields
        else:
            try:
                msg = self.src.decode(self.topic, data)
            except RecordingError:
                return
            stamp = stamp_ns(msg.header)
            x, y = msg.pose.pose.position.x, msg.pose.pose.position.y
            q = msg.pose.pose.orientation
            qx, qy, qz, qw = q.x, q.y, q.z, q.w
            t = msg.twist.twist
            vx, vy, wz = t.linear.x, t.linear.y, t.angular.z
        self.rows.append((stamp or receive, x, y, qx, qy, qz, qw, vx, vy, wz))

    def check(self) -> list[str]:
        """One line per axis on which the twist disagrees with the poses."""
        if len(self.rows) < 2:
            return []
        a = np.array(self.rows, dtype=np.float64)
        order = np.argsort(a[:, 0], kind="stable")
        a = a[order]
        t = a[:, 0].astype(np.int64)
        pose = np.column_stack([a[:, 1], a[:, 2], yaw_from_quaternion(*a[:, 3:7].T)])
        return [d.describe(self.topic) for d in check_twist(t, pose, a[:, 7:10])]


def _add_frames(
    frames: dict[tuple[str, str], list[int]],
    parents: list[str],
    children: list[str],
    *,
    static: bool,
) -> None:
    """Count each (parent, child) transform: [how many, how many on /tf_static]."""
    for parent, child in zip(parents, children, strict=True):
        entry = frames.setdefault((frame_name(parent), frame_name(child)), [0, 0])
        entry[0] += 1
        entry[1] += static


def _tree(frames: dict[tuple[str, str], list[int]]) -> dict[str, dict[str, Any]]:
    """Each child frame with the parent the tf buffer keeps (the most frequent one), whether
    the transform is static, and the parents that are dropped."""
    tree: dict[str, dict[str, Any]] = {}
    for (parent, child), (count, static) in sorted(frames.items(), key=lambda kv: -kv[1][0]):
        if child in tree:
            tree[child]["other_parents"].append(parent)
            continue
        tree[child] = {"parent": parent, "static": static > 0, "count": count, "other_parents": []}
    return dict(sorted(tree.items()))


def _header_stats(samples: list[Any]) -> tuple[str | None, tuple[I64, I64]]:
    """The header frame of a topic's sampled messages and their (receive, stamp) arrays."""
    frame, receive, stamp = None, [], []
    for t, msg in samples:
        header = getattr(msg, "header", None)
        if header is None and getattr(msg, "transforms", None):
            header = msg.transforms[0].header
        if header is None:
            continue
        frame = frame_name(header.frame_id)
        receive.append(t)
        stamp.append(stamp_ns(header))
    return frame, (np.asarray(receive, np.int64), np.asarray(stamp, np.int64))


def _summary(
    src: Source,
    roles: Roles,
    receive: dict[str, array[int]],
    samples: dict[str, list[Any]],
    failed: dict[str, str],
    frame_counts: dict[tuple[str, str], list[int]],
) -> RecordingInfo:
    role_of: dict[str, list[str]] = {}
    for role, value in roles.as_dict().items():
        for topic in [value] if isinstance(value, str) else value or []:
            role_of.setdefault(topic, []).append(role)
    stats = {name: _header_stats(samples[name]) for name in src.topics}
    frames = _tree(frame_counts)
    links = {child: f["parent"] for child, f in frames.items()}
    if roles.odom and samples[roles.odom]:
        # the replay uses the odometry as odom -> base when tf lacks it
        odom_msg = samples[roles.odom][0][1]
        links.setdefault(frame_name(odom_msg.child_frame_id), frame_name(odom_msg.header.frame_id))
    stamped = {n: pair for n, (_, pair) in stats.items() if n != roles.tf_static}
    clock = measure_clock("header", stamped, roles.clock_preference())
    topics = []
    for name, meta in sorted(src.topics.items()):
        times = np.frombuffer(receive[name], np.int64)
        span = (times[-1] - times[0]) / 1e9 if times.size > 1 else 0.0
        frame = stats[name][0]
        offset = clock.topic_offsets_ns.get(name)
        topics.append(
            TopicInfo(
                name=name,
                type=meta.msgtype,
                count=int(times.size) or meta.count,
                # two or fewer messages (latched /map, /tf_static) have no meaningful rate
                rate_hz=round((times.size - 1) / span, 3) if span > 0 and times.size > 2 else None,
                decodes=meta.decodes and name not in failed,
                why_not=failed.get(name, meta.why_not),
                roles=role_of.get(name, []),
                frame_id=None if meta.msgtype == TF else frame,
                stamp_minus_receive_s=round(offset / 1e9, 6) if offset is not None else None,
            )
        )
    start = src.start_ns
    return RecordingInfo(
        path=str(src.paths[0]),
        files=[str(p) for p in src.paths],
        format=src.format,
        size_bytes=_size(src.paths),
        definitions=src.definitions_from,
        start_ns=start,
        start_utc=datetime.fromtimestamp(start / 1e9, UTC).isoformat(timespec="milliseconds"),
        duration_s=round((src.end_ns - start) / 1e9, 6) if src.end_ns > start else 0.0,
        messages=sum(t.count for t in topics),
        clock=_clock_summary(clock),
        topics=topics,
        roles=roles.as_dict(),
        tf_frames=frames,
        replay=_replay_hints(roles, topics, links),
    )


def _clock_summary(clock: Clock) -> dict[str, Any]:
    offset_s = clock.offset_ns / 1e9
    if clock.reference is None:
        note = "no header stamps: every message is on receive time"
    elif abs(offset_s) > 3600:
        note = (
            f"header stamps of {clock.reference} and receive times differ by "
            f"{offset_s / 86400:.1f} days (simulation or unsynchronised clock); unstamped "
            "messages are moved onto header time"
        )
    else:
        note = f"header stamps of {clock.reference} and receive times agree"
    if abs(clock.drift_ns) > 100_000_000:
        note += (
            f"; the offset drifts by {clock.drift_ns / 1e9:.3f} s over the recording "
            "(simulation not at real time), so it is interpolated"
        )
    if clock.foreign:
        other = ", ".join(sorted(clock.foreign))
        note += f"; {other} stamped on another time base: placed by receive time"
    return {
        "default": "header",
        "reference": clock.reference,
        "stamp_minus_receive_s": round(offset_s, 6),
        "drift_s": round(clock.drift_ns / 1e9, 6),
        "other_time_base": sorted(clock.foreign),
        "note": note,
    }


def _connected(links: dict[str, str], a: str, b: str) -> bool:
    def chain(f: str) -> list[str]:
        out = [f]
        while out[-1] in links and links[out[-1]] not in out:
            out.append(links[out[-1]])
        return out

    return bool(set(chain(a)) & set(chain(b)))


def _replay_hints(roles: Roles, topics: list[TopicInfo], links: dict[str, str]) -> list[str]:
    by_name = {t.name: t for t in topics}
    hints = []
    if roles.odom is None:
        hints.append(
            "no odometry (nav_msgs/Odometry): replay is not possible; name one with --odom-topic"
        )
    else:
        hints.append(f"odometry from {roles.odom}")
    odom_frame = by_name[roles.odom].frame_id if roles.odom else None
    if not roles.scans:
        hints.append("no laser scans (sensor_msgs/LaserScan): name one with --scan-topic")
    for scan in roles.scans:
        frame = by_name[scan].frame_id
        if odom_frame and frame and frame != odom_frame and frame not in links:
            hints.append(f"scans {scan} in frame {frame!r}, which tf lacks: give --static-tf")
        elif odom_frame and frame and not _connected(links, frame, odom_frame):
            hints.append(f"scans {scan}: frame {frame!r} is not connected to {odom_frame!r} in tf")
        else:
            hints.append(f"scans from {scan}")
    if roles.plan is None:
        hints.append("no plan: replay with --plan odom-future (the path the robot drove)")
    else:
        hints.append(f"plan from {roles.plan}")
    hints.append(
        f"recorded commands from {roles.cmd}"
        if roles.cmd
        else "no recorded commands: no agreement figures"
    )
    for role in sorted(roles.by_type_only):
        topic = getattr(roles, role)
        hints.append(
            f"{role}: {topic} chosen by type only; override with --{role.replace('_', '-')}-topic"
        )
    return hints
