"""How close a trajectory comes to obstacles: predicted collisions and clearance in metres.

Two views of one trajectory, kept apart because they can disagree:

- the planner's own model: costmap_2d's footprint check (each outline edge rasterised by
  Bresenham between its vertex cells) at every pose; a lethal or unknown cell there is a
  ``predicted_collision``, so a trajectory the planner chose as legal never is one;
- the geometry: the outline sampled every quarter cell; clearance is the smallest distance from
  a sampled point's cell to the nearest lethal cell, cell centre to cell centre, over every
  pose. It is 0 when the true outline touches a lethal cell; where the planner's raster stepped
  over that cell, it is a ``footprint_overlap``.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dwatune._jit import kernel
from dwatune.footprint import Footprint
from dwatune.planners.shared.footprint_cost import footprint_costs
from dwatune.planners.shared.raster import _world_to_cell_kernel
from dwatune.types import Costmap

F64 = NDArray[np.float64]
I64 = NDArray[np.int64]
# footprint_cost's answers for an outline over an unknown (-2) or lethal (-1) cell; -3 (off the
# map) rejects a trajectory too but is no collision
_COLLIDES = (-2.0, -1.0)


def outline_points(footprint: Footprint, spacing: float) -> F64:
    """Points (M, 2) along the closed outline of ``footprint``, at most ``spacing`` apart."""
    return _outline(footprint.vertices.tobytes(), footprint.vertices.shape[0], spacing)


@functools.lru_cache(maxsize=16)
def _outline(vertices: bytes, n: int, spacing: float) -> F64:
    """:func:`outline_points` of a footprint given as bytes, computed once per footprint."""
    v = np.frombuffer(vertices, dtype=np.float64).reshape(n, 2)
    if n < 3:
        out = v.copy()
    else:
        parts = []
        for a, b in zip(v, np.roll(v, -1, axis=0), strict=True):
            k = max(1, math.ceil(float(np.hypot(*(b - a))) / spacing))
            parts.append(a + (np.arange(k) / k)[:, None] * (b - a))
        out = np.concatenate(parts)
    out.setflags(write=False)  # shared by every caller through the cache
    return out


class ObstacleDistance:
    """The distance (m) from every cell of one costmap to its nearest lethal cell.

    An exact Euclidean distance transform (the same values as scipy's
    ``distance_transform_edt``, which the tests compare it with), looked up for every
    trajectory planned on the costmap. :meth:`along` computes only the rows of the transform
    its points fall on (a tick's trajectories cover a band of the costmap), each row once per
    costmap; :attr:`metres` is the whole grid. With no lethal cell every distance is +inf.
    """

    def __init__(self, costmap: Costmap) -> None:
        self.costmap = costmap
        self._metres: F64 | None = None
        self._lethal: tuple[I64, I64] | None = None
        self._rows: F64 = np.empty(costmap.data.shape)
        self._done: NDArray[np.bool_] = np.zeros(costmap.data.shape[0], dtype=np.bool_)

    @property
    def metres(self) -> F64:
        """The distance of every cell (the whole transform, computed on first use)."""
        if self._metres is None:
            self._metres = np.empty(self.costmap.data.shape)
            _distance_kernel(self.costmap.data, self.costmap.resolution, self._metres)
        return self._metres

    def along(self, footprint: Footprint, poses: F64) -> float:
        """Return the clearance of ``footprint`` over ``poses`` (T, 3); +inf with no lethal
        cell, NaN when no outline point is on the map."""
        cm = self.costmap
        pts = outline_points(footprint, cm.resolution / 4.0)
        p = np.ascontiguousarray(poses, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 3:
            msg = f"poses must be (T, 3), got {p.shape}"
            raise ValueError(msg)
        if self._metres is None and self._lethal is None:
            cells = np.flatnonzero(cm.data == 254)
            if cells.shape[0] == 0:
                self._metres = np.full(cm.data.shape, np.inf)
            else:
                self._lethal = _by_column_kernel(cells, cm.data.shape[1])
        if self._metres is not None:
            # Every row made: the band kernel only reads them.
            starts = rows = np.empty(0, dtype=np.int64)
            done, out = np.ones(cm.data.shape[0], dtype=np.bool_), self._metres
        else:
            assert self._lethal is not None
            (starts, rows), done, out = self._lethal, self._done, self._rows
        return float(
            _band_clearance_kernel(
                starts, rows, cm.resolution, cm.origin_x, cm.origin_y, pts, p, done, out
            )
        )


@kernel
def _column_kernel(data: NDArray[np.uint8], column: I64) -> bool:
    """``column`` = each cell's distance (cells) to the nearest lethal cell of its column,
    ``size_x + size_y + 1`` where the column has none; whether any cell is lethal."""
    size_y, size_x = data.shape
    far = size_x + size_y + 1  # farther than any cell: "no lethal cell in this column"
    seen = np.full(size_x, -far, dtype=np.int64)
    lethal = False
    for y in range(size_y):
        for x in range(size_x):
            if data[y, x] == 254:
                seen[x] = y
                lethal = True
            column[y, x] = y - seen[x] if seen[x] > -far else far
    seen[:] = -1
    for y in range(size_y - 1, -1, -1):
        for x in range(size_x):
            if data[y, x] == 254:
                seen[x] = y
            if seen[x] >= 0 and seen[x] - y < column[y, x]:
                column[y, x] = seen[x] - y
    return lethal


@kernel
def _envelope_kernel(g: I64, far: int, y: int, res: float, out: F64) -> None:
    """``out[y]`` = ``res`` x the distance (cells) from each cell of row ``y`` to the nearest
    lethal cell, from ``g`` (each cell's distance to the nearest lethal cell of its column,
    ``far`` for none): the lower envelope of the parabolas ``(x - q)^2 + g(q)^2``. The squared
    distances are integers, so the square root is the one scipy's transform takes."""
    size_x = g.shape[0]
    where = np.empty(size_x, dtype=np.int64)
    start = np.empty(size_x + 1, dtype=np.float64)
    height = np.empty(size_x, dtype=np.float64)
    k = -1
    s = -np.inf
    for q in range(size_x):
        gq = g[q]
        if gq >= far:
            continue
        fq = float(gq * gq + q * q)
        while k >= 0:
            p = where[k]
            s = (fq - height[k]) / (2.0 * (q - p))
            if s > start[k]:
                break
            k -= 1
        k += 1
        where[k] = q
        height[k] = fq
        start[k] = -np.inf if k == 0 else s
        start[k + 1] = np.inf
    j = 0
    for x in range(size_x):
        while start[j + 1] < x:
            j += 1
        p = where[j]
        d = x - p
        out[y, x] = res * math.sqrt(height[j] - p * p + d * d)


@kernel
def _distance_kernel(data: NDArray[np.uint8], res: float, out: F64) -> None:
    """``out`` = ``res`` x the Euclidean distance (cells) from each cell to the nearest lethal
    one, +inf if there is none: Felzenszwalb and Huttenlocher's two passes, exact (the column
    pass, then the lower envelope of every row)."""
    size_y, size_x = data.shape
    column = np.empty(data.shape, dtype=np.int64)
    if not _column_kernel(data, column):
        out[:] = np.inf
        return
    for y in range(size_y):
        _envelope_kernel(column[y], size_x + size_y + 1, y, res, out)


@kernel
def _by_column_kernel(cells: I64, size_x: int) -> tuple[I64, I64]:
    """The lethal cells (flat indices, in increasing order) grouped by column: column ``x``'s
    rows, increasing, are ``rows[starts[x]:starts[x + 1]]``."""
    starts = np.zeros(size_x + 1, dtype=np.int64)
    for c in cells:
        starts[c % size_x + 1] += 1
    for x in range(size_x):
        starts[x + 1] += starts[x]
    fill = starts[:-1].copy()
    rows = np.empty(cells.shape[0], dtype=np.int64)
    for c in cells:
        x = c % size_x
        rows[fill[x]] = c // size_x
        fill[x] += 1
    return starts, rows


@kernel
def _row_kernel(starts: I64, rows: I64, size_y: int, y: int, res: float, g: I64, out: F64) -> None:
    """``out[y]``, the transform's row ``y``, from the lethal rows of each column (``g`` is
    scratch of ``size_x``)."""
    size_x = starts.shape[0] - 1
    far = size_x + size_y + 1
    for x in range(size_x):
        best = far
        for i in range(starts[x], starts[x + 1]):
            d = rows[i] - y
            if d >= 0:
                best = min(best, d)
                break  # the rows are increasing: the later ones are farther
            best = -d
        g[x] = best
    _envelope_kernel(g, far, y, res, out)


@kernel
def _band_clearance_kernel(
    starts: I64, rows: I64, res: float, ox: float, oy: float, pts: F64, poses: F64,
    done: NDArray[np.bool_], out: F64,
) -> float:  # fmt: skip
    """The smallest distance under any outline point ``pts`` at any pose (NaN if none is on
    the map), from the rows of the transform the points fall on, each made by
    :func:`_row_kernel` into ``out`` when first met (``done`` marks the rows made)."""
    size_y, size_x = out.shape
    g = np.empty(size_x, dtype=np.int64)
    best = np.inf
    seen = False
    for k in range(poses.shape[0]):
        c = np.cos(poses[k, 2])
        s = np.sin(poses[k, 2])
        for i in range(pts.shape[0]):
            x = poses[k, 0] + c * pts[i, 0] - s * pts[i, 1]
            y = poses[k, 1] + s * pts[i, 0] + c * pts[i, 1]
            mx, my = _world_to_cell_kernel(x, y, ox, oy, res, size_x, size_y)
            if mx < 0:
                continue
            seen = True
            if not done[my]:
                _row_kernel(starts, rows, size_y, my, res, g, out)
                done[my] = True
            value = out[my, mx]
            if value < best:
                best = value
    return best if seen else np.nan


def constant_velocity_rollout(pose: F64, command: F64, horizon_s: float, step_s: float) -> F64:
    """Poses (T, 3) of the robot holding ``command`` for ``horizon_s`` from ``pose`` (Euler)."""
    n = max(1, math.ceil(horizon_s / step_s))
    out = np.empty((n + 1, 3))
    x, y, th = (float(v) for v in pose)
    vx, vy, w = (float(v) for v in command)
    for k in range(n + 1):
        out[k] = (x, y, th)
        x += (vx * math.cos(th) - vy * math.sin(th)) * step_s
        y += (vx * math.sin(th) + vy * math.cos(th)) * step_s
        th += w * step_s
    return out


def judge_rollout(
    distance: ObstacleDistance, footprint: Footprint, poses: F64 | None, judged: bool = False
) -> dict[str, Any]:
    """The row fields of a trajectory ``poses`` (T, 3), or of none: ``clearance_m`` (NaN with
    no trajectory, no outline point on the map, or no lethal cell to be clear of),
    ``predicted_collision`` (the planner's footprint check meets a lethal or unknown cell at
    some pose; never where the planner itself ``judged`` the trajectory legal, a chosen sample,
    since its own arithmetic decides: recomputed here, a pose on a cell boundary can fall the
    other way, as dwa's float32 samples do) and
    ``footprint_overlap`` (the geometric outline touches a lethal cell where that check did
    not)."""
    if poses is None or poses.shape[0] == 0:
        return {"clearance_m": math.nan, "predicted_collision": False, "footprint_overlap": False}
    p = np.ascontiguousarray(poses, dtype=np.float64)
    clearance = distance.along(footprint, p)
    predicted = False
    if not judged:
        costs = footprint_costs(distance.costmap, footprint.vertices, p)
        predicted = bool(np.isin(costs, _COLLIDES).any())
    return {
        "clearance_m": clearance if math.isfinite(clearance) else math.nan,
        "predicted_collision": predicted,
        "footprint_overlap": bool(clearance == 0.0) and not predicted,
    }
