"""costmap_2d's ObstacleLayer on a rolling window: laser scans marked and cleared, persisting.

Per scan (one observation of each scanner, the latest, as with ``observation_persistence: 0``):

- The cloud is the returns with ``range_min <= r < range_max`` (laser_geometry's rule: NaN, inf,
  and a return at exactly ``range_max`` are dropped); with ``inf_is_valid`` a ``+inf`` first
  becomes ``range_max - 1e-4`` (in float32), so it clears and, nearer than ``obstacle_range``,
  marks. Points are placed in odom from the scan's sensor pose (``Scan.points`` is not used: it
  keeps returns at ``range_max``). The original's cloud is float32 (laser_geometry, tf2); these
  points are float64, which can only matter for a point within about 1e-6 m of a cell edge.
- Clearing (``raytraceFreespace``, when ``clearing``): nothing if the sensor is off the map;
  each point is pulled back onto the map along its ray (the original's four successive clips:
  low edges to the edge, high edges to 1 mm inside it), skipped if still off the map, and the
  cells from the sensor cell to its cell are set free with Bresenham, both ends included, the
  dominant axis cut to ``ceil(raytrace_range / res)`` cells.
- Marking (``updateBounds``, when ``marking``), after every scan has cleared: each point whose
  squared distance from the sensor is below ``obstacle_range ** 2`` and that lies on the map
  makes its cell 254. So a hit's own cell, cleared by its ray, ends up marked.

Before the scans the window is recentred (``updateOrigin`` toward the robot position less half
the window's size in meters); cells that come in are free, or unknown with
``track_unknown_space``. Cells keep their value between updates until a ray clears them or they
leave the window. ``update_costs`` clears the filled footprint in the layer itself (footprint
clearing is on, as by default) and then copies the layer into the master grid where the master
is unknown or lower, skipping the layer's unknown cells (``updateWithMax``).

The update bounds grow as the original's do: the sensor position and each traced ray end (cut
to ``raytrace_range``), each marked point, and the footprint's vertices.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence

import numpy as np

from dwatune._jit import kernel
from dwatune.costmap.grid import I64, U8, _line_kernel, fill_polygon, shift_window, size_in_meters
from dwatune.costmap.params import CostmapParams
from dwatune.footprint import Footprint
from dwatune.types import F64, Scan


@functools.lru_cache(maxsize=64)
def _beams(angle_min: float, angle_increment: float, n: int) -> tuple[F64, F64]:
    """Beam cosines and sines with libm (as laser_geometry), once per scan geometry."""
    angles = [angle_min + float(i) * angle_increment for i in range(n)]
    cos = np.array([math.cos(a) for a in angles])
    sin = np.array([math.sin(a) for a in angles])
    cos.flags.writeable = False
    sin.flags.writeable = False
    return cos, sin


def scan_cloud(scan: Scan, inf_is_valid: bool = False) -> F64:
    """The scan's returns that costmap_2d keeps, in odom, (M, 2)."""
    ranges = scan.ranges.astype(np.float32, copy=True)
    if inf_is_valid:
        ranges[np.isposinf(ranges)] = np.float32(scan.range_max) - np.float32(1e-4)
    keep = (ranges < np.float32(scan.range_max)) & (ranges >= np.float32(scan.range_min))
    r = ranges[keep].astype(np.float64)
    cos, sin = _beams(scan.angle_min, scan.angle_increment, ranges.shape[0])
    lx, ly = r * cos[keep], r * sin[keep]
    x, y, yaw = (float(v) for v in scan.origin)
    c, s = math.cos(yaw), math.sin(yaw)
    return np.column_stack([x + c * lx - s * ly, y + s * lx + c * ly]).reshape(-1, 2)


