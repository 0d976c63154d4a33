"""The grid primitives every footprint check, rollout and grid builder uses (numba).

One world-to-cell rule (costmap_2d worldToMap): off the map if ``w < origin``, else the cell is
``int((w - origin) / res)``, off the map if ``>= size`` (NaN counts as off the map). Lines are
Bresenham's, both ends included, walked from the first cell to the second as
base_local_planner's LineIterator walks them; three walks share that stepping and differ in what
they do with a cell: :func:`line_cost` (CostmapModel::lineCost, stops at a lethal or unknown
cell), :func:`line_clear` (TrajectoryPlanner::lineCost >= 0: stops at 253 too) and
:func:`line_cells` (the cells themselves). :func:`block_max` holds a grid's maxima over square
blocks, which bound every cell inside a box of blocks (the footprint checks' shortcuts).

Each primitive is a private kernel (called by the other kernels) behind one public function
that checks its input.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from dwatune._jit import kernel
from dwatune.types import Costmap

U8 = NDArray[np.uint8]
I64 = NDArray[np.int64]

Cell = tuple[int, int]


@kernel
def _world_to_cell_kernel(
    wx: float, wy: float, origin_x: float, origin_y: float, res: float, size_x: int, size_y: int
) -> tuple[int, int]:
    """Return ``(mx, my)``, or ``(-1, -1)`` off the map (NaN counts as off the map)."""
    if wx < origin_x or wy < origin_y:
        return -1, -1
    fx = (wx - origin_x) / res
    fy = (wy - origin_y) / res
    if not (fx < size_x and fy < size_y):
        return -1, -1
    return int(fx), int(fy)


@kernel
def _line_cost_kernel(data: U8, x0: int, y0: int, x1: int, y1: int) -> int:
    """Bresenham from (x0, y0) to (x1, y1), both ends included.

    Returns -2 at the first 255 cell, -1 at the first 254 cell, else the largest cost.
    """
    dx = abs(x1 - x0)
    dy = abs(y1 - y0)
    sx = 1 if x1 >= x0 else -1
    sy = 1 if y1 >= y0 else -1
    if dx >= dy:
        mx, my, nx, ny, den, add = sx, 0, 0, sy, dx, dy
    else:
        mx, my, nx, ny, den, add = 0, sy, sx, 0, dy, dx
    num = den // 2
    x = x0
    y = y0
    best = 0
    for _ in range(den + 1):
        c = data[y, x]
        if c >= 254:
            return -2 if c == 255 else -1
        best = max(best, c)
        num += add
        carry = 1 if num >= den else 0  # branch-free: the minor steps are irregular
        num -= carry * den
        x += mx + carry * nx
        y += my + carry * ny
    return best


@kernel
def _line_clear_kernel(data: U8, x0: int, y0: int, x1: int, y1: int) -> bool:
    """TrajectoryPlanner::lineCost >= 0: no 253, 254 or 255 cell on the Bresenham line."""
    dx = abs(x1 - x0)
    dy = abs(y1 - y0)
    sx = 1 if x1 >= x0 else -1
    sy = 1 if y1 >= y0 else -1
    if dx >= dy:
        xa, ya, xb, yb = 0, sy, sx, 0
        den, num, add, npix = dx, dx // 2, dy, dx
    else:
        xa, ya, xb, yb = sx, 0, 0, sy
        den, num, add, npix = dy, dy // 2, dx, dy
    x = x0
    y = y0
    for _ in range(npix + 1):
        c = data[y, x]
        if c == 253 or c == 254 or c == 255:
            return False
        num += add
        if num >= den:
            num -= den
            x += xa
            y += ya
        x += xb
        y += yb
    return True


@kernel
def _line_cells_kernel(buf: I64, n: int, x0: int, y0: int, x1: int, y1: int) -> int:
    """Append the Bresenham cells of one edge (both ends) to ``buf`` from row ``n``."""
    dx = abs(x1 - x0)
    dy = abs(y1 - y0)
    sx = 1 if x1 >= x0 else -1
    sy = 1 if y1 >= y0 else -1
    if dx >= dy:
        xa, ya, xb, yb = 0, sy, sx, 0
        den, num, add, npix = dx, dx // 2, dy, dx
    else:
        xa, ya, xb, yb = sx, 0, 0, sy
        den, num, add, npix = dy, dy // 2, dx, dy
    x = x0
    y = y0
    for _ in range(npix + 1):
        buf[n, 0] = x
        buf[n, 1] = y
        n += 1
        num += add
        if num >= den:
            num -= den
            x += xa
            y += ya
        x += xb
        y += yb
    return n


@kernel
def _block_max_kernel(data: U8, shift: int) -> U8:
    """The maximum of each ``2^shift`` square block of ``data`` (edge blocks clipped)."""
    size_y, size_x = data.shape
    by = (size_y + (1 << shift) - 1) >> shift
    bx = (size_x + (1 << shift) - 1) >> shift
    out = np.zeros((by, bx), dtype=np.uint8)
    for y in range(size_y):
        row = y >> shift
        for x in range(size_x):
            c = data[y, x]
            col = x >> shift
            if c > out[row, col]:
                out[row, col] = c
    return out


def world_to_cell(costmap: Costmap, x: float, y: float) -> Cell | None:
    """Return ``(mx, my)`` of the cell holding ``(x, y)``, or None off the map (NaN is off)."""
    mx, my = _world_to_cell_kernel(
        float(x), float(y), costmap.origin_x, costmap.origin_y, costmap.resolution,
        costmap.size_x, costmap.size_y,
    )  # fmt: skip
    return None if mx < 0 else (int(mx), int(my))


def _on_map(costmap: Costmap, *cells: Cell) -> tuple[int, ...]:
    out: list[int] = []
    for mx, my in cells:
        if not (0 <= mx < costmap.size_x and 0 <= my < costmap.size_y):
            msg = f"cell ({mx}, {my}) is off the {costmap.size_x} x {costmap.size_y} map"
            raise ValueError(msg)
        out += [int(mx), int(my)]
    return tuple(out)


def line_cost(costmap: Costmap, start: Cell, end: Cell) -> int:
    """CostmapModel::lineCost from cell ``start`` to cell ``end`` (both on the map, included).

    -2 at the first unknown (255) cell, -1 at the first lethal (254) one, else the largest cost.
    """
    x0, y0, x1, y1 = _on_map(costmap, start, end)
    return int(_line_cost_kernel(np.ascontiguousarray(costmap.data), x0, y0, x1, y1))


def line_clear(costmap: Costmap, start: Cell, end: Cell) -> bool:
    """Whether no cell from ``start`` to ``end`` (both on the map, included) is 253 or above."""
    x0, y0, x1, y1 = _on_map(costmap, start, end)
    return bool(_line_clear_kernel(np.ascontiguousarray(costmap.data), x0, y0, x1, y1))


def line_cells(start: Cell, end: Cell) -> I64:
    """The cells (M, 2) ``(mx, my)`` of the line from ``start`` to ``end``, both included."""
    x0, y0 = int(start[0]), int(start[1])
    x1, y1 = int(end[0]), int(end[1])
    buf = np.empty((max(abs(x1 - x0), abs(y1 - y0)) + 1, 2), dtype=np.int64)
    n = _line_cells_kernel(buf, 0, x0, y0, x1, y1)
    return buf[:n]


def block_max(data: U8, shift: int) -> U8:
    """The maxima of ``data`` (a uint8 grid) over square blocks of ``2^shift`` cells.

    ``out[j, i]`` is the largest cell of rows ``j << shift`` .. and columns ``i << shift`` ..
    (blocks at the far edges are clipped); ``shift`` is 0 to 30.
    """
    grid = np.asarray(data)
    if grid.ndim != 2 or grid.dtype != np.uint8:
        msg = f"data must be a 2-D uint8 grid, got {grid.dtype} {grid.shape}"
        raise ValueError(msg)
    if not 0 <= shift <= 30:
        msg = f"shift must be 0 to 30, got {shift}"
        raise ValueError(msg)
    return _block_max_kernel(np.ascontiguousarray(grid), int(shift))
