"""What revisited DWA's search kernel shares between rollouts: footprint costs by vertex cells,
and the order the samples are rolled out in.

The footprint cost of a pose is a function of the cells its vertices fall in (the outline is
Bresenham between them, an off-map vertex counts by its place in the walk), so two poses with
the same vertex cells have the same cost. The 3-D loop's rollouts start at one pose and spread
slowly: in one tick of 32,000 escape samples a few thousand vertex-cell tuples cover some
hundred thousand poses. :class:`FootprintCache` keeps each tuple's exact cost, found once
(:func:`_outline_cost_kernel`); the search kernel looks it up in its pose loop. The exact cost
equals TrajectoryPlanner's floor-bounded footprint check wherever the rollout reads it
(``max(occ, f, centre)`` and ``f < 0``).

:func:`_stable_argsort_kernel` orders the samples by their least possible cost as a stable
``np.argsort`` does, by radix on the float's bits (a third of numba's mergesort time).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numpy.typing import NDArray

from dwatune._jit import kernel
from dwatune.planners.shared.raster import _line_cost_kernel
from dwatune.planners.trajectory.footprint import _edge_bound_kernel
from dwatune.types import F64

I64 = NDArray[np.int64]

#: Slots of a cache (a power of two); it takes new tuples until half of them are used.
CACHE_SLOTS = 1 << 15


class FootprintCache(NamedTuple):
    """Exact footprint costs by vertex cells: slot ``s`` holds the tuple ``keys[s]`` (cell
    index ``my * size_x + mx`` per vertex, -1 off the map) when ``used[s]``, its cost in
    ``costs[s]``; ``held[0]`` tuples are held. ``cells`` is scratch for one tuple's cells."""

    keys: I64
    costs: F64
    used: NDArray[np.bool_]
    held: I64
    cells: I64


def footprint_cache(vertices: int, slots: int = CACHE_SLOTS) -> FootprintCache:
    """An empty cache for a footprint of ``vertices`` vertices (``slots`` a power of two)."""
    if slots < 2 or slots & (slots - 1):
        msg = f"slots must be a power of two of at least 2, got {slots}"
        raise ValueError(msg)
    k = max(1, vertices)
    return FootprintCache(
        keys=np.empty((slots, k), dtype=np.int64),
        costs=np.empty(slots),
        used=np.zeros(slots, dtype=np.bool_),
        held=np.zeros(1, dtype=np.int64),
        cells=np.empty((k, 2), dtype=np.int64),
    )


@kernel
def _outline_cost_kernel(
    data: NDArray[np.uint8], block_max: NDArray[np.uint8], shift: int, cells: I64
) -> float:
    """CostmapModel::footprintCost of the outline through the vertex ``cells`` (K >= 3 rows,
    -1 for a vertex off the map), walked as ``_footprint_cost_kernel`` walks it: vertex 0 off
    the map gives -3, then edge i gives -3 when vertex i + 1 is off the map, else its line's
    -2 or -1; otherwise the largest outline cost. ``block_max`` holds the maxima of
    ``2^shift`` blocks: an edge whose blocks all hold 0 costs 0 and is not rasterised."""
    k = cells.shape[0]
    if cells[0, 0] < 0:
        return -3.0
    best = 0
    for i in range(k):
        j = i + 1 if i + 1 < k else 0
        if cells[j, 0] < 0:
            return -3.0
        ax, ay, bx, by = cells[i, 0], cells[i, 1], cells[j, 0], cells[j, 1]
        if _edge_bound_kernel(block_max, shift, ax, ay, bx, by) == 0:
            continue
        line = _line_cost_kernel(data, ax, ay, bx, by)
        if line < 0:
            return float(line)
        best = max(best, line)
    return float(best)


@kernel
def _stable_argsort_kernel(values: F64) -> I64:
    """``np.argsort(values, kind="stable")`` for values without NaN: LSD radix over 11-bit
    digits of the float's order-preserving bits (-0.0 counts as 0.0), digits every value
    shares skipped."""
    n = values.shape[0]
    bits = (values + 0.0).view(np.uint64)
    keys = np.empty(n, dtype=np.uint64)
    sign = np.uint64(1) << np.uint64(63)
    for i in range(n):
        keys[i] = ~bits[i] if bits[i] & sign else bits[i] | sign
    order = np.arange(n)
    spare = np.empty(n, dtype=np.int64)
    digit_mask = np.uint64(2047)
    for d in range(6):
        shift = np.uint64(11 * d)
        counts = np.zeros(2049, dtype=np.int64)
        for i in range(n):
            counts[int((keys[i] >> shift) & digit_mask) + 1] += 1
        if n == 0 or counts.max() == n:
            continue
        for b in range(2048):
            counts[b + 1] += counts[b]
        for j in range(n):
            i = order[j]
            b = int((keys[i] >> shift) & digit_mask)
            spare[counts[b]] = i
            counts[b] += 1
        order, spare = spare, order
    return order


def stable_argsort(values: F64) -> I64:
    """The indices that sort ``values`` (1-D, no NaN), equal values in index order."""
    v = np.ascontiguousarray(values, dtype=np.float64)
    if v.ndim != 1 or np.isnan(v).any():
        msg = f"values must be 1-D without NaN, got shape {v.shape}"
        raise ValueError(msg)
    return _stable_argsort_kernel(v)
