"""An exact shortcut for the footprint cost inside a rollout (numba).

A rollout only uses the footprint cost f through ``occ = max(occ, f, centre)`` and through
``f < 0``. With the costmap's maxima over blocks of ``2^shift`` cells, the cells of one outline
edge (all inside the bounding box of its end cells, as Bresenham never leaves it) are bounded by
the blocks that box touches. When that bound is below 254 (no lethal or unknown cell can be on
the edge) and not above the caller's floor ``max(occ, centre)``, the edge cannot change the
result and is not rasterised; every other edge is rasterised exactly.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from dwatune._jit import kernel
from dwatune.planners.shared.footprint_cost import _footprint_cost_kernel
from dwatune.planners.shared.raster import _line_cost_kernel, _world_to_cell_kernel
from dwatune.types import F64

BLOCK_SHIFT = 2


@kernel
def _column_max_kernel(src: NDArray[np.uint8], k: int) -> NDArray[np.uint8]:
    """``out[x, y] = max(src[y - k .. y + k, x])`` (transposed), 255 outside ``src``.

    van Herk / Gil-Werman: running maxima over blocks of 2k + 1 rows from each end, so the cost
    does not grow with k; a whole row at a time, so the inner loops run along memory.
    """
    size_y, size_x = src.shape
    w = 2 * k + 1
    m = ((size_y + 2 * k + w - 1) // w) * w  # padded by k rows of 255 each side, whole blocks
    padded = np.full((m, size_x), 255, dtype=np.uint8)
    padded[k : k + size_y] = src
    fwd = padded.copy()
    back = padded.copy()
    for i in range(m):
        if i % w != 0:
            up, row = fwd[i - 1], fwd[i]
            for x in range(size_x):
                if up[x] > row[x]:
                    row[x] = up[x]
    for i in range(m - 2, -1, -1):
        if i % w != w - 1:
            down, row = back[i + 1], back[i]
            for x in range(size_x):
                if down[x] > row[x]:
                    row[x] = down[x]
    out = np.empty((size_x, size_y), dtype=np.uint8)
    for y in range(size_y):
        # padded rows y .. y + 2k: the end of one block and the start of the next
        for x in range(size_x):
            a, b = back[y, x], fwd[y + 2 * k, x]
            out[x, y] = a if a > b else b
    return out


@kernel
def _reach_max_kernel(
    data: NDArray[np.uint8], fx: F64, fy: F64, resolution: float
) -> NDArray[np.uint8]:
    """The largest cost of any cell the footprint's outline can touch with the robot's centre
    in each cell: the maximum over the square of half-side ``k`` cells around it, cells off the
    map counting 255, where ``k = ceil(r / res) + 1`` and r the largest vertex distance (every
    vertex cell, so every Bresenham cell between two, lies within ``k`` cells of the centre's
    cell, one cell spare for rounding). A value below 254 means the footprint is on the map
    and meets no lethal or unknown cell, and its cost is at most that value."""
    r = 0.0
    for i in range(fx.shape[0]):
        r = max(r, math.hypot(fx[i], fy[i]))
    k = math.ceil(r / resolution) + 1
    # each pass transposes, so the second gives the square the right way round
    return _column_max_kernel(_column_max_kernel(data, k), k)


@kernel
def _reach_box_kernel(
    data: NDArray[np.uint8], fx: F64, fy: F64, resolution: float, x0: int, y0: int, x1: int,
    y1: int,
) -> NDArray[np.uint8]:  # fmt: skip
    """``_reach_max_kernel``'s values over the cells ``x0..x1`` by ``y0..y1`` alone, as
    ``out[y - y0, x - x0]`` (the box must lie on the map): a rollout reads the cells near the
    robot only, so the rest of the map is not filtered."""
    r = 0.0
    for i in range(fx.shape[0]):
        r = max(r, math.hypot(fx[i], fy[i]))
    k = math.ceil(r / resolution) + 1
    size_y, size_x = data.shape
    h = y1 - y0 + 1
    w = x1 - x0 + 1
    # the box grown by k cells each side, 255 off the map: every window the box needs
    src = np.full((h + 2 * k, w + 2 * k), 255, dtype=np.uint8)
    for yy in range(max(0, y0 - k), min(size_y, y1 + k + 1)):
        for xx in range(max(0, x0 - k), min(size_x, x1 + k + 1)):
            src[yy - y0 + k, xx - x0 + k] = data[yy, xx]
    full = _column_max_kernel(_column_max_kernel(src, k), k)
    return full[k : k + h, k : k + w].copy()


@kernel
def _edge_bound_kernel(
    block_max: NDArray[np.uint8], shift: int, x0: int, y0: int, x1: int, y1: int
) -> int:
    """The largest block maximum over the blocks the box of two cells touches."""
    bound = 0
    for row in range(min(y0, y1) >> shift, (max(y0, y1) >> shift) + 1):
        for col in range(min(x0, x1) >> shift, (max(x0, x1) >> shift) + 1):
            bound = max(bound, block_max[row, col])
    return bound


@kernel
def _footprint_cost_scratch_kernel(
    data: NDArray[np.uint8],
    block_max: NDArray[np.uint8],
    shift: int,
    resolution: float,
    origin_x: float,
    origin_y: float,
    fx: F64,
    fy: F64,
    x: float,
    y: float,
    th: float,
    cos_th: float,
    sin_th: float,
    floor: float,
    cells: NDArray[np.int64],
) -> float:
    """The footprint cost at (x, y, th), or ``floor`` when the cost is known to be in [0, floor].

    ``cos_th``/``sin_th`` are ``cos(th)``/``sin(th)``; ``cells`` is scratch for the vertices'
    cells (at least one row per vertex). Whenever the exact cost is negative or above ``floor``
    the exact cost is returned, so ``max(floor, result)`` and ``result < 0`` are those of the
    exact cost. The edges are walked in the original's order (a vertex off the map gives -3
    unless an earlier edge gave -1 or -2); an edge (or, first, the whole footprint) whose blocks
    hold nothing above ``floor`` and no 254 or 255 is not rasterised: it changes neither.
    """
    size_y, size_x = data.shape
    k = fx.shape[0]
    if k < 3 or shift < 0:
        return _footprint_cost_kernel(data, resolution, origin_x, origin_y, fx, fy, x, y, th)
    # Each vertex's cell once, up to the first off the map (``off``); first the whole
    # footprint's box: in open space one look settles it.
    lo_x = size_x
    lo_y = size_y
    hi_x = -1
    hi_y = -1
    off = k
    for i in range(k):
        cx, cy = _world_to_cell_kernel(
            x + (fx[i] * cos_th - fy[i] * sin_th),
            y + (fx[i] * sin_th + fy[i] * cos_th),
            origin_x, origin_y, resolution, size_x, size_y,
        )  # fmt: skip
        if cx < 0:
            off = i
            break
        cells[i, 0] = cx
        cells[i, 1] = cy
        lo_x = min(lo_x, cx)
        hi_x = max(hi_x, cx)
        lo_y = min(lo_y, cy)
        hi_y = max(hi_y, cy)
    if off == k:
        bound = _edge_bound_kernel(block_max, shift, lo_x, lo_y, hi_x, hi_y)
        if bound < 254 and bound <= floor:
            return floor
    if off == 0:
        return -3.0
    ax, ay = cells[0, 0], cells[0, 1]
    best = floor
    for i in range(k):
        if i + 1 < k:
            if i + 1 >= off:
                return -3.0
            bx, by = cells[i + 1, 0], cells[i + 1, 1]
        else:
            bx, by = cells[0, 0], cells[0, 1]
        bound = _edge_bound_kernel(block_max, shift, ax, ay, bx, by)
        if bound >= 254 or bound > floor:
            line = _line_cost_kernel(data, ax, ay, bx, by)
            if line < 0:
                return float(line)
            best = max(best, float(line))
        ax, ay = bx, by
    return best
