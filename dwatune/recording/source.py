"""Opening a recording: the one place that talks to rosbags' AnyReader and mcap's reader.

A :class:`Source` hides the container (ROS 1 bag, ROS 2 bag folder, plain MCAP) behind the same
three things: the topics with their types and counts, an iterator of raw messages in receive-time
order, and a decoder. rosbags reads ROS 1 bags, ROS 2 folders and ROS 2-profile MCAP files;
ROS 1-profile MCAP files, which rosbags rejects, go through mcap's reader with the same rosbags
typestore doing the decoding, so every message is decoded by one code path.
"""

from __future__ import annotations

import functools
import importlib
import logging
import re
import sqlite3
import struct
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from contextlib import ExitStack
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.interfaces import Connection, Nodetype
from rosbags.rosbag1 import Reader as Reader1
from rosbags.rosbag1 import ReaderError as Reader1Error
from rosbags.rosbag2 import ReaderError as Reader2Error
from rosbags.serde import SerdeError
from rosbags.typesys import Stores, TypesysError, get_types_from_msg, get_typestore
from rosbags.typesys.store import Typestore

from dwatune.errors import RecordingError
from dwatune.recording.fastdecode import FAST_DECODERS, STANDARD_DIGESTS

log = logging.getLogger(__name__)

Format = Literal["ros1-bag", "ros2-sqlite3", "ros2-mcap", "mcap-ros2", "mcap-ros1"]
DISTROS = {s.value.removeprefix("ros2_").removeprefix("ros1_"): s for s in Stores}


def _library_errors() -> tuple[type[Exception], ...]:
    """What the libraries under the readers raise on corrupt data: bz2 an OSError, lz4 a
    RuntimeError, zstd its own error class (whichever zstd module is installed), and apsw
    (rosbags' sqlite3 driver) its own errors."""
    found: list[type[Exception]] = [OSError, RuntimeError]
    for module, name in (
        ("compression.zstd", "ZstdError"),
        ("backports.zstd", "ZstdError"),
        ("zstandard", "ZstdError"),
        ("apsw", "Error"),
    ):
        try:
            found.append(getattr(importlib.import_module(module), name))
        except (ImportError, AttributeError):
            continue
    return tuple(found)


# Errors the readers raise for damaged files, at open time or while iterating.
_READ_ERRORS: tuple[type[Exception], ...] = (
    AnyReaderError,
    Reader1Error,
    Reader2Error,
    TypesysError,
    struct.error,
    sqlite3.DatabaseError,
    EOFError,
    UnicodeDecodeError,
    # rosbags checks some index records with assert statements
    AssertionError,
    *_library_errors(),
)
# Reading damaged bytes can also fail in the libraries' own parsing (a bad enum value, a length
# that asks for terabytes); caught only around the libraries' calls, never around dwatune's code.
_DAMAGE_ERRORS: tuple[type[Exception], ...] = (
    *_READ_ERRORS,
    ValueError,
    KeyError,
    IndexError,
    OverflowError,
    MemoryError,
)
# The standard ROS 1 tf2_msgs/TFMessage, which rosbags' noetic typestore does not carry.
ROS1_TFMESSAGE = "geometry_msgs/TransformStamped[] transforms"
_REPAIR: dict[str, str] = {
    "ros1-bag": "if the recording was cut short, `rosbag reindex` may repair it",
    "ros2-sqlite3": "if the recording was cut short, `ros2 bag reindex` may repair it",
    "ros2-mcap": "if the recording was cut short, `mcap recover` may repair it",
    "mcap-ros2": "if the recording was cut short, `mcap recover` may repair it",
    "mcap-ros1": "if the recording was cut short, `mcap recover` may repair it",
}
_MCAP_MAGIC = b"\x89MCAP0\r\n"
_BAG_MAGIC = b"#ROSBAG V2.0\n"


class _Damaged(Exception):
    """A reader library failed on the bytes of a file (the cause says how)."""


_OPEN_ERRORS: tuple[type[Exception], ...] = (_Damaged, *_READ_ERRORS)
_DECODE_ERRORS: tuple[type[Exception], ...] = (SerdeError, *_DAMAGE_ERRORS)


@dataclass(frozen=True, slots=True)
class TopicMeta:
    """One topic of a recording: its type, message count, and whether dwatune can decode it."""

    name: str
    msgtype: str
    count: int
    decodes: bool
    why_not: str | None = None


