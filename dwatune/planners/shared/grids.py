"""base_local_planner's MapGrid: path and goal distance grids (planners.md section 1).

Grids are float64 ``(size_y, size_x)`` indexed ``[my, mx]``, distances in cells. With
``N = size_x * size_y``, a cell that blocks (cost 253, 254 or 255 and not ``within_robot``) and
was reached holds ``N`` (obstacle), a cell never reached ``N + 1`` (unreachable). Seeds are
never blocked, whatever their cost.

The grid builders return ``(grid, seeded)``; ``seeded`` is False when no plan point gave a seed,
the case the original logs as an error: the grid is then all unreachable.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from dwatune._jit import kernel
from dwatune.planners.shared.raster import _world_to_cell_kernel
from dwatune.types import F64, Costmap

BoolGrid = NDArray[np.bool_]
I64 = NDArray[np.int64]


@kernel
def _densify_plan_kernel(plan: F64, resolution: float) -> F64:
    k = plan.shape[0]
    if k == 0:
        return np.empty((0, 3), dtype=np.float64)
    count = 1
    for i in range(1, k):
        dx = plan[i, 0] - plan[i - 1, 0]
        dy = plan[i, 1] - plan[i - 1, 1]
        sq = dx * dx + dy * dy
        if sq > resolution * resolution:
            count += math.ceil(math.sqrt(sq) / resolution) - 1
        count += 1
    out = np.empty((count, 3), dtype=np.float64)
    out[0] = plan[0]
    n = 1
    for i in range(1, k):
        lx = plan[i - 1, 0]
        ly = plan[i - 1, 1]
        dx = plan[i, 0] - lx
        dy = plan[i, 1] - ly
        sq = dx * dx + dy * dy
        if sq > resolution * resolution:
            steps = math.ceil(math.sqrt(sq) / resolution)
            ddx = dx / steps
            ddy = dy / steps
            for j in range(1, steps):
                out[n, 0] = lx + j * ddx
                out[n, 1] = ly + j * ddy
                out[n, 2] = plan[i, 2]
                n += 1
        out[n] = plan[i]
        n += 1
    return out


@kernel
def _path_seeds_kernel(
    data: NDArray[np.uint8], resolution: float, origin_x: float, origin_y: float, plan: F64
) -> I64:
    """Cells ``(mx, my)`` of the first contiguous run of on-map, non-unknown plan points."""
    size_y, size_x = data.shape
    out = np.empty((plan.shape[0], 2), dtype=np.int64)
    n = 0
    for i in range(plan.shape[0]):
        mx, my = _world_to_cell_kernel(
            plan[i, 0], plan[i, 1], origin_x, origin_y, resolution, size_x, size_y
        )
        if mx >= 0 and data[my, mx] != 255:
            out[n, 0] = mx
            out[n, 1] = my
            n += 1
        elif n > 0:
            break
    return out[:n].copy()


@kernel
def _propagate_kernel(
    data: NDArray[np.uint8],
    within_robot: NDArray[np.bool_],
    use_within: bool,
    seeds_mx: I64,
    seeds_my: I64,
    seed_values: F64,
) -> F64:
    """4-connected unit-step propagation from seeds (a FIFO BFS when all seeds are equal).

    Seeds are taken in increasing value; popped values never decrease, so merging the sorted
    seeds with one FIFO of expanded cells is an exact Dijkstra over unit steps.
    """
    size_y, size_x = data.shape
    total = size_x * size_y
    obstacle = float(total)
    # 0 passable, 1 blocks, 2 seed (never blocks), per cell of the row-major grid.
    kind = np.empty(total, dtype=np.uint8)
    for yy in range(size_y):
        for xx in range(size_x):
            c = data[yy, xx]
            blocks = c >= 253 and not (use_within and within_robot[yy, xx])
            kind[yy * size_x + xx] = 1 if blocks else 0
    dist = np.full(total, obstacle + 1.0)
    done = np.zeros(total, dtype=np.bool_)
    order = np.argsort(seed_values, kind="mergesort")
    ns = order.shape[0]
    for s in range(ns):
        c = seeds_my[s] * size_x + seeds_mx[s]
        kind[c] = 2
        dist[c] = min(dist[c], seed_values[s])
    # Each cell enters the FIFO at most once, and its distance is final once it does.
    qx = np.empty(total, dtype=np.int32)
    qy = np.empty(total, dtype=np.int32)
    head = 0
    tail = 0
    si = 0
    while si < ns or head < tail:
        if head < tail and (
            si >= ns or dist[qy[head] * size_x + qx[head]] <= seed_values[order[si]]
        ):
            cx = np.int64(qx[head])
            cy = np.int64(qy[head])
            v = dist[cy * size_x + cx]
            head += 1
        else:
            s = order[si]
            si += 1
            cx = seeds_mx[s]
            cy = seeds_my[s]
            v = seed_values[s]
        c = cy * size_x + cx
        if done[c] or v > dist[c]:
            continue
        done[c] = True
        nv = v + 1.0
        for d in range(4):
            if d == 0:
                if cx == 0:
                    continue
                nx, ny = cx - 1, cy
            elif d == 1:
                if cx == size_x - 1:
                    continue
                nx, ny = cx + 1, cy
            elif d == 2:
                if cy == 0:
                    continue
                nx, ny = cx, cy - 1
            else:
                if cy == size_y - 1:
                    continue
                nx, ny = cx, cy + 1
            n = ny * size_x + nx
            if kind[n] == 1:
                if dist[n] > obstacle:
                    dist[n] = obstacle
                continue
            if nv < dist[n]:
                dist[n] = nv
                qx[tail] = nx
                qy[tail] = ny
                tail += 1
    return dist.reshape((size_y, size_x))


@kernel
def _bfs_kernel(
    data: NDArray[np.uint8], within_robot: NDArray[np.bool_], use_within: bool, seeds_mx: I64,
    seeds_my: I64,
) -> F64:  # fmt: skip
    """MapGrid's FIFO breadth-first search from seeds all at 0, run to its end in one pass.

    A cell is final when first reached (every seed is at 0), so each one enters the FIFO once;
    a reached cell that blocks holds N and is not expanded, a cell never reached N + 1.
    """
    size_y, size_x = data.shape
    total = size_x * size_y
    obstacle = float(total)
    dist = np.full(total, obstacle + 1.0)
    marked = np.zeros(total, dtype=np.bool_)
    stop = np.empty(total, dtype=np.bool_)
    flat = data.ravel()
    for c in range(total):
        stop[c] = flat[c] >= 253
    if use_within:
        inside = within_robot.ravel()
        for c in range(total):
            stop[c] = stop[c] and not inside[c]
    queue = np.empty(total, dtype=np.int64)
    tail = 0
    for s in range(seeds_mx.shape[0]):
        c = seeds_my[s] * size_x + seeds_mx[s]
        if not marked[c]:
            marked[c] = True
            dist[c] = 0.0
            queue[tail] = c
            tail += 1
    head = 0
    while head < tail:
        c = queue[head]
        head += 1
        cy = c // size_x
        cx = c - cy * size_x
        nv = dist[c] + 1.0
        for d in range(4):
            if d == 0:
                if cx == 0:
                    continue
                n = c - 1
            elif d == 1:
                if cx == size_x - 1:
                    continue
                n = c + 1
            elif d == 2:
                if cy == 0:
                    continue
                n = c - size_x
            else:
                if cy == size_y - 1:
                    continue
                n = c + size_x
            if marked[n]:
                continue
            marked[n] = True
            if stop[n]:
                dist[n] = obstacle
                continue
            dist[n] = nv
            queue[tail] = n
            tail += 1
    return dist.reshape((size_y, size_x))


def densify_plan(plan: F64, resolution: float) -> F64:
    """Return ``plan`` (K, 3) with points inserted where neighbours are more than ``resolution``
    apart: ``ceil(d / res) - 1`` evenly spaced points taking the later point's yaw.
    """
    p = np.ascontiguousarray(plan, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        msg = f"plan must be (K, 3), got {p.shape}"
        raise ValueError(msg)
    return _densify_plan_kernel(p, float(resolution))


def _within(costmap: Costmap, within_robot: BoolGrid | None) -> tuple[BoolGrid, bool]:
    if within_robot is None:
        return np.zeros((1, 1), dtype=np.bool_), False
    w = np.ascontiguousarray(within_robot, dtype=np.bool_)
    if w.shape != costmap.data.shape:
        msg = f"within_robot must have the costmap's shape {costmap.data.shape}, got {w.shape}"
        raise ValueError(msg)
    return w, True


def propagate_distances(
    costmap: Costmap,
    seeds_mx: I64,
    seeds_my: I64,
    seed_values: F64,
    within_robot: BoolGrid | None = None,
) -> F64:
    """Return the grid of ``min over seeds (value + 4-connected steps)``, blocked as MapGrid blocks.

    A reached cell of cost 253/254/255 that is neither a seed nor ``within_robot`` holds N and is
    not expanded; a cell never reached holds N + 1. With all seed values 0 this is exactly
    MapGrid's FIFO breadth-first search.
    """
    mx = np.ascontiguousarray(seeds_mx, dtype=np.int64)
    my = np.ascontiguousarray(seeds_my, dtype=np.int64)
    val = np.ascontiguousarray(seed_values, dtype=np.float64)
    if not (mx.shape == my.shape == val.shape and mx.ndim == 1):
        msg = f"seeds must be three 1-D arrays of one length, got {mx.shape} {my.shape} {val.shape}"
        raise ValueError(msg)
    inside = (mx >= 0) & (mx < costmap.size_x) & (my >= 0) & (my < costmap.size_y)
    if not bool(np.all(inside)):
        msg = "a seed cell lies outside the costmap"
        raise ValueError(msg)
    w, use = _within(costmap, within_robot)
    if bool(np.all(val == 0.0)):
        return _bfs_kernel(np.ascontiguousarray(costmap.data), w, use, mx, my)
    return _propagate_kernel(costmap.data, w, use, mx, my, val)


def path_seeds(costmap: Costmap, plan: F64) -> I64:
    """Return the path grid's seed cells (S, 2) ``(mx, my)`` of a densified ``plan``."""
    return _path_seeds_kernel(
        costmap.data,
        costmap.resolution,
        costmap.origin_x,
        costmap.origin_y,
        np.ascontiguousarray(plan, dtype=np.float64),
    )


