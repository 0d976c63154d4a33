"""MapGridCostFunction: a path or goal distance grid read along the trajectory (planners.md 3).

Each stored pose, optionally shifted ``xshift`` along its heading and ``yshift`` across it, must
map to a cell (else -4, whatever ``stop_on_failure``); with ``stop_on_failure`` a cell holding
the obstacle value N rejects with -3 and the unreachable value N + 1 with -2. Values aggregate
as the last one, the sum, or the product (which starts at 1 and only multiplies while positive).
Grid values are cells; a trajectory without poses costs 0 (1 for the product).
"""

from __future__ import annotations

import math
from enum import IntEnum

import numpy as np
from numpy.typing import NDArray

from dwatune._jit import kernel
from dwatune.planners.dwa.generator import I64, Rollouts
from dwatune.planners.shared.bfs import MARKED, STOP, WANTED, LazyGrids, _advance_kernel
from dwatune.planners.shared.raster import _world_to_cell_kernel
from dwatune.types import F64, Costmap

OFF_MAP = -4.0
OBSTACLE = -3.0
UNREACHABLE = -2.0


class Aggregation(IntEnum):
    """How a map-grid critic combines the values along a trajectory."""

    LAST = 0
    SUM = 1
    PRODUCT = 2


@kernel
def _map_grid_kernel(
    grid: F64,
    resolution: float,
    origin_x: float,
    origin_y: float,
    poses: F64,
    trig: F64,
    offsets: I64,
    alive: NDArray[np.bool_],
    xshift: float,
    yshift: float,
    stop_on_failure: bool,
    aggregation: int,
    out: F64,
) -> None:
    size_y, size_x = grid.shape
    obstacle = float(size_x * size_y)
    unreachable = obstacle + 1.0
    half_pi = 0.5 * math.pi
    for i in range(alive.shape[0]):
        if not alive[i]:
            continue
        cost = 1.0 if aggregation == 2 else 0.0
        for p in range(offsets[i], offsets[i + 1]):
            px, py, th = poses[p, 0], poses[p, 1], poses[p, 2]
            if xshift != 0.0:
                px = px + xshift * trig[p, 0]
                py = py + xshift * trig[p, 1]
            if yshift != 0.0:
                px = px + yshift * math.cos(th + half_pi)
                py = py + yshift * math.sin(th + half_pi)
            mx, my = _world_to_cell_kernel(px, py, origin_x, origin_y, resolution, size_x, size_y)
            if mx < 0:
                cost = -4.0
                break
            value = grid[my, mx]
            if stop_on_failure and value == obstacle:
                cost = -3.0
                break
            if stop_on_failure and value == unreachable:
                cost = -2.0
                break
            if aggregation == 0:
                cost = value
            elif aggregation == 1:
                cost += value
            elif cost > 0.0:
                cost *= value
        out[i] = cost


def map_grid_costs(
    costmap: Costmap,
    grid: F64,
    rollouts: Rollouts,
    alive: NDArray[np.bool_],
    xshift: float = 0.0,
    yshift: float = 0.0,
    stop_on_failure: bool = True,
    aggregation: Aggregation = Aggregation.LAST,
) -> F64:
    """Return each alive trajectory's grid cost (or -4 / -3 / -2); NaN where not alive.

    ``grid`` (size_y, size_x) is read with ``costmap``'s geometry; its obstacle and unreachable
    values are ``N`` and ``N + 1`` for ``N`` = its number of cells.
    """
    if grid.shape != costmap.data.shape:
        msg = f"grid shape {grid.shape} differs from the costmap's {costmap.data.shape}"
        raise ValueError(msg)
    out = np.full(alive.shape[0], np.nan)
    _map_grid_kernel(
        np.ascontiguousarray(grid, dtype=np.float64),
        float(costmap.resolution),
        float(costmap.origin_x),
        float(costmap.origin_y),
        rollouts.poses,
        rollouts.trig,
        rollouts.offsets,
        np.ascontiguousarray(alive),
        float(xshift),
        float(yshift),
        bool(stop_on_failure),
        int(aggregation),
        out,
    )
    return out


@kernel
def _monotone_kernel(
    flags: NDArray[np.uint8], width: int, seed: int, box: I64, out: NDArray[np.bool_]
) -> None:
    """Set ``out`` (padded cells) where a staircase path of non-blocking cells inside ``box``
    (x0, y0, x1, y1, padded, holding ``seed``) joins the cell to the seed: there the search's
    distance is the Manhattan one.

    A 4-connected path is never shorter than the Manhattan distance, and a staircase (every
    step toward the cell) is exactly that long; the seed itself counts whatever its cost.
    """
    x0, y0, x1, y1 = box[0], box[1], box[2], box[3]
    sx, sy = seed % width, seed // width
    out[seed] = True
    # rows from the seed's outward, each from the seed's column outward: a cell's neighbours
    # toward the seed are done before it
    for ky in range(y1 - y0 + 1):
        y = sy + ky if ky <= y1 - sy else sy - (ky - (y1 - sy))
        step_y = width if y > sy else -width
        for kx in range(x1 - x0 + 1):
            x = sx + kx if kx <= x1 - sx else sx - (kx - (x1 - sx))
            c = y * width + x
            if c == seed or flags[c] & STOP:
                continue
            step_x = 1 if x > sx else -1
            out[c] = (x != sx and out[c - step_x]) or (y != sy and out[c - step_y])


