"""One clock for a whole replay: header stamps where set, else receive time moved onto them.

Recordings often carry two time bases (simulation time in headers, wall-clock receive times, or a
robot whose clock is years off), sometimes both in headers of different topics. The header clock
takes the time base of a reference topic (the odometry, where it is stamped). A stamped message
keeps its stamp. A message without one (a plain Twist on ``/cmd_vel``), or of a topic whose
stamps sit on another time base than the reference's, is placed at its receive time plus the
reference's offset between stamp and receive time *at that receive time*: the offset is
interpolated along the recording, because a simulation that does not run at real time makes it
drift (7.5 s over 90 s in a Gazebo recording). So the time bases never mix.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from dwatune.errors import RecordingError
from dwatune.recording.streams import F64, I64

log = logging.getLogger(__name__)
ClockKind = Literal["header", "receive"]
SAME_BASE_NS = 5_000_000_000
_KNOTS = 500
# Rows per step of the element-wise work: its temporaries stay small however long the recording.
_CHUNK = 1 << 14


def median_ns(values: I64) -> int:
    """The median of nanosecond values, exact in integers (float64 would lose the nanoseconds
    of offsets that span decades)."""
    return _median_in_place(values.copy())


def _median_in_place(values: I64) -> int:
    """:func:`median_ns` of ``values``, which it reorders."""
    n = values.shape[0]
    mid = sorted({(n - 1) // 2, n // 2})
    values.partition(mid)
    lo, hi = int(values[mid[0]]), int(values[mid[-1]])
    return lo + (hi - lo) // 2


@dataclass(frozen=True, slots=True)
class Clock:
    """Maps a message's (receive time, header stamp) to the replay's time line, in ns."""

    kind: ClockKind
    reference: str | None
    """The topic whose header time base is the replay's (None: no stamped topic)."""
    offset_ns: int
    """Median of header stamp minus receive time on the reference topic (0 if none)."""
    topic_offsets_ns: Mapping[str, int] = field(default_factory=dict)
    """The same median for every stamped topic measured."""
    foreign: frozenset[str] = frozenset()
    """Topics stamped on another time base: their stamps are ignored, as if unstamped."""
    drift_ns: int = 0
    """How much the reference's offset changes from its first to its last message."""
    knots_receive: I64 = field(default_factory=lambda: np.zeros(0, np.int64))
    knots_offset: F64 = field(default_factory=lambda: np.zeros(0))
    """The reference's offset along the recording, relative to ``offset_ns`` (smoothed)."""

    def offset_at(self, receive: I64) -> I64:
        """Stamp minus receive time of the reference, interpolated at these receive times."""
        if self.knots_receive.shape[0] < 2:
            return np.full(receive.shape, self.offset_ns, np.int64)
        r0 = self.knots_receive[0]
        knots = (self.knots_receive - r0).astype(np.float64)
        flat = receive.reshape(-1)
        out = np.empty(flat.shape, np.int64)
        for at in range(0, flat.shape[0], _CHUNK):
            part = slice(at, at + _CHUNK)
            extra = np.interp((flat[part] - r0).astype(np.float64), knots, self.knots_offset)
            out[part] = self.offset_ns + np.rint(extra).astype(np.int64)
        return out.reshape(receive.shape)

    def moved(self, receive: I64) -> I64:
        """Receive times placed on this clock, as an unstamped message's would be."""
        if self.kind == "receive":
            return receive.copy()
        out = self.offset_at(receive)
        out += receive
        return out

    def times(self, topic: str, receive: I64, stamp: I64) -> I64:
        """Times on this clock of ``topic``'s messages with these receive times and stamps."""
        if self.kind == "receive":
            return receive.copy()
        out = self.moved(receive)
        if topic not in self.foreign:
            np.copyto(out, stamp, where=stamp > 0)
        return out


def _median_f64(values: F64) -> float:
    """``np.median`` of NaN-free ``values`` (the same float: the mean of the middle two), which
    it reorders; without the NaN check that imports numpy.ma, a sixth of ``info``'s imports."""
    n = values.shape[0]
    mid = sorted({(n - 1) // 2, n // 2})
    values.partition(mid)
    return float((values[mid[0]] + values[mid[-1]]) / 2)


def _knots(receive: I64, stamp: I64, base: int) -> tuple[I64, F64]:
    """Block medians of the offset along receive time: robust to latency jitter, and a few
    hundred points however long the recording."""
    if not np.all(receive[:-1] <= receive[1:]):
        order = np.argsort(receive, kind="stable")
        receive, stamp = receive[order], stamp[order]
    size = max(1, receive.shape[0] // _KNOTS)
    knots_r, knots_d = [], []
    for i in range(0, receive.shape[0], size):
        r, s = receive[i : i + size], stamp[i : i + size]
        knots_r.append(median_ns(r))
        knots_d.append(_median_f64((s - r - base).astype(np.float64)))
    return np.asarray(knots_r, np.int64), np.asarray(knots_d)


def _stamped(receive: I64, stamp: I64) -> tuple[I64, I64]:
    """The receive times and stamps of the stamped messages (views where all are)."""
    mask = stamp > 0
    return (receive, stamp) if mask.all() else (receive[mask], stamp[mask])


def _offset(receive: I64, stamp: I64) -> int:
    """Median of stamp minus receive time."""
    return _median_in_place(stamp - receive)


def _off_base(clock: Clock, receive: I64, stamp: I64) -> int:
    """Median distance of the stamps from the reference's time base at their receive times."""
    away = np.empty(receive.shape, np.int64)
    for at in range(0, receive.shape[0], _CHUNK):
        part = slice(at, at + _CHUNK)
        r = receive[part]
        away[part] = np.abs(stamp[part] - r - clock.offset_at(r))
    return _median_in_place(away)


def measure_clock(
    kind: str, samples: Mapping[str, tuple[I64, I64]], preference: Sequence[str] = ()
) -> Clock:
    """Build the clock of ``kind`` from each topic's ``(receive, stamp)`` arrays.

    The reference is the first topic of ``preference`` with stamped messages, else the topic
    with the most stamped messages.

    Raises:
        RecordingError: ``kind`` is not ``header`` or ``receive``.
    """
    if kind not in ("header", "receive"):
        msg = f"unknown clock {kind!r}; expected 'header' or 'receive'"
        raise RecordingError(msg)
    # Topic by topic, so that only one topic's stamped rows are ever copied at a time.
    counts = {t: int(np.count_nonzero(s > 0)) for t, (_, s) in samples.items()}
    stamped = [t for t in samples if counts[t]]
    offsets = {t: _offset(*_stamped(*samples[t])) for t in stamped}
    reference = next((t for t in preference if t in offsets), None)
    if reference is None and stamped:
        reference = max(stamped, key=lambda t: counts[t])
    clock_kind: ClockKind = "header" if kind == "header" else "receive"
    if reference is None:
        return Clock(clock_kind, None, 0)
    base = offsets[reference]
    knots_r, knots_d = _knots(*_stamped(*samples[reference]), base)
    clock = Clock(
        clock_kind,
        reference,
        base,
        offsets,
        drift_ns=int(knots_d[-1] - knots_d[0]),
        knots_receive=knots_r,
        knots_offset=knots_d,
    )
    foreign = set()
    for topic in stamped:
        if _off_base(clock, *_stamped(*samples[topic])) > SAME_BASE_NS:
            foreign.add(topic)
            log.info("%s: stamps not on %s's time base; placed by receive time", topic, reference)
    return Clock(
        clock_kind,
        reference,
        base,
        offsets,
        frozenset(foreign),
        clock.drift_ns,
        knots_r,
        knots_d,
    )
