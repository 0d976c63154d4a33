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

    Computed once per costmap (an exact Euclidean distance transform: the same values as scipy's
    ``distance_transform_edt``, which the tests compare it with) and looked up for every
    trajectory planned on it. With no lethal cell every distance is +inf.
    """

    def __init__(self, costmap: Costmap) -> None:
        self.costmap = costmap
        self.metres: F64 = np.empty(costmap.data.shape)
        _distance_kernel(costmap.data, costmap.resolution, self.metres)

    def along(self, footprint: Footprint, poses: F64) -> float:
        """Return the clearance of ``footprint`` over ``poses`` (T, 3); +inf with no lethal
        cell, NaN when no outline point is on the map."""
        cm = self.costmap
        pts = outline_points(footprint, cm.resolution / 4.0)
        p = np.ascontiguousarray(poses, dtype=np.float64)
        if p.ndim != 2 or p.shape[1] != 3:
            msg = f"poses must be (T, 3), got {p.shape}"
            raise ValueError(msg)
        return float(
            _clearance_kernel(self.metres, cm.resolution, cm.origin_x, cm.origin_y, pts, p)
        )


@kernel
def _distance_kernel(data: NDArray[np.uint8], res: float, out: F64) -> None:
    """``out`` = ``res`` x the Euclidean distance (cells) from each cell to the nearest lethal
    one, +inf if there is none: Felzenszwalb and Huttenlocher's two passes, exact, whose squared
    distances are integers, so the square root is the one scipy's transform takes."""
    size_y, size_x = data.shape
    far = size_x + size_y + 1  # farther than any cell: "no lethal cell in this column"
    # per column, the distance to the nearest lethal cell above or below (row by row, in order)
    column = np.empty((size_y, size_x), dtype=np.int64)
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
    if not lethal:
        out[:] = np.inf
        return
    # per row, the lower envelope of the parabolas (x - q)^2 + g(q)^2 over columns q with g < far
    where = np.empty(size_x, dtype=np.int64)
    start = np.empty(size_x + 1, dtype=np.float64)
    height = np.empty(size_x, dtype=np.float64)
    for y in range(size_y):
        k = -1
        s = -np.inf
        for q in range(size_x):
            g = column[y, q]
            if g >= far:
                continue
            fq = float(g * g + q * q)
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
def _clearance_kernel(metres: F64, res: float, ox: float, oy: float, pts: F64, poses: F64) -> float:
    """The smallest ``metres`` cell under any outline point at any pose; NaN if none is on
    (a NaN point is off the map)."""
    size_y, size_x = metres.shape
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
            value = metres[my, mx]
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
