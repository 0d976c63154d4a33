"""An exact shortcut for the obstacle critic's footprint checks (numba).

The critic only uses a pose's footprint cost f through ``f < 0`` and ``max(f, floor)``, where
``floor`` is the centre cell's cost (and, without sum_scores, the trajectory's cost so far). So
f need not be computed when it is known to be non-negative and at most ``floor``; and f < 0
exactly when a vertex is off the map or an outline cell is 254 or 255, whatever the order.

Three bounds, from the costmap's maxima over blocks of ``2^shift`` cells (edge blocks clipped),
each accepted only when below 254 and at most ``floor``:

- the centre test: every outline cell of a footprint of radius ``rho`` (largest vertex
  distance) placed with its centre in cell (mx, my) lies in the square of half-width
  ``R = floor(rho / res + 1e-6) + 1`` cells around (mx, my); with that square on the map no
  vertex is off it, and the maximum over the square's blocks (one read of a table of block
  neighbourhood maxima) bounds f;
- the box test: with the vertex cells computed (all on the map), the blocks of their bounding
  box bound f (four reads of a sparse table of block maxima);
- the edge test: Bresenham never leaves the box of an edge's end cells, so the blocks that box
  touches bound the edge; an edge that passes is not rasterised, every other edge is, exactly.

The square's half-width holds with the margin of 1e-6 cells while coordinates over ``res`` stay
below :data:`MAX_CELLS` (double rounding errors are then below 1e-8 cells); beyond that the
centre test is off.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from dwatune._jit import kernel
from dwatune.planners.shared.raster import _line_cost_kernel
from dwatune.types import F64

U8 = NDArray[np.uint8]
I64 = NDArray[np.int64]

MAX_CELLS = 1e8
"""The largest |coordinate| / resolution (map corners, footprint radius) for the centre test."""


@kernel
def _square_cells_kernel(fx: F64, fy: F64, resolution: float, max_cells: float) -> int:
    """Return R: outline cells lie within R cells of the centre cell (-1: no bound, NaN/inf)."""
    cells = 0.0
    for k in range(fx.shape[0]):
        c = math.hypot(fx[k], fy[k]) / resolution + 1e-6
        if not c < max_cells:  # NaN too
            return -1
        cells = max(cells, c)
    return int(cells) + 1


@kernel
def _neighbourhood_max_kernel(block_max: U8, r: int) -> U8:
    """``out[j, i]`` = the maximum of ``block_max`` over rows j - r .. j + r, columns i - r ..
    i + r (clipped to the grid)."""
    nby, nbx = block_max.shape
    rows = np.zeros((nby, nbx), dtype=np.uint8)
    for j in range(nby):
        for i in range(nbx):
            m = 0
            for k in range(max(0, i - r), min(nbx, i + r + 1)):
                m = max(m, block_max[j, k])
            rows[j, i] = m
    out = np.zeros((nby, nbx), dtype=np.uint8)
    for j in range(nby):
        for i in range(nbx):
            m = 0
            for k in range(max(0, j - r), min(nby, j + r + 1)):
                m = max(m, rows[k, i])
            out[j, i] = m
    return out


@kernel
def _sparse_table_kernel(block_max: U8, levels: int) -> NDArray[np.uint8]:
    """``out[a, b, j, i]`` = the maximum of ``block_max`` over rows j .. j + 2^b - 1 and columns
    i .. i + 2^a - 1 (clipped), for a, b in 0 .. ``levels``: any box of blocks in four reads."""
    nby, nbx = block_max.shape
    out = np.zeros((levels + 1, levels + 1, nby, nbx), dtype=np.uint8)
    out[0, 0] = block_max
    for a in range(levels + 1):
        if a > 0:
            half = 1 << (a - 1)
            for j in range(nby):
                for i in range(nbx):
                    m = out[a - 1, 0, j, i]
                    if i + half < nbx:
                        m = max(m, out[a - 1, 0, j, i + half])
                    out[a, 0, j, i] = m
        for b in range(1, levels + 1):
            half = 1 << (b - 1)
            for j in range(nby):
                for i in range(nbx):
                    m = out[a, b - 1, j, i]
                    if j + half < nby:
                        m = max(m, out[a, b - 1, j + half, i])
                    out[a, b, j, i] = m
    return out


@kernel
def _box_max_kernel(sparse: NDArray[np.uint8], x0: int, y0: int, x1: int, y1: int) -> int:
    """The maximum over blocks x0 .. x1, y0 .. y1 (inclusive, x0 <= x1, y0 <= y1)."""
    levels = sparse.shape[0] - 1
    a = 0
    while a < levels and (2 << a) <= x1 - x0 + 1:
        a += 1
    b = 0
    while b < levels and (2 << b) <= y1 - y0 + 1:
        b += 1
    step_x = 1 << a
    step_y = 1 << b
    bound = 0
    j = y0
    while True:
        row = min(j, y1 - step_y + 1)
        i = x0
        while True:
            col = min(i, x1 - step_x + 1)
            bound = max(bound, sparse[a, b, row, col])
            if col + step_x > x1:
                break
            i += step_x
        if row + step_y > y1:
            break
        j += step_y
    return int(bound)


@kernel
def _edges_above_kernel(
    data: U8, sparse: NDArray[np.uint8], shift: int, cells: I64, floor: float
) -> float:
    """The outline cost between the vertex cells ``cells`` (K, 2), all on the map.

    Returns -1 if an outline cell is 254 or 255; else the largest outline cost, or ``floor``
    when that is known to be at most ``floor``: an edge whose blocks (``sparse``:
    :func:`_sparse_table_kernel` of the blocks of ``2^shift`` cells; ``shift`` < 0: none)
    hold nothing above ``floor`` and no 254 or 255 is not rasterised.
    """
    k = cells.shape[0]
    best = floor
    for i in range(k):
        j = i + 1 if i + 1 < k else 0
        ax, ay, bx, by = cells[i, 0], cells[i, 1], cells[j, 0], cells[j, 1]
        if shift >= 0:
            bound = _box_max_kernel(
                sparse,
                min(ax, bx) >> shift,
                min(ay, by) >> shift,
                max(ax, bx) >> shift,
                max(ay, by) >> shift,
            )
            if bound < 254 and bound <= floor:
                continue
        line = _line_cost_kernel(data, ax, ay, bx, by)
        if line < 0:
            return -1.0
        best = max(best, float(line))
    return best
