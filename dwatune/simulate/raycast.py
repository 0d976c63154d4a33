"""Simulated laser ranges: rays cast through an occupancy grid, or against boxes.

:func:`cast_grid` walks each ray cell by cell (Amanatides and Woo's traversal) through the
obstacle cells of a grid and returns the distance to the first obstacle cell's boundary.
:class:`GridCaster` gives the same ranges on a grid cast many times (a simulated laser): with
each cell's chessboard distance to the nearest obstacle cell computed once, a ray jumps across
open space and walks cell by cell only next to obstacles.
:func:`cast_boxes` intersects rays with axis-aligned boxes exactly (the door samples' world).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dwatune._jit import kernel
from dwatune.geometry import FloatArray

F64 = NDArray[np.float64]


def cast_boxes(
    pose: ArrayLike, angles: ArrayLike, boxes: ArrayLike, range_max: float
) -> FloatArray:
    """Distance from ``pose``'s origin to the first of ``boxes`` (xmin, ymin, xmax, ymax) along
    each of ``angles`` (rad, in ``pose``'s frame); ``inf`` where nothing is hit within
    ``range_max``."""
    p = np.asarray(pose, dtype=np.float64)
    a = p[2] + np.asarray(angles, dtype=np.float64)
    d = np.stack([np.cos(a), np.sin(a)], -1)[:, None, :]
    b = np.asarray(boxes, dtype=np.float64)
    corners = [(0, 1), (2, 1), (2, 3), (0, 3)]
    starts = np.concatenate([b[:, [i, j]] for i, j in corners])
    ends = np.concatenate([b[:, [i, j]] for i, j in corners[1:] + corners[:1]])
    e = ends - starts
    w = starts - p[:2]
    denom = d[..., 0] * e[:, 1] - d[..., 1] * e[:, 0]
    with np.errstate(divide="ignore", invalid="ignore"):
        t = (w[:, 0] * e[:, 1] - w[:, 1] * e[:, 0]) / denom
        u = (w[:, 0] * d[..., 1] - w[:, 1] * d[..., 0]) / denom
    hit = (np.abs(denom) > 1e-12) & (t > 0.0) & (u >= 0.0) & (u <= 1.0)
    r = np.where(hit, t, np.inf).min(axis=1)
    return np.where(r <= range_max, r, np.inf)


@kernel
def _cast_kernel(
    occ: NDArray[np.bool_], res: float, x: float, y: float, yaw: float, angles: F64,
    range_max: float, out: F64,
) -> None:  # fmt: skip
    rows, cols = occ.shape
    width, height = cols * res, rows * res
    for k in range(angles.shape[0]):
        a = yaw + angles[k]
        dx, dy = math.cos(a), math.sin(a)
        # The part of the ray inside the grid's rectangle: [t0, t1].
        t0, t1 = 0.0, range_max
        if dx != 0.0:
            ta, tb = (0.0 - x) / dx, (width - x) / dx
            t0, t1 = max(t0, min(ta, tb)), min(t1, max(ta, tb))
        elif not 0.0 <= x < width:
            t1 = -1.0
        if dy != 0.0:
            ta, tb = (0.0 - y) / dy, (height - y) / dy
            t0, t1 = max(t0, min(ta, tb)), min(t1, max(ta, tb))
        elif not 0.0 <= y < height:
            t1 = -1.0
        out[k] = np.inf
        if t0 > t1:
            continue
        px, py = x + t0 * dx, y + t0 * dy
        # On the grid's edge the floor can land one cell outside: that is the border cell
        # when the ray comes in, and no cell at all when it leaves.
        i, j = math.floor(px / res), math.floor(py / res)
        if i >= cols:
            if dx >= 0.0:
                continue
            i = cols - 1
        elif i < 0:
            if dx <= 0.0:
                continue
            i = 0
        if j >= rows:
            if dy >= 0.0:
                continue
            j = rows - 1
        elif j < 0:
            if dy <= 0.0:
                continue
            j = 0
        step_i = 1 if dx > 0.0 else -1
        step_j = 1 if dy > 0.0 else -1
        # t at which the ray crosses the next vertical / horizontal cell boundary.
        if dx > 0.0:
            next_x = ((i + 1) * res - x) / dx
        elif dx < 0.0:
            next_x = (i * res - x) / dx
        else:
            next_x = np.inf
        if dy > 0.0:
            next_y = ((j + 1) * res - y) / dy
        elif dy < 0.0:
            next_y = (j * res - y) / dy
        else:
            next_y = np.inf
        delta_x = res / abs(dx) if dx != 0.0 else np.inf
        delta_y = res / abs(dy) if dy != 0.0 else np.inf
        t = t0
        while t <= t1:
            if occ[j, i]:
                out[k] = t
                break
            if next_x < next_y:
                t, next_x, i = next_x, next_x + delta_x, i + step_i
            else:
                t, next_y, j = next_y, next_y + delta_y, j + step_j
            if i < 0 or i >= cols or j < 0 or j >= rows:
                break


@kernel
def _jump_cast_kernel(
    clear: NDArray[np.int32], res: float, x: float, y: float, yaw: float, angles: F64,
    range_max: float, out: F64,
) -> None:  # fmt: skip
    """:func:`_cast_kernel` on ``clear`` (0 in obstacle cells, else the chessboard distance in
    cells to the nearest one): from a cell at distance ``d >= 3`` the ray moves on by
    ``(d - 2) res``, which stays at least a cell away from every obstacle cell (a point of the
    cell is at least ``(d - 1) res`` from any obstacle cell's square)."""
    rows, cols = clear.shape
    width, height = cols * res, rows * res
    for k in range(angles.shape[0]):
        a = yaw + angles[k]
        dx, dy = math.cos(a), math.sin(a)
        t0, t1 = 0.0, range_max
        if dx != 0.0:
            ta, tb = (0.0 - x) / dx, (width - x) / dx
            t0, t1 = max(t0, min(ta, tb)), min(t1, max(ta, tb))
        elif not 0.0 <= x < width:
            t1 = -1.0
        if dy != 0.0:
            ta, tb = (0.0 - y) / dy, (height - y) / dy
            t0, t1 = max(t0, min(ta, tb)), min(t1, max(ta, tb))
        elif not 0.0 <= y < height:
            t1 = -1.0
        out[k] = np.inf
        if t0 > t1:
            continue
        px, py = x + t0 * dx, y + t0 * dy
        i, j = math.floor(px / res), math.floor(py / res)
        if i >= cols:
            if dx >= 0.0:
                continue
            i = cols - 1
        elif i < 0:
            if dx <= 0.0:
                continue
            i = 0
        if j >= rows:
            if dy >= 0.0:
                continue
            j = rows - 1
        elif j < 0:
            if dy <= 0.0:
                continue
            j = 0
        step_i = 1 if dx > 0.0 else -1
        step_j = 1 if dy > 0.0 else -1
        t = t0
        while t <= t1:
            d = clear[j, i]
            if d == 0:
                out[k] = t
                break
            if d >= 3:
                t = t + (d - 2) * res
                if t > t1:
                    break
                i = min(max(math.floor((x + t * dx) / res), 0), cols - 1)
                j = min(max(math.floor((y + t * dy) / res), 0), rows - 1)
                continue
            # The next vertical / horizontal boundary from this cell, as cast_grid's.
            if dx > 0.0:
                next_x = ((i + 1) * res - x) / dx
            elif dx < 0.0:
                next_x = (i * res - x) / dx
            else:
                next_x = np.inf
            if dy > 0.0:
                next_y = ((j + 1) * res - y) / dy
            elif dy < 0.0:
                next_y = (j * res - y) / dy
            else:
                next_y = np.inf
            if next_x < next_y:
                t, i = max(t, next_x), i + step_i
            else:
                t, j = max(t, next_y), j + step_j
            if i < 0 or i >= cols or j < 0 or j >= rows:
                break


def _check_cast(
    resolution: float, pose: ArrayLike, angles: ArrayLike, range_max: float
) -> tuple[F64, F64]:
    if not (math.isfinite(resolution) and resolution > 0.0) or not range_max >= 0.0:
        msg = f"resolution must be positive and range_max >= 0, got {resolution}, {range_max}"
        raise ValueError(msg)
    p = np.asarray(pose, dtype=np.float64)
    if p.shape != (3,) or not np.all(np.isfinite(p)):
        msg = f"pose must be 3 finite numbers [x, y, yaw], got {pose!r}"
        raise ValueError(msg)
    return p, np.ascontiguousarray(angles, dtype=np.float64).reshape(-1)


def _check_grid(occupied: NDArray[np.bool_]) -> NDArray[np.bool_]:
    occ = np.ascontiguousarray(occupied, dtype=np.bool_)
    if occ.ndim != 2 or occ.size == 0:
        msg = f"occupied must be a non-empty (rows, cols) array, got {occ.shape}"
        raise ValueError(msg)
    return occ


class GridCaster:
    """:func:`cast_grid` on one occupancy grid cast many times (a simulated laser)."""

    def __init__(self, occupied: NDArray[np.bool_], resolution: float) -> None:
        from scipy.ndimage import distance_transform_cdt

        occ = _check_grid(occupied)
        _check_cast(resolution, np.zeros(3), np.zeros(0), 0.0)
        self.resolution = float(resolution)
        if occ.any():
            clear = distance_transform_cdt(~occ, metric="chessboard")
        else:
            clear = np.full(occ.shape, max(occ.shape) + 3)
        self.clear = np.ascontiguousarray(clear, dtype=np.int32)

    def cast(self, pose: ArrayLike, angles: ArrayLike, range_max: float) -> F64:
        """:func:`cast_grid`'s ranges from ``pose`` (grid frame) along ``angles``."""
        p, a = _check_cast(self.resolution, pose, angles, range_max)
        out = np.empty(a.shape[0])
        _jump_cast_kernel(self.clear, self.resolution, p[0], p[1], p[2], a, float(range_max), out)
        return out


def cast_grid(
    occupied: NDArray[np.bool_], resolution: float, pose: ArrayLike, angles: ArrayLike,
    range_max: float,
) -> F64:  # fmt: skip
    """Distance from ``pose``'s origin (``[x, y, yaw]`` in the grid frame: cell ``(i, j)``
    covers ``[i res, (i + 1) res) x [j res, (j + 1) res)``) to the first obstacle cell along
    each of ``angles`` (rad, in ``pose``'s frame); ``inf`` where none is within ``range_max``.
    A ray starting inside an obstacle cell has range 0; off the grid there are no obstacles."""
    occ = _check_grid(occupied)
    p, a = _check_cast(resolution, pose, angles, range_max)
    out = np.empty(a.shape[0])
    _cast_kernel(occ, float(resolution), p[0], p[1], p[2], a, float(range_max), out)
    return out
