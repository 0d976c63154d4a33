"""Slow, obviously-correct costmap_2d: inflation, ray tracing, footprint fill, a whole update.

Plain loops over (x, y) cells, written from the description in planners.md section 8 and the
docstrings of dwatune.costmap. Distances use numpy's scalar ``hypot`` (libm's, as the C++ and
numba call) because Python's ``math.hypot`` rounds differently for some integer pairs.
"""

from __future__ import annotations

import math

import numpy as np

from dwatune.costmap.params import CostmapParams
from dwatune.footprint import Footprint
from dwatune.types import Costmap, Scan

UINT_MAX = 4_294_967_295
FLT_MAX = float(np.finfo(np.float32).max)


def hypot(a: float, b: float) -> float:
    return float(np.hypot(float(a), float(b)))


def cell_distance(d: float, res: float) -> int:
    return int(max(0.0, math.ceil(d / res)))


def cost(distance_m: float, inscribed: float, k: float) -> int:
    if distance_m == 0.0:
        return 254
    if distance_m <= inscribed:
        return 253
    return int(252 * math.exp(-1.0 * k * (distance_m - inscribed)))


def inflate(grid, res, inscribed, radius, k, box=None):
    """A new grid: ``grid`` inflated from the 254 cells of ``box`` (x0, y0, xn, yn) grown by R.

    Buckets are a dict keyed by distance, visited like a std::map: always the smallest key
    above the one just finished, so a bucket created below it is never visited.
    """
    g = np.array(grid, dtype=np.uint8)
    size_y, size_x = g.shape
    r = cell_distance(radius, res)
    if r == 0:
        return g
    x0, y0, xn, yn = box if box is not None else (0, 0, size_x, size_y)
    buckets: dict[float, list[tuple[int, int, int, int]]] = {0.0: []}
    for j in range(max(0, y0 - r), min(size_y, yn + r)):
        for i in range(max(0, x0 - r), min(size_x, xn + r)):
            if g[j, i] == 254:
                buckets[0.0].append((i, j, i, j))
    seen = set()
    current = None
    while True:
        later = [d for d in buckets if current is None or d > current]
        if not later:
            break
        current = min(later)
        entries = buckets[current]
        e = 0
        while e < len(entries):
            mx, my, sx, sy = entries[e]
            e += 1
            if (mx, my) in seen:
                continue
            seen.add((mx, my))
            new = cost(hypot(abs(mx - sx), abs(my - sy)) * res, inscribed, k)
            old = int(g[my, mx])
            if old == 255:
                if new >= 253:
                    g[my, mx] = new
            else:
                g[my, mx] = max(old, new)
            for nx, ny in ((mx - 1, my), (mx, my - 1), (mx + 1, my), (mx, my + 1)):
                if 0 <= nx < size_x and 0 <= ny < size_y and (nx, ny) not in seen:
                    d = hypot(abs(nx - sx), abs(ny - sy))
                    if d <= r:
                        buckets.setdefault(d, []).append((nx, ny, sx, sy))
    return g


def line_cells(x0, y0, x1, y1, max_length=UINT_MAX):
    """Bresenham from (x0, y0) toward (x1, y1): the cells (x, y), both ends included."""
    dx, dy = x1 - x0, y1 - y0
    step_x = 1 if dx > 0 else -1
    step_y = 1 if dy > 0 else -1
    dist = hypot(dx, dy)
    scale = 1.0 if dist == 0.0 else min(1.0, max_length / dist)
    x, y = x0, y0
    cells = []
    if abs(dx) >= abs(dy):
        err = abs(dx) // 2
        for _ in range(min(int(scale * abs(dx)), abs(dx))):
            cells.append((x, y))
            x += step_x
            err += abs(dy)
            if err >= abs(dx):
                y += step_y
                err -= abs(dx)
    else:
        err = abs(dy) // 2
        for _ in range(min(int(scale * abs(dy)), abs(dy))):
            cells.append((x, y))
            y += step_y
            err += abs(dx)
            if err >= abs(dy):
                x += step_x
                err -= abs(dy)
    cells.append((x, y))
    return cells


def world_to_map(wx, wy, ox, oy, res, size_x, size_y):
    if wx < ox or wy < oy:
        return None
    mx, my = int((wx - ox) / res), int((wy - oy) / res)
    return (mx, my) if mx < size_x and my < size_y else None


