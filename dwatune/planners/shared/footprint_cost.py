"""The footprint check of base_local_planner (CostmapModel) and the footprint's cells.

Cells and lines are :mod:`.raster`'s (costmap_2d's worldToMap, Bresenham). Vertices are placed
as the original's WorldModel places them: ``x + (vx cos th - vy sin th)``,
``y + (vx sin th + vy cos th)``.

Footprint cost (planners.md section 1): the robot centre off the map gives -3; fewer than 3
vertices check only the centre cell (255: -2, 254 or 253: -1, else its cost); otherwise every
outline edge (i to i + 1, then the closing edge) is rasterised with Bresenham, both ends included:
a vertex off the map gives -3, an outline cell 255 gives -2, 254 gives -1, edges checked in order.
The result is the largest outline cost; the interior and the centre are never checked.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from dwatune._jit import kernel
from dwatune.planners.shared.raster import (
    _line_cells_kernel,
    _line_cost_kernel,
    _world_to_cell_kernel,
)
from dwatune.types import F64, Costmap

I64 = NDArray[np.int64]


@kernel
def _footprint_cost_kernel(
    data: NDArray[np.uint8],
    resolution: float,
    origin_x: float,
    origin_y: float,
    fx: F64,
    fy: F64,
    x: float,
    y: float,
    th: float,
) -> float:
    """CostmapModel::footprintCost of the footprint (fx, fy) placed at (x, y, th)."""
    size_y, size_x = data.shape
    cmx, cmy = _world_to_cell_kernel(x, y, origin_x, origin_y, resolution, size_x, size_y)
    if cmx < 0:
        return -3.0
    k = fx.shape[0]
    if k < 3:
        c = data[cmy, cmx]
        if c == 255:
            return -2.0
        if c == 254 or c == 253:
            return -1.0
        return float(c)
    cos_th = math.cos(th)
    sin_th = math.sin(th)
    # Each vertex's cell is computed once, in the original's order of checks: edge i tests
    # vertex i, then vertex i + 1, then its line.
    first_x, first_y = _world_to_cell_kernel(
        x + (fx[0] * cos_th - fy[0] * sin_th),
        y + (fx[0] * sin_th + fy[0] * cos_th),
        origin_x, origin_y, resolution, size_x, size_y,
    )  # fmt: skip
    if first_x < 0:
        return -3.0
    ax, ay = first_x, first_y
    best = 0
    for i in range(k):
        if i + 1 < k:
            bx, by = _world_to_cell_kernel(
                x + (fx[i + 1] * cos_th - fy[i + 1] * sin_th),
                y + (fx[i + 1] * sin_th + fy[i + 1] * cos_th),
                origin_x, origin_y, resolution, size_x, size_y,
            )  # fmt: skip
            if bx < 0:
                return -3.0
        else:
            bx, by = first_x, first_y
        line = _line_cost_kernel(data, ax, ay, bx, by)
        if line < 0:
            return float(line)
        best = max(best, line)
        ax, ay = bx, by
    return float(best)


@kernel
def _footprint_costs_kernel(
    data: NDArray[np.uint8],
    resolution: float,
    origin_x: float,
    origin_y: float,
    fx: F64,
    fy: F64,
    poses: F64,
) -> F64:
    out = np.empty(poses.shape[0], dtype=np.float64)
    for p in range(poses.shape[0]):
        out[p] = _footprint_cost_kernel(
            data, resolution, origin_x, origin_y, fx, fy, poses[p, 0], poses[p, 1], poses[p, 2]
        )
    return out


@kernel
def _fill_cells_kernel(outline: I64, size_y: int) -> I64:
    """FootprintHelper::getFillCells: columns of the x-sorted outline, scanned by pairs.

    The original sorts the outline by x (stably), then walks the columns taking the next two
    cells as the column's low and high ends (whatever their x) plus any further cells of that
    column, and appends the cells from low to high - 1; appended cells can be read back by later
    columns. Reproduced, quirks included.
    """
    n0 = outline.shape[0]
    order = np.argsort(outline[:, 0], kind="mergesort")
    min_x = outline[order[0], 0]
    max_x = outline[order[n0 - 1], 0]
    cap = n0 + (max_x - min_x + 1) * (size_y + 1)
    cells = np.empty((cap, 2), dtype=np.int64)
    for r in range(n0):
        cells[r, 0] = outline[order[r], 0]
        cells[r, 1] = outline[order[r], 1]
    n = n0
    i = 0
    for x in range(min_x, max_x + 1):
        if i >= n - 1:
            break
        if cells[i, 1] < cells[i + 1, 1]:
            lo_y = cells[i, 1]
            hi_y = cells[i + 1, 1]
        else:
            lo_y = cells[i + 1, 1]
            hi_y = cells[i, 1]
        i += 2
        while i < n and cells[i, 0] == x:
            if cells[i, 1] < lo_y:
                lo_y = cells[i, 1]
            elif cells[i, 1] > hi_y:
                hi_y = cells[i, 1]
            i += 1
        for yy in range(lo_y, hi_y):
            cells[n, 0] = x
            cells[n, 1] = yy
            n += 1
    return cells[:n].copy()


@kernel
def _footprint_cells_kernel(
    size_x: int,
    size_y: int,
    resolution: float,
    origin_x: float,
    origin_y: float,
    fx: F64,
    fy: F64,
    x: float,
    y: float,
    th: float,
    fill: bool,
) -> I64:
    """FootprintHelper::getFootprintCells: outline cells, then the scan-line fill if ``fill``.

    A vertex off the map ends the walk early with the cells found so far and no fill (as the
    original returns early).
    """
    k = fx.shape[0]
    if k <= 1:
        cmx, cmy = _world_to_cell_kernel(x, y, origin_x, origin_y, resolution, size_x, size_y)
        if cmx < 0:
            return np.empty((0, 2), dtype=np.int64)
        one = np.empty((1, 2), dtype=np.int64)
        one[0, 0] = cmx
        one[0, 1] = cmy
        return one
    cos_th = math.cos(th)
    sin_th = math.sin(th)
    # Each edge has at most max(size) + 1 cells once both ends are on the map.
    buf = np.empty((k * (max(size_x, size_y) + 1), 2), dtype=np.int64)
    n = 0
    for i in range(k):
        j = i + 1 if i + 1 < k else 0
        ax = x + (fx[i] * cos_th - fy[i] * sin_th)
        ay = y + (fx[i] * sin_th + fy[i] * cos_th)
        x0, y0 = _world_to_cell_kernel(ax, ay, origin_x, origin_y, resolution, size_x, size_y)
        if x0 < 0:
            return buf[:n].copy()
        bx = x + (fx[j] * cos_th - fy[j] * sin_th)
        by = y + (fx[j] * sin_th + fy[j] * cos_th)
        x1, y1 = _world_to_cell_kernel(bx, by, origin_x, origin_y, resolution, size_x, size_y)
        if x1 < 0:
            return buf[:n].copy()
        n = _line_cells_kernel(buf, n, x0, y0, x1, y1)
    if fill and n > 0:
        return _fill_cells_kernel(buf[:n], size_y)
    return buf[:n].copy()


def _vertices(vertices: F64) -> tuple[F64, F64]:
    v = np.asarray(vertices, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 1:
        msg = f"footprint vertices must be (K, 2) with K >= 1, got {v.shape}"
        raise ValueError(msg)
    return np.ascontiguousarray(v[:, 0]), np.ascontiguousarray(v[:, 1])


def footprint_cost(costmap: Costmap, vertices: F64, x: float, y: float, th: float) -> float:
    """Return CostmapModel's footprint cost of ``vertices`` (robot frame) placed at (x, y, th).

    -3 centre or a vertex off the map, -2 an outline cell unknown (255), -1 lethal (254), else
    the largest outline cell cost (253 included: it does not reject).
    """
    fx, fy = _vertices(vertices)
    return float(
        _footprint_cost_kernel(
            np.ascontiguousarray(costmap.data),
            costmap.resolution,
            costmap.origin_x,
            costmap.origin_y,
            fx,
            fy,
            float(x),
            float(y),
            float(th),
        )
    )


def footprint_costs(costmap: Costmap, vertices: F64, poses: F64) -> F64:
    """Return :func:`footprint_cost` for each pose of ``poses`` (P, 3)."""
    fx, fy = _vertices(vertices)
    p = np.ascontiguousarray(poses, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        msg = f"poses must be (P, 3), got {p.shape}"
        raise ValueError(msg)
    return _footprint_costs_kernel(
        np.ascontiguousarray(costmap.data),
        costmap.resolution,
        costmap.origin_x,
        costmap.origin_y,
        fx,
        fy,
        p,
    )


def footprint_cells(
    costmap: Costmap, vertices: F64, x: float, y: float, th: float, fill: bool
) -> I64:
    """Return the cells (M, 2) ``(mx, my)`` of the footprint placed at (x, y, th).

    The outline (every edge by Bresenham, ends included, duplicates kept), plus the scan-line fill
    of base_local_planner's FootprintHelper when ``fill``. A footprint of one vertex gives the
    centre cell; a vertex off the map stops the walk with the cells found so far.
    """
    fx, fy = _vertices(vertices)
    return _footprint_cells_kernel(
        costmap.size_x,
        costmap.size_y,
        costmap.resolution,
        costmap.origin_x,
        costmap.origin_y,
        fx,
        fy,
        float(x),
        float(y),
        float(th),
        bool(fill),
    )