@dataclass(slots=True)
class Source:
    """An open recording: topics, raw messages in receive-time order, and their decoder.

    Use it as a context manager (``with open_source(paths) as src``); it closes the files.
    """

    paths: tuple[Path, ...]
    format: Format
    start_ns: int
    end_ns: int
    topics: dict[str, TopicMeta]
    typestore: Typestore
    definitions_from: str
    _cdr: bool
    _stack: ExitStack
    _reader: AnyReader | None = None
    _mcap: Any = None
    _connections: dict[str, list[Connection]] = field(default_factory=dict)

    def __enter__(self) -> Source:
        return self

    def __exit__(self, *exc: object) -> None:
        self._stack.close()

    @property
    def name(self) -> str:
        """The recording's file name (the first part's, for split bags)."""
        return self.paths[0].name

    def raw(
        self, topics: Iterable[str], window_ns: tuple[int, int] | None = None
    ) -> Iterator[tuple[str, int, bytes | memoryview]]:
        """Yield ``(topic, receive_ns, data)`` of the given topics, in receive-time order;
        with ``window_ns = (lo, hi)``, only the messages received from ``lo`` to ``hi``
        (both included), found through the file's index where it has one.

        Raises:
            RecordingError: The file is damaged part-way.
        """
        wanted = [t for t in topics if t in self.topics]
        if not wanted or (window_ns is not None and window_ns[1] < window_ns[0]):
            return
        # Both readers take a half-open [start, stop) range.
        start, stop = (None, None) if window_ns is None else (window_ns[0], window_ns[1] + 1)
        try:
            if self._reader is not None:
                conns = [c for t in wanted for c in self._connections[t]]
                for conn, stamp, data in self._reader.messages(conns, start, stop):
                    yield conn.topic, stamp, data
            else:
                for _, channel, message in self._mcap.iter_messages(wanted, start, stop):
                    yield channel.topic, message.log_time, message.data
        except _DAMAGE_ERRORS as err:
            reason = str(err) or "an index or record is inconsistent"
            msg = f"{self.name}: cannot read past a damaged part ({reason}); {_REPAIR[self.format]}"
            raise RecordingError(msg) from err

    def fast_decoder(self, topic: str) -> Callable[[bytes | memoryview], Any] | None:
        """The fast decoder of ``topic``'s type, if it has one and the recording defines the
        type as the standard ROS one (a decoder returns None where the bytes do not fit)."""
        meta = self.topics[topic]
        decoder = FAST_DECODERS.get(meta.msgtype)
        if decoder is None or not meta.decodes:
            return None
        ros1 = not self._cdr
        version = 1 if ros1 else 2
        _, digest = self.typestore.generate_msgdef(meta.msgtype, ros_version=version)
        if digest != STANDARD_DIGESTS[version][meta.msgtype]:
            return None
        return functools.partial(decoder, ros1=ros1)

    def decode(self, topic: str, data: bytes | memoryview) -> Any:
        """Return the message object of ``data`` from ``topic``.

        Raises:
            RecordingError: The topic's type is not decodable or the bytes do not match it.
        """
        meta = self.topics[topic]
        if not meta.decodes:
            msg = f"{self.name}: topic {topic} cannot be decoded: {meta.why_not}"
            raise RecordingError(msg)
        try:
            if self._cdr:
                return self.typestore.deserialize_cdr(data, meta.msgtype)
            return self.typestore.deserialize_ros1(data, meta.msgtype)
        except _DECODE_ERRORS as err:
            msg = f"{self.name}: a {meta.msgtype} message on {topic} does not decode: {err}"
            raise RecordingError(msg) from err


def _distro(distro: str) -> Stores:
    """The rosbags store of a ROS distribution's name.

    Raises:
        RecordingError: The distribution is unknown.
    """
    store = DISTROS.get(distro.lower())
    if store is None or store is Stores.EMPTY:
        names = ", ".join(sorted(k for k, v in DISTROS.items() if v is not Stores.EMPTY))
        msg = f"unknown ROS distribution {distro!r}; expected one of {names}"
        raise RecordingError(msg)
    return store


