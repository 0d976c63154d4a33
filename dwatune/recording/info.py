"""``describe``: what a recording holds and what a replay of it would use (``dwatune info``)."""

from __future__ import annotations

from array import array
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import asdict, dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

import numpy as np

from dwatune.errors import RecordingError
from dwatune.geometry import yaw_from_quaternion
from dwatune.recording.clock import Clock, measure_clock
from dwatune.recording.odometry import check_twist
from dwatune.recording.roles import ODOM, TF, Roles, assign_roles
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

    Every message's receive time is read; only tf, the odometry and the first messages of
    each topic are decoded (with the fast decoders where the type has one), so this is quick
    on large recordings.

    Raises:
        RecordingError: The recording cannot be opened or read.
    """
    with open_source([Path(p) for p in paths], distro=distro) as src:
        roles = assign_roles(src.topics, overrides, recording=src.name)
        # Typed buffers: no Python int per message, however long the recording.
        receive: dict[str, array[int]] = {t: array("q") for t in src.topics}
        samples: dict[str, list[_Sample]] = {t: [] for t in src.topics}
        failed: dict[str, str] = {}
        frames: dict[tuple[str, str], list[int]] = {}
        fast = {t: d for t in src.topics if (d := src.fast_decoder(t)) is not None}
        # Every tf message is read for the frames, every odometry message to compare its
        # twist with its poses; the fast decoders keep that cheap.
        tf_topics = {t for t, m in src.topics.items() if m.msgtype == TF}
        odom = roles.odom if roles.odom and roles.odom in src.topics else None
        odom_rows: list[tuple[float, ...]] = []
        for topic, t, data in src.raw(src.topics):
            receive[topic].append(t)
            meta = src.topics[topic]
            if not meta.decodes or topic in failed:
                continue
            sampling = (len(receive[topic]) - 1) % max(1, meta.count // _HEADER_SAMPLES) == 0
            if not (sampling or topic == odom or topic in tf_topics):
                continue
            try:
                read = _read(src, topic, data, fast.get(topic))
            except RecordingError as err:
                # an odometry message between the samples only misses its row
                if sampling or topic in tf_topics:
                    failed[topic] = str(err).split(": ", 2)[-1]
                continue
            if topic == odom and read.odom is not None:
                stamp, *values = read.odom
                odom_rows.append((stamp or t, *values))
            if topic in tf_topics:
                _add_frames(frames, read.links, static=topic == roles.tf_static)
            if sampling and read.header is not None:
                samples[topic].append((t, *read.header, read.child))
        info = _summary(src, roles, receive, samples, failed, frames)
        if odom is not None:
            info.replay.extend(_check_odometry(odom, odom_rows))
        return info


_Sample = tuple[int, str, int, str | None]
"""A sampled message's receive time, header frame and stamp, and child frame (odometry)."""


@dataclass(frozen=True, slots=True)
class _Read:
    """What ``info`` reads of one message."""

    header: tuple[str, int] | None
    """(frame_id, stamp_ns) of its header, or of its first transform's for tf."""
    links: tuple[tuple[str, str], ...] = ()
    """(parent, child) of each transform of a tf message."""
    child: str | None = None
    """An odometry's child_frame_id."""
    odom: tuple[float, ...] | None = None
    """An odometry's stamp, x, y, orientation quaternion, vx, vy and omega."""


def _read(
    src: Source, topic: str, data: bytes | memoryview, fast: Callable[..., Any] | None
) -> _Read:
    """What ``info`` needs of a message, by its fast decoder where it parses the bytes.

    Raises:
        RecordingError: The bytes do not decode as the topic's type.
    """
    fields = fast(data) if fast is not None else None
    msgtype = src.topics[topic].msgtype
    if fields is None:
        return _from_message(msgtype, src.decode(topic, data))
    if msgtype == TF:
        stamps, parents, children, _ = fields
        first = (parents[0], int(stamps[0])) if parents else None
        return _Read(first, tuple(zip(parents, children, strict=True)))
    if msgtype == ODOM:
        stamp, frame, child, pose, twist = fields
        return _Read((frame, stamp), child=child, odom=(stamp, *pose, *twist))
    return _Read((fields[1], fields[0]))


def _from_message(msgtype: str, msg: Any) -> _Read:
    """:func:`_read` of a message rosbags decoded."""
    header = getattr(msg, "header", None)
    transforms = (getattr(msg, "transforms", None) or []) if msgtype == TF else []
    if header is None and transforms:
        header = transforms[0].header
    first = (header.frame_id, stamp_ns(header)) if header is not None else None
    links = tuple((tr.header.frame_id, tr.child_frame_id) for tr in transforms)
    if msgtype != ODOM:
        return _Read(first, links)
    pose, q, twist = msg.pose.pose.position, msg.pose.pose.orientation, msg.twist.twist
    values = (pose.x, pose.y, q.x, q.y, q.z, q.w, twist.linear.x, twist.linear.y)
    return _Read(
        first,
        child=msg.child_frame_id,
        odom=(stamp_ns(msg.header), *values, twist.angular.z),
    )


def _check_odometry(topic: str, rows: list[tuple[float, ...]]) -> list[str]:
    """One line per axis on which the odometry's twist disagrees with its poses."""
    if len(rows) < 2:
        return []
    a = np.array(rows, dtype=np.float64)
    order = np.argsort(a[:, 0], kind="stable")
    a = a[order]
    t = a[:, 0].astype(np.int64)
    pose = np.column_stack([a[:, 1], a[:, 2], yaw_from_quaternion(*a[:, 3:7].T)])
    return [d.describe(topic) for d in check_twist(t, pose, a[:, 7:10])]


def _add_frames(
    frames: dict[tuple[str, str], list[int]],
    links: Iterable[tuple[str, str]],
    *,
    static: bool,
) -> None:
    """Count each (parent, child) transform: [how many, how many on /tf_static]."""
    for parent, child in links:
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


def _header_stats(samples: list[_Sample]) -> tuple[str | None, tuple[I64, I64]]:
    """The header frame of a topic's sampled messages and their (receive, stamp) arrays."""
    frame = frame_name(samples[-1][1]) if samples else None
    receive = [t for t, _, _, _ in samples]
    stamp = [s for _, _, s, _ in samples]
    return frame, (np.asarray(receive, np.int64), np.asarray(stamp, np.int64))


def _summary(
    src: Source,
    roles: Roles,
    receive: dict[str, array[int]],
    samples: dict[str, list[_Sample]],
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
        _, parent, _, child = samples[roles.odom][0]
        links.setdefault(frame_name(child or ""), frame_name(parent))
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
