"""costmap_2d's InflationLayer: the exact costs and the exact propagation order.

Cost of a cell at ``d`` cells from the lethal cell that reached it (``computeCost``): 254 at
``d = 0``, 253 while ``d * res <= inscribed_radius``, else ``int(252 * exp(-k (d res - r)))``.
Costs and distances come from tables indexed by the cell offsets ``(|dx|, |dy|)``, the distance
being ``hypot(dx, dy)`` in cells (libm's ``hypot``, as the original's cache).

Propagation (``updateCosts``): every 254 cell of the update box grown by
``R = ceil(inflation_radius / res)`` cells is a source at distance 0. Cells are processed by
increasing distance bucket (one bucket per distinct distance value, first in first out within a
bucket); a cell is processed once, by the first entry that reaches it, and takes the cost of its
offset from that entry's source. Its 4 neighbours not yet processed are queued with the same
source if their distance from it is at most ``R``. As in the original's ``std::map`` of buckets,
an entry queued into a bucket nearer than the one being processed is never processed. The new
cost overwrites an unknown (255) cell only if it is at least 253; otherwise the cell keeps the
larger of its old and new cost.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from dwatune._jit import kernel
from dwatune.errors import ProfileError

U8 = NDArray[np.uint8]
I32 = NDArray[np.int32]
I64 = NDArray[np.int64]


def cell_distance(distance_m: float, resolution: float) -> int:
    """``Costmap2D::cellDistance``: ``ceil(distance / res)``, at least 0."""
    return int(max(0.0, math.ceil(distance_m / resolution)))


def inflation_cost(distance_m: float, inscribed_radius: float, cost_scaling_factor: float) -> int:
    """The cost ``distance_m`` from a lethal cell (``InflationLayer::computeCost``)."""
    if distance_m == 0.0:
        return 254
    if distance_m <= inscribed_radius:
        return 253
    factor = math.exp(-1.0 * cost_scaling_factor * (distance_m - inscribed_radius))
    return int(252 * factor)


def _check(name: str, value: float, positive: bool = False) -> None:
    if not math.isfinite(value) or value < 0.0 or (positive and value == 0.0):
        expected = "a positive number" if positive else "a number >= 0"
        msg = f"{name} must be {expected}, got {value}"
        raise ProfileError(msg)


@dataclass(slots=True)
class Inflation:
    """The inflation layer of one costmap: its tables, and scratch buffers kept between calls."""

    resolution: float
    inscribed_radius: float
    inflation_radius: float
    cost_scaling_factor: float
    radius_cells: int = field(init=False)
    bucket: I64 = field(init=False, repr=False)
    """(R + 2, R + 2): the bucket of each offset within ``R`` cells, -1 beyond."""
    cost: U8 = field(init=False, repr=False)
    """(R + 2, R + 2): the cost of each offset."""
    buckets: int = field(init=False)
    _scratch: tuple[NDArray[np.bool_], I32, I32, I32, I32, I32] | None = field(
        default=None, init=False, repr=False
    )

    def __post_init__(self) -> None:
        _check("resolution", self.resolution, positive=True)
        _check("inscribed radius", self.inscribed_radius)
        _check("inflation_radius", self.inflation_radius)
        _check("cost_scaling_factor", self.cost_scaling_factor)
        r = cell_distance(self.inflation_radius, self.resolution)
        self.radius_cells = r
        offsets = np.arange(r + 2, dtype=np.float64)
        distance = np.hypot(offsets[:, None], offsets[None, :])
        within = distance <= r
        values = np.unique(distance[within])
        self.buckets = int(values.shape[0])
        self.bucket = np.where(within, np.searchsorted(values, distance), -1).astype(np.int64)
        r_in, k = self.inscribed_radius, self.cost_scaling_factor
        costs = [inflation_cost(float(d) * self.resolution, r_in, k) for d in distance.flat]
        self.cost = np.asarray(costs, dtype=np.uint8).reshape(distance.shape)

    def apply(self, grid: U8, x0: int = 0, y0: int = 0, xn: int = -1, yn: int = -1) -> None:
        """Inflate ``grid`` (uint8 (size_y, size_x), C-contiguous) in place.

        Sources are the 254 cells of the box ``[x0, xn) x [y0, yn)`` (``-1``: to the edge)
        grown by ``R`` cells; the propagation writes wherever it reaches.
        """
        if grid.ndim != 2 or grid.dtype != np.uint8 or not grid.flags.c_contiguous:
            msg = f"grid must be a C-contiguous uint8 (size_y, size_x) array, got {grid.dtype}"
            raise ValueError(msg)
        size_y, size_x = grid.shape
        if self.radius_cells == 0 or grid.size == 0:
            return
        n = grid.size
        if self._scratch is None or self._scratch[0].shape[0] != n:
            # Each processed cell queues at most 4 entries, plus one per source.
            cap = 5 * n + 1
            self._scratch = (
                np.zeros(n, dtype=np.bool_),
                np.empty(cap, np.int32),
                np.empty(cap, np.int32),
                np.empty(cap, np.int32),
                np.empty(self.buckets, np.int32),
                np.empty(self.buckets, np.int32),
            )
        xn = size_x if xn < 0 else xn
        yn = size_y if yn < 0 else yn
        _inflate_kernel(
            grid.reshape(-1), size_x, size_y, x0, y0, xn, yn, self.radius_cells,
            self.bucket, self.cost, *self._scratch,
        )  # fmt: skip


def inflate(
    data: U8,
    resolution: float,
    inscribed_radius: float,
    inflation_radius: float,
    cost_scaling_factor: float,
) -> U8:
    """Return ``data`` (uint8 (size_y, size_x)) inflated over the whole grid, as costmap_2d.

    Raises:
        ProfileError: A resolution, radius or scaling factor is negative or not finite.
    """
    if data.ndim != 2 or data.dtype != np.uint8:
        msg = f"costmap data must be uint8 (size_y, size_x), got {data.dtype} {data.shape}"
        raise ValueError(msg)
    layer = Inflation(resolution, inscribed_radius, inflation_radius, cost_scaling_factor)
    out = np.ascontiguousarray(data).copy()
    layer.apply(out)
    return out


@kernel
def _push_kernel(
    cell: I32, src: I32, nxt: I32, head: I32, tail: I32, count: int, b: int, idx: int, s: int
) -> int:
    """Append the entry (cell ``idx``, source ``s``) to bucket ``b``; return the new count."""
    cell[count] = idx
    src[count] = s
    nxt[count] = -1
    if head[b] < 0:
        head[b] = count
    else:
        nxt[tail[b]] = count
    tail[b] = count
    return count + 1


@kernel
def _inflate_kernel(
    grid: U8,
    size_x: int,
    size_y: int,
    x0: int,
    y0: int,
    xn: int,
    yn: int,
    radius: int,
    bucket: I64,
    cost: U8,
    seen: NDArray[np.bool_],
    cell: I32,
    src: I32,
    nxt: I32,
    head: I32,
    tail: I32,
) -> None:
    """Inflate the flat ``grid`` in place; the entries are linked lists, one per bucket."""
    seen[:] = False
    head[:] = -1
    tail[:] = -1
    count = 0
    for j in range(max(0, y0 - radius), min(size_y, yn + radius)):
        for i in range(max(0, x0 - radius), min(size_x, xn + radius)):
            idx = j * size_x + i
            if grid[idx] == 254:
                count = _push_kernel(cell, src, nxt, head, tail, count, 0, idx, idx)
    for b in range(head.shape[0]):
        e = head[b]
        while e >= 0:
            idx = cell[e]
            if not seen[idx]:
                seen[idx] = True
                s = src[e]
                mx = idx % size_x
                my = idx // size_x
                sx = s % size_x
                sy = s // size_x
                new = cost[abs(mx - sx), abs(my - sy)]
                old = grid[idx]
                if old == 255:
                    if new >= 253:
                        grid[idx] = new
                elif new > old:
                    grid[idx] = new
                for k in range(4):
                    if k == 0:
                        if mx == 0:
                            continue
                        nx, ny = mx - 1, my
                    elif k == 1:
                        if my == 0:
                            continue
                        nx, ny = mx, my - 1
                    elif k == 2:
                        if mx == size_x - 1:
                            continue
                        nx, ny = mx + 1, my
                    else:
                        if my == size_y - 1:
                            continue
                        nx, ny = mx, my + 1
                    n_idx = ny * size_x + nx
                    if seen[n_idx]:
                        continue
                    nb = bucket[abs(nx - sx), abs(ny - sy)]
                    if nb >= 0:
                        count = _push_kernel(cell, src, nxt, head, tail, count, nb, n_idx, s)
            e = nxt[e]
