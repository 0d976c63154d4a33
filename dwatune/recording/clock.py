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


def median_ns(values: I64) -> int:
    """The median of nanosecond values, exact in integers (float64 would lose the nanoseconds
    of offsets that span decades)."""
    ordered = np.sort(values)
    n = ordered.shape[0]
    lo, hi = int(ordered[(n - 1) // 2]), int(ordered[n // 2])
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
        extra = np.interp(
            (receive - r0).astype(np.float64),
            (self.knots_receive - r0).astype(np.float64),
            self.knots_offset,
        )
        return np.asarray(self.offset_ns + np.rint(extra).astype(np.int64), np.int64)

    def moved(self, receive: I64) -> I64:
        """Receive times placed on this clock, as an unstamped message's would be."""
        if self.kind == "receive":
            return receive.copy()
        return receive + self.offset_at(receive)

    def times(self, topic: str, receive: I64, stamp: I64) -> I64:
        """Times on this clock of ``topic``'s messages with these receive times and stamps."""
        if self.kind == "receive":
            return receive.copy()
        moved = self.moved(receive)
        if topic in self.foreign:
            return moved
        return np.where(stamp > 0, stamp, moved).astype(np.int64)


def _knots(receive: I64, stamp: I64, base: int) -> tuple[I64, F64]:
    """Block medians of the offset along receive time: robust to latency jitter, and a few
    hundred points however long the recording."""
    order = np.argsort(receive, kind="stable")
    r, d = receive[order], (stamp[order] - receive[order] - base).astype(np.float64)
    size = max(1, r.shape[0] // _KNOTS)
    blocks = range(0, r.shape[0], size)
    knots_r = np.asarray([median_ns(r[i : i + size]) for i in blocks], np.int64)
    knots_d = np.asarray([float(np.median(d[i : i + size])) for i in blocks])
    return knots_r, knots_d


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
    stamped = {t: (r[s > 0], s[s > 0]) for t, (r, s) in samples.items() if np.any(s > 0)}
    offsets = {t: median_ns(s - r) for t, (r, s) in stamped.items()}
    reference = next((t for t in preference if t in stamped), None)
    if reference is None and stamped:
        reference = max(stamped, key=lambda t: stamped[t][0].shape[0])
    clock_kind: ClockKind = "header" if kind == "header" else "receive"
    if reference is None:
        return Clock(clock_kind, None, 0)
    base = offsets[reference]
    knots_r, knots_d = _knots(*stamped[reference], base)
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
    for topic, (r, s) in stamped.items():
        if median_ns(np.abs(s - r - clock.offset_at(r))) > SAME_BASE_NS:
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
