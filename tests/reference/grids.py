"""Plain-Python MapGrid: plan densification, seeds, FIFO propagation, and a heap Dijkstra."""

from __future__ import annotations

import heapq
import math
from collections import deque

import numpy as np

from tests.reference.footprint_cost import world_to_cell


def densify(plan: np.ndarray, res: float) -> list[tuple[float, float, float]]:
    """MapGrid::adjustPlanResolution."""
    out = [tuple(float(v) for v in plan[0])] if len(plan) else []
    for i in range(1, len(plan)):
        lx, ly = float(plan[i - 1][0]), float(plan[i - 1][1])
        dx, dy = float(plan[i][0]) - lx, float(plan[i][1]) - ly
        sq = dx * dx + dy * dy
        if sq > res * res:
            steps = math.ceil(math.sqrt(sq) / res)
            for j in range(1, steps):
                out.append((lx + j * (dx / steps), ly + j * (dy / steps), float(plan[i][2])))
        out.append(tuple(float(v) for v in plan[i]))
    return out


def seeds(data: np.ndarray, res, ox, oy, plan) -> list[tuple[int, int]]:
    """The first run of on-map, non-unknown plan cells."""
    size_y, size_x = data.shape
    found: list[tuple[int, int]] = []
    for p in plan:
        c = world_to_cell(float(p[0]), float(p[1]), ox, oy, res, size_x, size_y)
        if c is not None and data[c[1], c[0]] != 255:
            found.append(c)
        elif found:
            break
    return found


def _blocked(data, within, cell) -> bool:
    x, y = cell
    w = within is not None and bool(within[y, x])
    return not w and int(data[y, x]) in (253, 254, 255)


def _neighbours(x: int, y: int, size_x: int, size_y: int):
    if x > 0:
        yield x - 1, y
    if x < size_x - 1:
        yield x + 1, y
    if y > 0:
        yield x, y - 1
    if y < size_y - 1:
        yield x, y + 1


def bfs(data: np.ndarray, seed_cells, within=None) -> np.ndarray:
    """MapGrid::computeTargetDistance: FIFO, mark on first reach, obstacles get N."""
    size_y, size_x = data.shape
    n = size_x * size_y
    dist = np.full((size_y, size_x), n + 1.0)
    mark = np.zeros((size_y, size_x), dtype=bool)
    queue: deque[tuple[int, int]] = deque()
    for x, y in seed_cells:
        dist[y, x] = 0.0
        mark[y, x] = True
        queue.append((x, y))
    while queue:
        x, y = queue.popleft()
        for nx, ny in _neighbours(x, y, size_x, size_y):
            if mark[ny, nx]:
                continue
            mark[ny, nx] = True
            if _blocked(data, within, (nx, ny)):
                dist[ny, nx] = n
                continue
            dist[ny, nx] = min(dist[ny, nx], dist[y, x] + 1)
            queue.append((nx, ny))
    return dist


def dijkstra(data: np.ndarray, seed_cells, values, within=None) -> np.ndarray:
    """Min over seeds of value + steps; non-seed blocking cells that are reached get N."""
    size_y, size_x = data.shape
    n = size_x * size_y
    dist = np.full((size_y, size_x), n + 1.0)
    seed_set = set(map(tuple, seed_cells))
    heap = []
    for (x, y), v in zip(seed_cells, values, strict=True):
        if v < dist[y, x]:
            dist[y, x] = v
        heapq.heappush(heap, (float(v), x, y))
    done = set()
    while heap:
        v, x, y = heapq.heappop(heap)
        if (x, y) in done or v > dist[y, x]:
            continue
        done.add((x, y))
        for nx, ny in _neighbours(x, y, size_x, size_y):
            if (nx, ny) in done:
                continue
            if (nx, ny) not in seed_set and _blocked(data, within, (nx, ny)):
                dist[ny, nx] = min(dist[ny, nx], n)
                continue
            if v + 1 < dist[ny, nx]:
                dist[ny, nx] = v + 1
                heapq.heappush(heap, (v + 1, nx, ny))
    return dist