@functools.cache
def distro_store(distro: str) -> Typestore:
    """Return the rosbags typestore of a ROS distribution (``humble``, ``noetic``, ...), one
    object per distribution and never changed.

    Raises:
        RecordingError: The distribution is unknown.
    """
    return get_typestore(_distro(distro))


def detect_format(paths: Sequence[Path]) -> Format:
    """Return the container format of ``paths`` after checking they exist and look right.

    Raises:
        RecordingError: A path is missing, empty, or not a recording.
    """
    if not paths:
        msg = "no recording given"
        raise RecordingError(msg)
    for path in paths:
        if not path.exists():
            msg = f"{path}: no such file or folder"
            raise RecordingError(msg)
    if len(paths) > 1 and not all(p.suffix == ".bag" and p.is_file() for p in paths):
        msg = f"{paths[0]}: only ROS 1 .bag files can be split across several files"
        raise RecordingError(msg)
    path = paths[0]
    if path.is_dir():
        meta = path / "metadata.yaml"
        if not meta.is_file():
            msg = f"{path}: folder has no metadata.yaml, so it is not a ROS 2 bag"
            raise RecordingError(msg)
        storage = re.search(r"storage_identifier:\s*(\S+)", meta.read_text(errors="replace"))
        return (
            "ros2-mcap" if storage and storage.group(1).strip("'\"") == "mcap" else "ros2-sqlite3"
        )
    with path.open("rb") as fh:
        head = fh.read(4096)
    if path.suffix == ".bag":
        if not head.startswith(_BAG_MAGIC):
            msg = f"{path}: not a ROS 1 bag (the file does not start with '#ROSBAG V2.0')"
            raise RecordingError(msg)
        return "ros1-bag"
    if path.suffix == ".mcap":
        if not head.startswith(_MCAP_MAGIC):
            msg = f"{path}: not an MCAP file (bad magic bytes)"
            raise RecordingError(msg)
        return "mcap-ros1" if re.search(rb"ros1", head[8:64]) else "mcap-ros2"
    if path.suffix == ".db3":
        return "ros2-sqlite3"
    msg = f"{path}: unknown recording format; expected a .bag, a .mcap or a ROS 2 bag folder"
    raise RecordingError(msg)


def open_source(paths: Sequence[Path], *, distro: str | None = None) -> Source:
    """Open a recording for reading.

    The typestore holds the recording's own message definitions first; types it lacks come from
    ``distro`` (default: humble, or noetic for ROS 1 containers). A topic whose type is in
    neither is marked as not decodable and never stops a read.

    Raises:
        RecordingError: The files are missing, damaged or not a recording.
    """
    paths = tuple(Path(p) for p in paths)
    fmt = detect_format(paths)
    ros1 = fmt in ("ros1-bag", "mcap-ros1")
    fallback = distro or ("noetic" if ros1 else "humble")
    _distro(fallback)  # an unknown name fails before any reading
    stack = ExitStack()
    try:
        if fmt == "mcap-ros1":
            return _open_mcap_ros1(paths, fmt, fallback, stack)
        return _open_rosbags(paths, fmt, fallback, stack)
    except FileNotFoundError as err:
        stack.close()
        msg = f"{paths[0]}: {err}"
        raise RecordingError(msg) from err
    except _OPEN_ERRORS as err:
        stack.close()
        names = ", ".join(str(p) for p in paths)
        cause = err.__cause__ if isinstance(err, _Damaged) else err
        reason = str(cause) or "an index or record is inconsistent"
        msg = f"{names}: cannot open as {fmt}: {reason}; {_REPAIR[fmt]}"
        raise RecordingError(msg) from err
    except BaseException:
        stack.close()
        raise


# Recordings with the same definitions share one store (registering generates a class per
# type); stores are only read once built.
_MERGED: dict[tuple[str, str | None], Typestore] = {}


