"""One clock for a whole replay: header stamps where set, else receive time moved onto them.

Recordings often carry two time bases (simulation time in headers, wall-clock receive times, or a
robot whose clock is years off), sometimes both in headers of different topics. The header clock
takes the time base of a reference topic (the odometry, where it is stamped): a stamped message
keeps its stamp, a topic whose stamps sit on another base (their offset to receive time differs
from the reference's by more than ``SAME_BASE_NS``) is shifted onto the reference's, and a message
without a stamp (a plain Twist on ``/cmd_vel``) is placed at its receive time plus the reference's
median offset. So the time bases never mix.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from dwatune.errors import RecordingError
from dwatune.recording.streams import I64

log = logging.getLogger(__name__)
ClockKind = Literal["header", "receive"]
SAME_BASE_NS = 5_000_000_000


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
    shifts_ns: Mapping[str, int] = field(default_factory=dict)
    """What is added to the stamps of topics on another time base than the reference's."""

    def times(self, topic: str, receive: I64, stamp: I64) -> I64:
        """Times on this clock of ``topic``'s messages with these receive times and stamps."""
        if self.kind == "receive":
            return receive.copy()
        shift = self.shifts_ns.get(topic, 0)
        return np.where(stamp > 0, stamp + shift, receive + self.offset_ns).astype(np.int64)


def median_ns(values: I64) -> int:
    """The median of nanosecond values, exact in integers (float64 would lose the nanoseconds
    of offsets that span decades)."""
    ordered = np.sort(values)
    n = ordered.shape[0]
    lo, hi = int(ordered[(n - 1) // 2]), int(ordered[n // 2])
    return lo + (hi - lo) // 2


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
    offsets: dict[str, int] = {}
    counts: dict[str, int] = {}
    for topic, (receive, stamp) in samples.items():
        has = stamp > 0
        if has.any():
            offsets[topic] = median_ns(stamp[has] - receive[has])
            counts[topic] = int(has.sum())
    reference = next((t for t in preference if t in offsets), None)
    if reference is None and offsets:
        reference = max(counts, key=lambda t: counts[t])
    base = offsets.get(reference, 0) if reference else 0
    shifts = {t: base - off for t, off in offsets.items() if abs(off - base) > SAME_BASE_NS}
    for topic, shift in shifts.items():
        log.info(
            "%s: header stamps %.3f s off %s's time base; shifted", topic, -shift / 1e9, reference
        )
    clock_kind: ClockKind = "header" if kind == "header" else "receive"
    return Clock(clock_kind, reference, base, offsets, shifts)
