"""The clock's measurements with plain loops over Python ints: the reference for
``dwatune.recording.clock`` (which works on arrays, in chunks, with partial sorts)."""

from __future__ import annotations

import numpy as np

SAME_BASE_NS = 5_000_000_000
KNOTS = 500


def median(values):
    """The median of integers: the mean of the two middle ones, rounded down."""
    ordered = sorted(values)
    n = len(ordered)
    lo, hi = ordered[(n - 1) // 2], ordered[n // 2]
    return lo + (hi - lo) // 2


def float_median(values):
    ordered = sorted(values)
    n = len(ordered)
    return (ordered[(n - 1) // 2] + ordered[n // 2]) / 2


def offset_at(offset, knots_receive, knots_offset, receive):
    """The reference topic's offset at each receive time: linear between the knots, held
    flat outside them, rounded to the nearest ns."""
    if len(knots_receive) < 2:
        return [offset] * len(receive)
    r0 = knots_receive[0]
    xs = [float(k - r0) for k in knots_receive]
    extra = np.interp([float(r - r0) for r in receive], xs, knots_offset)
    return [offset + int(np.rint(e)) for e in extra]


def measure(samples, preference):
    """``(reference, offsets, knots_receive, knots_offset, foreign)`` of the header clock for
    ``samples``: topic -> (receive list, stamp list)."""
    stamped = {}
    for topic, (receive, stamp) in samples.items():
        rows = [(r, s) for r, s in zip(receive, stamp, strict=True) if s > 0]
        if rows:
            stamped[topic] = rows
    offsets = {t: median([s - r for r, s in rows]) for t, rows in stamped.items()}
    reference = next((t for t in preference if t in stamped), None)
    if reference is None:
        most = -1
        for t, rows in stamped.items():
            if len(rows) > most:
                reference, most = t, len(rows)
    if reference is None:
        return None, offsets, [], [], set()
    base = offsets[reference]
    rows = sorted(stamped[reference], key=lambda rs: rs[0])
    size = max(1, len(rows) // KNOTS)
    knots_r, knots_d = [], []
    for i in range(0, len(rows), size):
        block = rows[i : i + size]
        knots_r.append(median([r for r, _ in block]))
        knots_d.append(float_median([float(s - r - base) for r, s in block]))
    foreign = set()
    for t, rows in stamped.items():
        moved = offset_at(base, knots_r, knots_d, [r for r, _ in rows])
        if median([abs(s - r - m) for (r, s), m in zip(rows, moved, strict=True)]) > SAME_BASE_NS:
            foreign.add(t)
    return reference, offsets, knots_r, knots_d, foreign