def _merged_store(
    own: Typestore | None, distro: str, needed: Iterable[str | None]
) -> tuple[Typestore, str]:
    """A typestore with ``own``'s definitions and, if the ``needed`` types are not all in them,
    the ``distro``'s for the types ``own`` lacks; and where its definitions came from.

    ``own`` itself serves when it is complete (as a ROS 1 bag's always is): the distro's
    typestore, ~440 classes in a module that takes longer to import than a small recording to
    read, is only built for a recording that lacks definitions.
    """
    origin = "distro" if own is None else "recording"
    own_defs = dict(own.fielddefs) if own is not None else {}
    complete = own is not None and not _lacking(own_defs, needed)
    key = (repr(sorted(own_defs.items())), None if complete else distro.lower())
    if key in _MERGED:
        return _MERGED[key], origin
    if own is not None and complete:
        store = own
    else:
        fallback = distro_store(distro)
        store = get_typestore(Stores.EMPTY)
        store.register(own_defs)
        # The fallback's own classes, not new ones generated from its definitions: building
        # ~440 classes took most of a small recording's `info`.
        for name in fallback.fielddefs.keys() - store.fielddefs.keys():
            store.fielddefs[name] = fallback.fielddefs[name]
            store.types[name] = fallback.types[name]
    if len(_MERGED) >= 16:
        del _MERGED[next(iter(_MERGED))]
    _MERGED[key] = store
    return store, origin


def _lacking(fielddefs: Mapping[str, Any], needed: Iterable[str | None]) -> set[str]:
    """The types among ``needed`` and the types their fields use that ``fielddefs`` lacks."""
    lacking: set[str] = set()
    todo = [t for t in needed if t is not None]
    seen: set[str] = set()
    while todo:
        name = todo.pop()
        if name in seen:
            continue
        seen.add(name)
        if name not in fielddefs:
            lacking.add(name)
            continue
        for _, desc in fielddefs[name][1]:
            # (NAME, type) for a message field; (ARRAY or SEQUENCE, ((kind, type), n)) for
            # a list of them; base types name no message.
            if desc[0] == Nodetype.NAME:
                todo.append(desc[1])
            elif desc[0] in (Nodetype.ARRAY, Nodetype.SEQUENCE) and desc[1][0][0] == Nodetype.NAME:
                todo.append(desc[1][0][1])
    return lacking


def _topic_table(
    entries: Iterable[tuple[str, str | None, int]], store: Typestore
) -> dict[str, TopicMeta]:
    topics: dict[str, TopicMeta] = {}
    for name, msgtype, count in entries:
        if msgtype is None:
            topics[name] = TopicMeta(name, "?", count, False, "several types on one topic")
        elif msgtype in store.fielddefs:
            topics[name] = TopicMeta(name, msgtype, count, True)
        else:
            why = "no definition of the type in the recording or the distro typestore"
            topics[name] = TopicMeta(name, msgtype, count, False, why)
    return topics


def _open_rosbags(paths: tuple[Path, ...], fmt: Format, distro: str, stack: ExitStack) -> Source:
    try:
        # AnyReader wants a default store only to open a bag without definitions; dwatune
        # decodes with its merged store, which has the distro's types then.
        reader = AnyReader(list(paths), default_typestore=get_typestore(Stores.EMPTY))
        stack.enter_context(reader)
    except FileNotFoundError:
        raise
    except _DAMAGE_ERRORS as err:
        raise _Damaged(err) from err
    own = reader.typestore if any(c.msgdef.data for c in reader.connections) else None
    store, origin = _merged_store(own, distro, (i.msgtype for i in reader.topics.values()))
    connections: dict[str, list[Connection]] = {}
    for conn in reader.connections:
        connections.setdefault(conn.topic, []).append(conn)
    entries = [(name, info.msgtype, info.msgcount) for name, info in reader.topics.items()]
    return Source(
        paths=paths,
        format=fmt,
        start_ns=reader.start_time if reader.message_count else 0,
        end_ns=reader.end_time if reader.message_count else 0,
        topics=_topic_table(entries, store),
        typestore=store,
        definitions_from=origin,
        _cdr=reader.is2,
        _stack=stack,
        _reader=reader,
        _connections=connections,
    )