def fill_polygon(grid, ox, oy, res, polygon, value):
    """setConvexPolygonCost, with the original's gnome sort and its growing cell list."""
    size_y, size_x = grid.shape
    verts = []
    for wx, wy in polygon:
        cell = world_to_map(wx, wy, ox, oy, res, size_x, size_y)
        if cell is None:
            return False
        verts.append(cell)
    if len(verts) < 3:
        return True
    cells = []
    for i in range(len(verts)):
        a, b = verts[i], verts[(i + 1) % len(verts)]
        cells += line_cells(a[0], a[1], b[0], b[1])
    i = 0
    while i < len(cells) - 1:
        if cells[i][0] > cells[i + 1][0]:
            cells[i], cells[i + 1] = cells[i + 1], cells[i]
            if i > 0:
                i -= 1
        else:
            i += 1
    first_x, last_x = cells[0][0], cells[-1][0]
    i = 0
    for x in range(first_x, last_x + 1):
        if i >= len(cells) - 1:
            break
        lo, hi = sorted((cells[i][1], cells[i + 1][1]))
        i += 2
        while i < len(cells) and cells[i][0] == x:
            lo, hi = min(lo, cells[i][1]), max(hi, cells[i][1])
            i += 1
        for y in range(lo, hi + 1):
            cells.append((x, y))
    for x, y in cells:
        grid[y, x] = value
    return True


def cloud(scan: Scan, inf_is_valid: bool):
    """The kept returns of ``scan`` in odom, one (x, y) per beam kept."""
    f32 = np.float32
    x, y, yaw = (float(v) for v in scan.origin)
    points = []
    for i, r in enumerate(scan.ranges):
        r = f32(r)
        if inf_is_valid and math.isinf(r) and r > 0:
            r = f32(scan.range_max) - f32(1e-4)
        if not (r < f32(scan.range_max) and r >= f32(scan.range_min)):
            continue
        a = scan.angle_min + float(i) * scan.angle_increment
        lx, ly = float(r) * math.cos(a), float(r) * math.sin(a)
        c, s = math.cos(yaw), math.sin(yaw)
        points.append((x + c * lx - s * ly, y + s * lx + c * ly))
    return points


def touch(bounds, x, y):
    bounds[0], bounds[1] = min(x, bounds[0]), min(y, bounds[1])
    bounds[2], bounds[3] = max(x, bounds[2]), max(y, bounds[3])


def clear(grid, ox, oy, res, sensor, points, raytrace_range, bounds):
    size_y, size_x = grid.shape
    sx, sy = sensor
    start = world_to_map(sx, sy, ox, oy, res, size_x, size_y)
    if start is None:
        return
    end_x, end_y = ox + size_x * res, oy + size_y * res
    touch(bounds, sx, sy)
    for px, py in points:
        wx, wy = px, py
        a, b = px - sx, py - sy
        if wx < ox:
            t = (ox - sx) / a
            wx, wy = ox, sy + b * t
        if wy < oy:
            t = (oy - sy) / b
            wx, wy = sx + a * t, oy
        if wx > end_x:
            t = (end_x - sx) / a
            wx, wy = end_x - 0.001, sy + b * t
        if wy > end_y:
            t = (end_y - sy) / b
            wx, wy = sx + a * t, end_y - 0.001
        end = world_to_map(wx, wy, ox, oy, res, size_x, size_y)
        if end is None:
            continue
        for x, y in line_cells(*start, *end, cell_distance(raytrace_range, res)):
            grid[y, x] = 0
        full = hypot(wx - sx, wy - sy)
        scale = 1.0 if full == 0.0 else min(1.0, raytrace_range / full)
        touch(bounds, sx + (wx - sx) * scale, sy + (wy - sy) * scale)


def mark(grid, ox, oy, res, sensor, points, obstacle_range, bounds):
    size_y, size_x = grid.shape
    sx, sy = sensor
    for px, py in points:
        if (px - sx) * (px - sx) + (py - sy) * (py - sy) >= obstacle_range * obstacle_range:
            continue
        cell = world_to_map(px, py, ox, oy, res, size_x, size_y)
        if cell is not None:
            grid[cell[1], cell[0]] = 254
            touch(bounds, px, py)