def place_footprint(footprint: Footprint, x: float, y: float, yaw: float) -> F64:
    """``transformFootprint``: each vertex rotated by ``yaw`` then moved to ``(x, y)``."""
    v = footprint.vertices
    c, s = math.cos(yaw), math.sin(yaw)
    return np.column_stack([x + (v[:, 0] * c - v[:, 1] * s), y + (v[:, 0] * s + v[:, 1] * c)])


@kernel
def _touch_kernel(bounds: F64, x: float, y: float) -> None:
    bounds[0] = min(x, bounds[0])
    bounds[1] = min(y, bounds[1])
    bounds[2] = max(x, bounds[2])
    bounds[3] = max(y, bounds[3])


@kernel
def _clear_kernel(
    grid: U8,
    size_x: int,
    size_y: int,
    origin_x: float,
    origin_y: float,
    res: float,
    ox: float,
    oy: float,
    px: F64,
    py: F64,
    raytrace_range: float,
    bounds: F64,
    line: I64,
) -> None:
    """Clear the rays from the sensor ``(ox, oy)`` to the points of one scan (flat ``grid``)."""
    if not (ox >= origin_x and oy >= origin_y):
        return
    x0 = int((ox - origin_x) / res)
    y0 = int((oy - origin_y) / res)
    if x0 >= size_x or y0 >= size_y:
        return
    end_x = origin_x + size_x * res
    end_y = origin_y + size_y * res
    _touch_kernel(bounds, ox, oy)
    cells = int(max(0.0, math.ceil(raytrace_range / res)))
    for k in range(px.shape[0]):
        wx = px[k]
        wy = py[k]
        a = wx - ox
        b = wy - oy
        # The sensor is on the map, so a point beyond an edge is never level with the sensor
        # along that axis, except by rounding at the very edge; the C++ divides by zero there.
        if wx < origin_x:
            if a == 0.0:
                continue
            t = (origin_x - ox) / a
            wx = origin_x
            wy = oy + b * t
        if wy < origin_y:
            if b == 0.0:
                continue
            t = (origin_y - oy) / b
            wx = ox + a * t
            wy = origin_y
        if wx > end_x:
            if a == 0.0:
                continue
            t = (end_x - ox) / a
            wx = end_x - 0.001
            wy = oy + b * t
        if wy > end_y:
            if b == 0.0:
                continue
            t = (end_y - oy) / b
            wx = ox + a * t
            wy = end_y - 0.001
        if not (wx >= origin_x and wy >= origin_y):
            continue
        x1 = int((wx - origin_x) / res)
        y1 = int((wy - origin_y) / res)
        if x1 >= size_x or y1 >= size_y:
            continue
        n = _line_kernel(line, 0, size_x, x0, y0, x1, y1, cells)
        for c in range(n):
            grid[line[c]] = 0
        dx = wx - ox
        dy = wy - oy
        full = math.hypot(dx, dy)
        scale = 1.0 if full == 0.0 else min(1.0, raytrace_range / full)
        _touch_kernel(bounds, ox + dx * scale, oy + dy * scale)


@kernel
def _mark_kernel(
    grid: U8,
    size_x: int,
    size_y: int,
    origin_x: float,
    origin_y: float,
    res: float,
    ox: float,
    oy: float,
    px: F64,
    py: F64,
    sq_obstacle_range: float,
    bounds: F64,
) -> None:
    """Mark (254) the points of one scan nearer the sensor than the obstacle range."""
    for k in range(px.shape[0]):
        wx = px[k]
        wy = py[k]
        if (wx - ox) * (wx - ox) + (wy - oy) * (wy - oy) >= sq_obstacle_range:
            continue
        if not (wx >= origin_x and wy >= origin_y):
            continue
        mx = int((wx - origin_x) / res)
        my = int((wy - origin_y) / res)
        if mx >= size_x or my >= size_y:
            continue
        grid[my * size_x + mx] = 254
        _touch_kernel(bounds, wx, wy)


