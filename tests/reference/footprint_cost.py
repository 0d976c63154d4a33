"""Plain-Python CostmapModel footprint cost and FootprintHelper cells (no numba)."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np


def world_to_cell(
    wx: float, wy: float, ox: float, oy: float, res: float, size_x: int, size_y: int
) -> tuple[int, int] | None:
    """costmap_2d worldToMap."""
    if not (wx >= ox and wy >= oy):
        return None
    mx = int((wx - ox) / res)
    my = int((wy - oy) / res)
    if mx >= size_x or my >= size_y:
        return None
    return mx, my


def bresenham(x0: int, y0: int, x1: int, y1: int) -> Iterator[tuple[int, int]]:
    """The cells of base_local_planner's LineIterator, both ends included."""
    dx, dy = abs(x1 - x0), abs(y1 - y0)
    step_x = 1 if x1 >= x0 else -1
    step_y = 1 if y1 >= y0 else -1
    x, y = x0, y0
    if dx >= dy:
        err = dx // 2
        for _ in range(dx + 1):
            yield x, y
            err += dy
            if err >= dx:
                err -= dx
                y += step_y
            x += step_x
    else:
        err = dy // 2
        for _ in range(dy + 1):
            yield x, y
            err += dx
            if err >= dy:
                err -= dy
                x += step_x
            y += step_y


def placed(vertices: np.ndarray, x: float, y: float, th: float) -> list[tuple[float, float]]:
    """Vertices in the world, as WorldModel places them."""
    c, s = math.cos(th), math.sin(th)
    return [
        (x + (float(vx) * c - float(vy) * s), y + (float(vx) * s + float(vy) * c))
        for vx, vy in vertices
    ]


def footprint_cost(data, res, ox, oy, vertices, x, y, th) -> float:
    """CostmapModel::footprintCost, one edge at a time."""
    size_y, size_x = data.shape
    centre = world_to_cell(x, y, ox, oy, res, size_x, size_y)
    if centre is None:
        return -3.0
    if len(vertices) < 3:
        c = int(data[centre[1], centre[0]])
        if c == 255:
            return -2.0
        if c in (253, 254):
            return -1.0
        return float(c)
    pts = placed(vertices, x, y, th)
    best = 0.0
    for i in range(len(pts)):
        a = world_to_cell(*pts[i], ox, oy, res, size_x, size_y)
        if a is None:
            return -3.0
        b = world_to_cell(*pts[(i + 1) % len(pts)], ox, oy, res, size_x, size_y)
        if b is None:
            return -3.0
        line = 0.0
        for cx, cy in bresenham(a[0], a[1], b[0], b[1]):
            c = int(data[cy, cx])
            if c == 255:
                line = -2.0
                break
            if c == 254:
                line = -1.0
                break
            line = max(line, float(c))
        if line < 0:
            return line
        best = max(best, line)
    return best


def fill(outline: list[tuple[int, int]]) -> list[tuple[int, int]]:
    """FootprintHelper::getFillCells, on a Python list that grows as the original's does."""
    cells = sorted(outline, key=lambda c: c[0])
    i = 0
    for x in range(cells[0][0], cells[-1][0] + 1):
        if i >= len(cells) - 1:
            break
        lo, hi = sorted((cells[i][1], cells[i + 1][1]))
        i += 2
        while i < len(cells) and cells[i][0] == x:
            if cells[i][1] < lo:
                lo = cells[i][1]
            elif cells[i][1] > hi:
                hi = cells[i][1]
            i += 1
        cells.extend((x, yy) for yy in range(lo, hi))
    return cells


def footprint_cells(shape, res, ox, oy, vertices, x, y, th, do_fill) -> list[tuple[int, int]]:
    """FootprintHelper::getFootprintCells."""
    size_y, size_x = shape
    if len(vertices) <= 1:
        c = world_to_cell(x, y, ox, oy, res, size_x, size_y)
        return [] if c is None else [c]
    pts = placed(vertices, x, y, th)
    cells: list[tuple[int, int]] = []
    for i in range(len(pts)):
        a = world_to_cell(*pts[i], ox, oy, res, size_x, size_y)
        b = world_to_cell(*pts[(i + 1) % len(pts)], ox, oy, res, size_x, size_y)
        if a is None or b is None:
            return cells
        cells.extend(bresenham(a[0], a[1], b[0], b[1]))
    return fill(cells) if do_fill else cells


def reach_max(data: np.ndarray, vertices: np.ndarray, res: float) -> np.ndarray:
    """The largest cost within ``k = ceil(r / res) + 1`` cells (Chebyshev) of each cell, cells
    off the map counting 255; r is the largest vertex distance from the robot's centre."""
    r = max(math.hypot(float(vx), float(vy)) for vx, vy in vertices)
    k = math.ceil(r / res) + 1
    size_y, size_x = data.shape
    padded = np.full((size_y + 2 * k, size_x + 2 * k), 255, dtype=np.uint8)
    padded[k : k + size_y, k : k + size_x] = data
    out = np.empty_like(data)
    for y in range(size_y):
        for x in range(size_x):
            out[y, x] = padded[y : y + 2 * k + 1, x : x + 2 * k + 1].max()
    return out