def shift(grid, origin, res, target, default):
    """updateOrigin, cell by cell."""
    cx = int((target[0] - origin[0]) / res)
    cy = int((target[1] - origin[1]) / res)
    old = grid.copy()
    size_y, size_x = grid.shape
    for y in range(size_y):
        for x in range(size_x):
            u, v = x + cx, y + cy
            inside = 0 <= u < size_x and 0 <= v < size_y
            grid[y, x] = old[v, u] if inside else default
    return origin[0] + cx * res, origin[1] + cy * res


class LocalCostmap:
    """The whole update cycle (no throttling), cell by cell."""

    def __init__(self, params: CostmapParams, footprint: Footprint) -> None:
        self.p = params
        self.footprint = footprint
        self.size_x = int(params.width / params.resolution)
        self.size_y = int(params.height / params.resolution)
        self.default = 255 if params.track_unknown_space else 0
        shape = (self.size_y, self.size_x)
        self.master = np.full(shape, self.default, dtype=np.uint8)
        self.layer = np.full(shape, self.default, dtype=np.uint8)
        self.origin = (0.0, 0.0)
        self.last = None

    def update(self, pose, scans) -> Costmap:
        p, res = self.p, self.p.resolution
        x, y, yaw = (float(v) for v in pose)
        half = ((self.size_x - 0.5) * res / 2, (self.size_y - 0.5) * res / 2)
        target = (x - half[0], y - half[1])
        shift(self.master, self.origin, res, target, self.default)
        self.origin = shift(self.layer, self.origin, res, target, self.default)
        ox, oy = self.origin
        bounds = [1e30, 1e30, -1e30, -1e30]
        clouds = [(s, cloud(s, p.inf_is_valid)) for s in scans]
        for s, pts in clouds if p.clearing else ():
            clear(
                self.layer, ox, oy, res, (s.origin[0], s.origin[1]), pts, p.raytrace_range, bounds
            )
        for s, pts in clouds if p.marking else ():
            mark(self.layer, ox, oy, res, (s.origin[0], s.origin[1]), pts, p.obstacle_range, bounds)
        c, s_ = math.cos(yaw), math.sin(yaw)
        polygon = [
            (x + (vx * c - vy * s_), y + (vx * s_ + vy * c)) for vx, vy in self.footprint.vertices
        ]
        for vx, vy in polygon:
            touch(bounds, vx, vy)
        if self.last is None:
            self.last = list(bounds)
            bounds = [-FLT_MAX, -FLT_MAX, FLT_MAX, FLT_MAX]
        else:
            r = p.inflation_radius
            last, self.last = self.last, list(bounds)
            bounds = [min(last[0], bounds[0]) - r, min(last[1], bounds[1]) - r,
                      max(last[2], bounds[2]) + r, max(last[3], bounds[3]) + r]  # fmt: skip

        def clamp(wx, wy):
            mx = (
                0
                if wx < ox
                else self.size_x - 1
                if wx >= res * self.size_x + ox
                else int((wx - ox) / res)
            )
            my = (
                0
                if wy < oy
                else self.size_y - 1
                if wy >= res * self.size_y + oy
                else int((wy - oy) / res)
            )
            return mx, my

        x0, y0 = clamp(bounds[0], bounds[1])
        xn, yn = clamp(bounds[2], bounds[3])
        x0, y0, xn, yn = max(0, x0), max(0, y0), min(self.size_x, xn + 1), min(self.size_y, yn + 1)
        if xn >= x0 and yn >= y0:
            fill_polygon(self.layer, ox, oy, res, polygon, 0)
            for j in range(y0, yn):
                for i in range(x0, xn):
                    self.master[j, i] = self.default
                    v, m = int(self.layer[j, i]), int(self.master[j, i])
                    if v != 255 and (m == 255 or m < v):
                        self.master[j, i] = v
            inscribed = self.footprint.inscribed_radius
            self.master = inflate(
                self.master, res, inscribed, p.inflation_radius, p.cost_scaling_factor,
                (x0, y0, xn, yn),
            )  # fmt: skip
        return Costmap(self.master.copy(), res, ox, oy)


def update_with_max(layer, master, x0, y0, xn, yn):
    """``updateWithMax`` cell by cell: a layer cell that is not unknown (255) replaces a master
    cell that is unknown or lower, inside ``[x0, xn) x [y0, yn)``."""
    for y in range(y0, yn):
        for x in range(x0, xn):
            value, old = int(layer[y, x]), int(master[y, x])
            if value != 255 and (old == 255 or old < value):
                master[y, x] = value