def _open_mcap_ros1(paths: tuple[Path, ...], fmt: Format, distro: str, stack: ExitStack) -> Source:
    from mcap.exceptions import McapError
    from mcap.reader import make_reader

    mcap_errors: tuple[type[Exception], ...] = (*_DAMAGE_ERRORS, McapError)
    handle = stack.enter_context(paths[0].open("rb"))
    try:
        mcap = make_reader(handle)
        summary = mcap.get_summary()
    except mcap_errors as err:
        msg = f"{paths[0]}: cannot read the MCAP summary ({err}); {_REPAIR['mcap-ros1']}"
        raise RecordingError(msg) from err
    if summary is None:
        msg = f"{paths[0]}: MCAP file has no summary section; re-index it with `mcap recover`"
        raise RecordingError(msg)
    own: dict[str, Any] = {}
    for schema in summary.schemas.values():
        if schema.encoding == "ros1msg" and schema.data:
            name = _ros2_name(schema.name)
            own.update(get_types_from_msg(schema.data.decode(), name))
    counts = summary.statistics.channel_message_counts if summary.statistics else {}
    entries = []
    for cid, channel in summary.channels.items():
        channel_schema = summary.schemas.get(channel.schema_id)
        msgtype = _ros2_name(channel_schema.name) if channel_schema else None
        entries.append((channel.topic, msgtype, counts.get(cid, 0)))
    own_store = get_typestore(Stores.EMPTY)
    own_store.register(own)
    needed = (msgtype for _, msgtype, _ in entries)
    store, origin = _merged_store(own_store if own else None, distro, needed)
    stats = summary.statistics
    return Source(
        paths=paths,
        format=fmt,
        start_ns=stats.message_start_time if stats else 0,
        end_ns=stats.message_end_time if stats else 0,
        topics=_topic_table(entries, store),
        typestore=store,
        definitions_from=origin,
        _cdr=False,
        _stack=stack,
        _mcap=_McapIter(mcap),
    )


def _ros2_name(ros1_name: str) -> str:
    """``nav_msgs/Odometry`` -> ``nav_msgs/msg/Odometry``, the names rosbags' typestores use."""
    pkg, _, name = ros1_name.rpartition("/")
    return ros1_name if "/msg/" in ros1_name or not pkg else f"{pkg}/msg/{name}"


@dataclass(slots=True)
class _McapIter:
    """mcap's reader with its damage errors turned into the ones :meth:`Source.raw` catches."""

    reader: Any

    def iter_messages(
        self, topics: list[str], start: int | None, stop: int | None
    ) -> Iterator[tuple[Any, Any, Any]]:
        from mcap.exceptions import McapError

        try:
            yield from self.reader.iter_messages(
                topics=topics, starting_at=start, ending_before=stop
            )
        except McapError as err:
            raise EOFError(str(err)) from err


_SPLIT = re.compile(r"^(?P<stem>.+)_(?P<index>\d+)\.bag$")
# rosbag record --split starts the next part right where the last one ended.
_SPLIT_GAP_NS = 5_000_000_000


def _bag_span(path: Path) -> tuple[int, int] | None:
    """First and last message times of a ROS 1 bag, or None if it does not open."""
    try:
        with Reader1(path) as bag:
            return (bag.start_time, bag.end_time) if bag.message_count else None
    except _READ_ERRORS:
        return None


def group_recordings(paths: Sequence[Path]) -> list[tuple[Path, ...]]:
    """Group command-line paths into recordings.

    ``name_0.bag``, ``name_1.bag``, ... form one recording when their indices are consecutive
    and each part starts within a few seconds of the previous one's end, as ``rosbag record
    --split`` writes them; any other path, or a part that does not follow on, is a recording
    of its own. Order follows the first appearance of each recording.
    """
    stems: dict[str, list[tuple[int, Path]]] = {}
    order: list[str] = []
    for path in paths:
        m = _SPLIT.match(path.name)
        key = str(path.parent / m.group("stem")) if m else f"\0{path}"
        if key not in stems:
            order.append(key)
        stems.setdefault(key, []).append((int(m.group("index")) if m else 0, path))
    groups: list[tuple[Path, ...]] = []
    for key in order:
        parts = sorted(stems[key])
        current = [parts[0]]
        for part in parts[1:]:
            if not _follows(current[-1], part):
                groups.append(tuple(p for _, p in current))
                current = []
            current.append(part)
        groups.append(tuple(p for _, p in current))
    return groups


def _follows(previous: tuple[int, Path], part: tuple[int, Path]) -> bool:
    if part[0] != previous[0] + 1:
        return False
    before, after = _bag_span(previous[1]), _bag_span(part[1])
    if before is None or after is None:
        return True  # a damaged part stays with its run, so that opening it says what is wrong
    return -_SPLIT_GAP_NS <= after[0] - before[1] <= _SPLIT_GAP_NS