def goal_seed(costmap: Costmap, plan: F64) -> tuple[int, int] | None:
    """Return the goal grid's seed: the last cell of the first on-map, non-unknown run."""
    seeds = path_seeds(costmap, plan)
    if seeds.shape[0] == 0:
        return None
    return int(seeds[-1, 0]), int(seeds[-1, 1])


def path_distance_grid(
    costmap: Costmap, plan: F64, within_robot: BoolGrid | None = None
) -> tuple[F64, bool]:
    """Return (MapGrid::setTargetCells of the densified ``plan``, whether any seed was found)."""
    seeds = path_seeds(costmap, plan)
    zeros = np.zeros(seeds.shape[0], dtype=np.float64)
    grid = propagate_distances(costmap, seeds[:, 0], seeds[:, 1], zeros, within_robot)
    return grid, seeds.shape[0] > 0


def goal_distance_grid(
    costmap: Costmap, plan: F64, within_robot: BoolGrid | None = None
) -> tuple[F64, bool]:
    """Return (MapGrid::setLocalGoal of the densified ``plan``, whether a seed was found)."""
    seed = goal_seed(costmap, plan)
    cells = np.array([seed] if seed is not None else [], dtype=np.int64).reshape(-1, 2)
    zeros = np.zeros(cells.shape[0], dtype=np.float64)
    grid = propagate_distances(costmap, cells[:, 0], cells[:, 1], zeros, within_robot)
    return grid, seed is not None