@kernel
def _dwa_map_grids_kernel(
    dist: F64,
    flags: NDArray[np.uint8],
    queue: I64,
    state: I64,
    rows: I64,
    width: int,
    resolution: float,
    origin_x: float,
    origin_y: float,
    size_x: int,
    size_y: int,
    poses: F64,
    trig: F64,
    offsets: I64,
    alive: NDArray[np.bool_],
    xshift: float,
    lone: I64,
    out: F64,
) -> None:
    # _map_grid_kernel's four DWAPlanner critics in one walk. First every cell they may read is
    # found (all on-map poses for path and goal, the shifted last pose for the others, which the
    # original reads only if no shifted pose is off the map). A search with a single seed
    # (``lone[g]``: its padded cell, else -1) knows the distance of every cell a staircase of
    # free cells joins to the seed (_monotone_kernel); the other cells read are flagged and
    # each grid is searched as far as those (bfs.py); then the reads, with stop_on_failure for
    # path and goal.
    obstacle = float(size_x * size_y)
    unreachable = obstacle + 1.0
    front, align, path, goal = rows[0], rows[1], rows[2], rows[3]
    cells = np.empty(poses.shape[0], dtype=np.int64)
    # each padded cell's column and row too: a division by the row length costs more than
    # the rest of a read
    cell_x = np.empty(poses.shape[0], dtype=np.int64)
    cell_y = np.empty(poses.shape[0], dtype=np.int64)
    shifted = np.full(alive.shape[0], -1, dtype=np.int64)  # -1 off the map, -2 no poses
    shifted_x = np.zeros(alive.shape[0], dtype=np.int64)
    shifted_y = np.zeros(alive.shape[0], dtype=np.int64)
    # A pose this many cells inside every border keeps its shifted point on the map (the
    # shift moves it at most |xshift|, and a cell's margin covers any rounding), so only the
    # last shifted point and those of poses nearer a border need computing.
    margin = size_x + size_y  # none (a NaN or huge shift)
    if abs(xshift) / resolution < margin:
        margin = math.ceil(abs(xshift) / resolution) + 1
    for i in range(alive.shape[0]):
        if not alive[i]:
            continue
        first, last = offsets[i], offsets[i + 1]
        if last == first:
            shifted[i] = -2
            continue
        fx = fy = -1
        on = True
        for p in range(first, last):
            mx, my = _world_to_cell_kernel(
                poses[p, 0], poses[p, 1], origin_x, origin_y, resolution, size_x, size_y
            )
            if mx < 0:
                cells[p] = -1
            else:
                cells[p] = (my + 1) * width + mx + 1
                cell_x[p], cell_y[p] = mx + 1, my + 1
            if not on:
                continue
            inside = margin <= mx < size_x - margin and margin <= my < size_y - margin
            c, sn = trig[p, 0], trig[p, 1]
            if inside and p < last - 1 and c == c and sn == sn:
                continue
            px, py = poses[p, 0], poses[p, 1]
            if xshift != 0.0:
                px = px + xshift * c
                py = py + xshift * sn
            fx, fy = _world_to_cell_kernel(px, py, origin_x, origin_y, resolution, size_x, size_y)
            on = fx >= 0
        if on:
            shifted[i] = (fy + 1) * width + fx + 1
            shifted_x[i], shifted_y[i] = fx + 1, fy + 1
    # each lone search's box: its seed and every cell read from it
    g_count = dist.shape[0]
    boxes = np.empty((g_count, 4), dtype=np.int64)
    for g in range(g_count):
        if lone[g] >= 0:
            boxes[g, 0] = boxes[g, 2] = lone[g] % width
            boxes[g, 1] = boxes[g, 3] = lone[g] // width
    for i in range(alive.shape[0]):
        if not alive[i]:
            continue
        if shifted[i] >= 0:
            for g in (front, align):
                if lone[g] >= 0:
                    x, y = shifted_x[i], shifted_y[i]
                    boxes[g, 0], boxes[g, 1] = min(boxes[g, 0], x), min(boxes[g, 1], y)
                    boxes[g, 2], boxes[g, 3] = max(boxes[g, 2], x), max(boxes[g, 3], y)
        for g in (path, goal):
            if lone[g] < 0:
                continue
            for p in range(offsets[i], offsets[i + 1]):
                if cells[p] < 0:
                    break
                x, y = cell_x[p], cell_y[p]
                boxes[g, 0], boxes[g, 1] = min(boxes[g, 0], x), min(boxes[g, 1], y)
                boxes[g, 2], boxes[g, 3] = max(boxes[g, 2], x), max(boxes[g, 3], y)
    monotone = np.zeros(flags.shape, dtype=np.bool_)
    for g in range(g_count):
        if lone[g] >= 0:
            _monotone_kernel(flags[g], width, lone[g], boxes[g], monotone[g])
    wanted = np.zeros(g_count, dtype=np.int64)
    for i in range(alive.shape[0]):
        if not alive[i]:
            continue
        c = shifted[i]
        if c >= 0:
            for g in (front, align):
                if not monotone[g, c] and not flags[g, c] & (MARKED | WANTED):
                    flags[g, c] |= WANTED
                    wanted[g] += 1
        for p in range(offsets[i], offsets[i + 1]):
            c = cells[p]
            if c < 0:
                break
            for g in (path, goal):
                if not monotone[g, c] and not flags[g, c] & (MARKED | WANTED):
                    flags[g, c] |= WANTED
                    wanted[g] += 1
    for g in range(g_count):
        if wanted[g]:
            _advance_kernel(dist, flags, queue, state, g, width, obstacle, wanted[g])
    # the reads: Manhattan where a staircase joins the seed, else the search's value
    seed_x = np.empty(g_count, dtype=np.int64)
    seed_y = np.empty(g_count, dtype=np.int64)
    for g in range(g_count):
        seed_x[g], seed_y[g] = lone[g] % width, lone[g] // width
    for i in range(alive.shape[0]):
        if not alive[i]:
            continue
        c = shifted[i]
        if c == -1:
            out[i, 0] = out[i, 1] = OFF_MAP
        elif c == -2:
            out[i, 0] = out[i, 1] = 0.0
        else:
            for k, g in ((0, front), (1, align)):
                if monotone[g, c]:
                    out[i, k] = abs(shifted_x[i] - seed_x[g]) + abs(shifted_y[i] - seed_y[g])
                else:
                    out[i, k] = dist[g, c] if flags[g, c] & MARKED else unreachable
        path_cost = goal_cost = 0.0
        path_done = goal_done = False
        for p in range(offsets[i], offsets[i + 1]):
            c = cells[p]
            if c < 0:
                path_cost = path_cost if path_done else OFF_MAP
                goal_cost = goal_cost if goal_done else OFF_MAP
                break
            if not path_done:
                if monotone[path, c]:
                    value = float(abs(cell_x[p] - seed_x[path]) + abs(cell_y[p] - seed_y[path]))
                else:
                    value = dist[path, c] if flags[path, c] & MARKED else unreachable
                if value == obstacle:
                    value = OBSTACLE
                    path_done = True
                elif value == unreachable:
                    value = UNREACHABLE
                    path_done = True
                path_cost = value
            if not goal_done:
                if monotone[goal, c]:
                    value = float(abs(cell_x[p] - seed_x[goal]) + abs(cell_y[p] - seed_y[goal]))
                else:
                    value = dist[goal, c] if flags[goal, c] & MARKED else unreachable
                if value == obstacle:
                    value = OBSTACLE
                    goal_done = True
                elif value == unreachable:
                    value = UNREACHABLE
                    goal_done = True
                goal_cost = value
            if path_done and goal_done:
                break
        out[i, 2] = path_cost
        out[i, 3] = goal_cost


