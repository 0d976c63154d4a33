"""costmap_2d's grid primitives, shared by the obstacle layer and the master grid.

- ``world_to_map``: off the map if ``w < origin``, else ``int((w - origin) / res)``, off the map
  if ``>= size`` (``Costmap2D::worldToMap``); ``world_to_map_enforce_bounds`` clamps instead.
- ``size_in_meters``: ``(size - 1 + 0.5) * res``, the original's (the centre of the last cell),
  which is what the rolling window centres with.
- ``shift_window``: ``Costmap2D::updateOrigin``: move the origin by whole cells, truncated toward
  zero, keep the overlap, fill the new cells with the grid's default value.
- ``_line_kernel``: ``raytraceLine``/``bresenham2D`` on flat cell offsets: the dominant axis is
  stepped ``min(int(scale * |d|), |d|)`` times with ``scale = min(1, max_length / hypot)``, the
  start and the last cell reached both included.
- ``fill_polygon``: ``setConvexPolygonCost``: nothing if a vertex is off the map, else the
  outline cells (every edge, closing edge included) and, column by column, the cells between the
  lowest and highest outline cell of the column, ends included. The original walks the outline
  sorted by x two cells at a time; a closed outline has at least two cells in every column it
  spans (a vertex cell counts twice, once per edge), so its pairs never straddle two columns and
  the walk is this per-column range (the tests compare it with the original's walk).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from dwatune._jit import kernel
from dwatune.types import F64

U8 = NDArray[np.uint8]
I64 = NDArray[np.int64]

UNBOUNDED = 4_294_967_295
"""``UINT_MAX``: a ray length that never shortens a line."""


def size_in_meters(size: int, resolution: float) -> float:
    """``Costmap2D::getSizeInMetersX``: the centre of the last cell, not the edge."""
    return (size - 1 + 0.5) * resolution


def world_to_map(
    wx: float, wy: float, origin_x: float, origin_y: float, res: float, size_x: int, size_y: int
) -> tuple[int, int] | None:
    """The cell holding ``(wx, wy)``, or None off the map."""
    if wx < origin_x or wy < origin_y:
        return None
    mx = int((wx - origin_x) / res)
    my = int((wy - origin_y) / res)
    if mx < size_x and my < size_y:
        return mx, my
    return None


def world_to_map_enforce_bounds(
    wx: float, wy: float, origin_x: float, origin_y: float, res: float, size_x: int, size_y: int
) -> tuple[int, int]:
    """The cell holding ``(wx, wy)``, clamped to the map (``worldToMapEnforceBounds``)."""
    if wx < origin_x:
        mx = 0
    elif wx >= res * size_x + origin_x:
        mx = size_x - 1
    else:
        mx = int((wx - origin_x) / res)
    if wy < origin_y:
        my = 0
    elif wy >= res * size_y + origin_y:
        my = size_y - 1
    else:
        my = int((wy - origin_y) / res)
    return mx, my


def shift_window(
    grid: U8,
    origin: tuple[float, float],
    resolution: float,
    new_origin: tuple[float, float],
    default: int,
) -> tuple[float, float]:
    """Move ``grid`` (in place) toward ``new_origin`` in whole cells; return its new origin.

    The shift is ``int((new - old) / res)`` cells on each axis (truncated toward zero), the new
    origin ``old + cells * res``; cells that come into the window get ``default``.
    """
    cell_ox = int((new_origin[0] - origin[0]) / resolution)
    cell_oy = int((new_origin[1] - origin[1]) / resolution)
    if cell_ox == 0 and cell_oy == 0:
        return origin
    size_y, size_x = grid.shape
    lo_x, hi_x = min(max(cell_ox, 0), size_x), min(max(cell_ox + size_x, 0), size_x)
    lo_y, hi_y = min(max(cell_oy, 0), size_y), min(max(cell_oy + size_y, 0), size_y)
    kept = grid[lo_y:hi_y, lo_x:hi_x].copy()
    grid.fill(default)
    start_x, start_y = lo_x - cell_ox, lo_y - cell_oy
    grid[start_y : start_y + kept.shape[0], start_x : start_x + kept.shape[1]] = kept
    return origin[0] + cell_ox * resolution, origin[1] + cell_oy * resolution


@kernel
def _line_kernel(
    out: I64, n: int, size_x: int, x0: int, y0: int, x1: int, y1: int, max_length: int
) -> int:
    """Append the flat offsets of the ray from (x0, y0) toward (x1, y1) to ``out[n:]``.

    Returns the new count. The ray is cut to ``max_length`` steps of its dominant axis.
    """
    dx = x1 - x0
    dy = y1 - y0
    abs_dx = abs(dx)
    abs_dy = abs(dy)
    step_x = 1 if dx > 0 else -1
    step_y = size_x if dy > 0 else -size_x
    offset = y0 * size_x + x0
    dist = math.hypot(float(dx), float(dy))
    scale = 1.0 if dist == 0.0 else min(1.0, max_length / dist)
    if abs_dx >= abs_dy:
        da, db, step_a, step_b = abs_dx, abs_dy, step_x, step_y
    else:
        da, db, step_a, step_b = abs_dy, abs_dx, step_y, step_x
    error = da // 2
    for _ in range(min(int(scale * da), da)):
        out[n] = offset
        n += 1
        offset += step_a
        error += db
        if error >= da:
            offset += step_b
            error -= da
    out[n] = offset
    return n + 1


@kernel
def _fill_polygon_kernel(
    grid: U8,
    size_x: int,
    size_y: int,
    origin_x: float,
    origin_y: float,
    res: float,
    wx: F64,
    wy: F64,
    value: int,
) -> bool:
    """Set the filled convex polygon ``(wx, wy)`` of ``grid`` (flat) to ``value``."""
    k = wx.shape[0]
    mx = np.empty(k, np.int64)
    my = np.empty(k, np.int64)
    for i in range(k):
        if not (wx[i] >= origin_x and wy[i] >= origin_y):
            return False
        fx = int((wx[i] - origin_x) / res)
        fy = int((wy[i] - origin_y) / res)
        if fx >= size_x or fy >= size_y:
            return False
        mx[i] = fx
        my[i] = fy
    if k < 3:
        return True
    outline = np.empty(k * (max(size_x, size_y) + 1), np.int64)
    n = 0
    for i in range(k):
        j = (i + 1) % k
        n = _line_kernel(outline, n, size_x, mx[i], my[i], mx[j], my[j], UNBOUNDED)
    first_x, last_x = size_x, -1
    low = np.full(size_x, size_y, np.int64)
    high = np.full(size_x, -1, np.int64)
    for c in range(n):
        grid[outline[c]] = value
        x = outline[c] % size_x
        y = outline[c] // size_x
        first_x, last_x = min(first_x, x), max(last_x, x)
        low[x], high[x] = min(low[x], y), max(high[x], y)
    for x in range(first_x, last_x + 1):
        for y in range(low[x], high[x] + 1):
            grid[y * size_x + x] = value
    return True


def fill_polygon(
    grid: U8, origin: tuple[float, float], resolution: float, polygon: F64, value: int
) -> bool:
    """``setConvexPolygonCost``: set the cells of the convex ``polygon`` (K, 2) in world
    coordinates to ``value``; False (and nothing set) if a vertex is off the map. Fewer than
    3 vertices set nothing."""
    if grid.ndim != 2 or grid.dtype != np.uint8 or not grid.flags.c_contiguous:
        msg = f"grid must be a C-contiguous uint8 (size_y, size_x) array, got {grid.dtype}"
        raise ValueError(msg)
    poly = np.ascontiguousarray(polygon, dtype=np.float64)
    if poly.ndim != 2 or poly.shape[1] != 2:
        msg = f"polygon must be (K, 2), got {poly.shape}"
        raise ValueError(msg)
    size_y, size_x = grid.shape
    return bool(
        _fill_polygon_kernel(
            grid.reshape(-1), size_x, size_y, origin[0], origin[1], resolution,
            poly[:, 0].copy(), poly[:, 1].copy(), value,
        )
    )  # fmt: skip