class ObstacleLayer:
    """The obstacle layer's own grid (uint8 (size_y, size_x), ``grid[my, mx]``) and origin."""

    def __init__(
        self,
        params: CostmapParams,
        footprint: Footprint,
        size_x: int,
        size_y: int,
        origin: tuple[float, float] = (0.0, 0.0),
    ) -> None:
        self.params = params
        self.footprint = footprint
        self.default = 255 if params.track_unknown_space else 0
        self.grid: U8 = np.full((size_y, size_x), self.default, dtype=np.uint8)
        self.origin = origin
        self._line: I64 = np.empty(max(size_x, size_y) + 1, dtype=np.int64)
        self._polygon: F64 | None = None
        self._clouds: list[tuple[Scan, tuple[F64, F64]]] = []

    def recentre(self, x: float, y: float) -> None:
        """``updateOrigin`` for the rolling window centred on ``(x, y)``."""
        size_y, size_x = self.grid.shape
        res = self.params.resolution
        target = (x - size_in_meters(size_x, res) / 2, y - size_in_meters(size_y, res) / 2)
        self.origin = shift_window(self.grid, self.origin, res, target, self.default)

    def update_bounds(self, pose: F64, scans: Sequence[Scan], bounds: F64) -> None:
        """Recentre, clear and mark from ``scans``; grow ``bounds`` ``[x0, y0, x1, y1]`` (m)."""
        p = self.params
        x, y, yaw = float(pose[0]), float(pose[1]), float(pose[2])
        self.recentre(x, y)
        size_y, size_x = self.grid.shape
        flat = self.grid.reshape(-1)
        ox, oy = self.origin
        clouds = [(s, self._cloud(s)) for s in scans if p.clearing or p.marking]
        if p.clearing:
            for scan, (cx, cy) in clouds:
                _clear_kernel(
                    flat, size_x, size_y, ox, oy, p.resolution, float(scan.origin[0]),
                    float(scan.origin[1]), cx, cy, p.raytrace_range, bounds, self._line,
                )  # fmt: skip
        if p.marking:
            for scan, (cx, cy) in clouds:
                _mark_kernel(
                    flat, size_x, size_y, ox, oy, p.resolution, float(scan.origin[0]),
                    float(scan.origin[1]), cx, cy, p.obstacle_range * p.obstacle_range, bounds,
                )  # fmt: skip
        self._polygon = place_footprint(self.footprint, x, y, yaw)
        for vx, vy in self._polygon:
            bounds[0], bounds[1] = min(vx, bounds[0]), min(vy, bounds[1])
            bounds[2], bounds[3] = max(vx, bounds[2]), max(vy, bounds[3])

    def _cloud(self, scan: Scan) -> tuple[F64, F64]:
        """:func:`scan_cloud`'s x and y columns, reused while the same scan object comes again
        (an update cycle faster than the laser marks the latest scan more than once)."""
        for kept, xy in self._clouds:
            if kept is scan:
                return xy
        cloud = scan_cloud(scan, self.params.inf_is_valid)
        xy = (np.ascontiguousarray(cloud[:, 0]), np.ascontiguousarray(cloud[:, 1]))
        self._clouds = [*self._clouds[-3:], (scan, xy)]
        return xy

    def update_costs(self, master: U8, x0: int, y0: int, xn: int, yn: int) -> None:
        """Clear the footprint in the layer, then max it into ``master`` over the box."""
        if self._polygon is not None:
            fill_polygon(self.grid, self.origin, self.params.resolution, self._polygon, 0)
        _max_into_kernel(self.grid, master, x0, y0, xn, yn)


@kernel
def _max_into_kernel(layer: U8, master: U8, x0: int, y0: int, xn: int, yn: int) -> None:
    """``updateWithMax`` over the box ``[x0, xn) x [y0, yn)``: a layer cell that is not unknown
    replaces a master cell that is unknown or lower."""
    for y in range(y0, yn):
        for x in range(x0, xn):
            value = layer[y, x]
            old = master[y, x]
            if value != 255 and (old == 255 or old < value):
                master[y, x] = value