def dwa_map_grid_costs(
    costmap: Costmap,
    grids: LazyGrids,
    rows: tuple[int, int, int, int],
    rollouts: Rollouts,
    alive: NDArray[np.bool_],
    forward_point_distance: float,
) -> F64:
    """Return (N, 4) the goal_front, alignment, path and goal critics' costs; NaN where not alive.

    Column c is :func:`map_grid_costs` of search ``rows[c]`` of ``grids`` (run as far as the
    reads need) with Last: the first two shifted by ``forward_point_distance`` without
    stop_on_failure, the last two unshifted with it.
    """
    if grids.shape != costmap.data.shape:
        msg = f"grid shape {grids.shape} differs from the costmap's {costmap.data.shape}"
        raise ValueError(msg)
    index = np.asarray(rows, dtype=np.int64)
    if index.shape != (4,) or not bool(np.all((index >= 0) & (index < grids.dist.shape[0]))):
        msg = f"rows must be four searches of the {grids.dist.shape[0]} held, got {rows}"
        raise ValueError(msg)
    out = np.full((alive.shape[0], 4), np.nan)
    geometry = (
        grids.width,
        float(costmap.resolution),
        float(costmap.origin_x),
        float(costmap.origin_y),
        costmap.size_x,
        costmap.size_y,
    )
    walk = (rollouts.poses, rollouts.trig, rollouts.offsets, np.ascontiguousarray(alive))
    fpd = float(forward_point_distance)
    lone = np.full(grids.dist.shape[0], -1, dtype=np.int64)
    _dwa_map_grids_kernel(
        grids.dist, grids.flags, grids.queue, grids.state, index, *geometry, *walk, fpd, lone, out
    )
    return out
