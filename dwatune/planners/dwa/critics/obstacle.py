"""ObstacleCostFunction: footprint checks along the trajectory (planners.md section 3).

At each stored pose the footprint, scaled by ``s`` (1 up to ``scaling_speed``, then growing
linearly by ``max_scaling_factor`` at ``max_vel_trans``), is checked with the CostmapModel
footprint cost: a negative result rejects with -6, the centre off the map with -7; else the
pose costs max(outline maximum, centre cell). The trajectory costs the maximum over its poses
(their sum with ``sum_scores``). A trajectory without poses costs 0.

The cost only needs an outline's maximum where it could exceed the centre cell and the
trajectory's cost so far, and its failures: the block-maxima shortcut of :mod:`._outline` skips
the outlines (or their edges) that can change neither. Without sum_scores the poses are taken
from the last to the first (the maximum of whole numbers does not depend on the order, and a
rollout's end is usually its costliest pose, which raises the floor early).
"""

from __future__ import annotations

import math
from types import MappingProxyType

import numpy as np
from numpy.typing import NDArray

from dwatune._jit import kernel
from dwatune.footprint import Footprint
from dwatune.planners.dwa.critics._outline import (
    MAX_CELLS,
    _box_max_kernel,
    _edges_above_kernel,
    _neighbourhood_max_kernel,
    _sparse_table_kernel,
    _square_cells_kernel,
)
from dwatune.planners.dwa.critics.base import Batch, Critic
from dwatune.planners.dwa.generator import F32, I64, Rollouts
from dwatune.planners.shared.footprint_cost import _footprint_cost_kernel
from dwatune.planners.shared.raster import _block_max_kernel, _world_to_cell_kernel
from dwatune.types import F64, Costmap

U8 = NDArray[np.uint8]

FOOTPRINT_COLLISION = -6.0
CENTRE_OFF_MAP = -7.0

BLOCK_SHIFT = 2
"""Blocks of 4 x 4 cells for the footprint check's shortcut (:mod:`._outline`)."""

SPARSE_LEVELS = 3
"""Boxes of up to 16 x 16 blocks (64 cells a side) are bounded in four reads, larger in more."""


@kernel
def _scaling_kernel(
    vx: float, vy: float, scaling_speed: float, max_vel_trans: float, max_factor: float
) -> float:
    vmag = math.hypot(vx, vy)
    if vmag > scaling_speed:
        span = max_vel_trans - scaling_speed
        # C++ divides by zero to +inf (the footprint then leaves the map); numba would raise
        ratio = (vmag - scaling_speed) / span if span != 0.0 else math.inf
        return max_factor * ratio + 1.0
    return 1.0


@kernel
def _obstacle_kernel(
    data: NDArray[np.uint8],
    resolution: float,
    origin_x: float,
    origin_y: float,
    vx: F64,
    vy: F64,
    poses: F64,
    trig: F64,
    offsets: I64,
    alive: NDArray[np.bool_],
    commands: F32,
    scaling_speed: float,
    max_vel_trans: float,
    max_factor: float,
    sum_scores: bool,
    shift: int,
    max_cells: float,
    block_max: U8,
    sparse: U8,
    cache: U8,
    cached: NDArray[np.bool_],
    out: F64,
) -> None:
    # block_max and sparse: _obstacle_tables_kernel of data, shift (and the footprint's
    # vertex count); cache[r] holds _neighbourhood_max_kernel(block_max, r) where cached[r]
    # (filled here as needed: a planner keeps them while its costmap stays the same)
    size_y, size_x = data.shape
    n = alive.shape[0]
    nv = vx.shape[0]
    outline = nv >= 3
    blocks = outline and shift >= 0
    extent = max(
        max(abs(origin_x), abs(origin_x + size_x * resolution)),
        max(abs(origin_y), abs(origin_y + size_y * resolution)),
    )
    centre_test = blocks and extent / resolution < max_cells
    fx = np.empty_like(vx)
    fy = np.empty_like(vy)
    cells = np.empty((nv, 2), dtype=np.int64)
    scale = np.ones(n)
    half = np.full(n, -1, dtype=np.int64)
    r_lo = 1 << 62
    r_hi = -1
    for i in range(n):
        if not alive[i]:
            continue
        s = _scaling_kernel(
            np.float64(commands[i, 0]),
            np.float64(commands[i, 1]),
            scaling_speed,
            max_vel_trans,
            max_factor,
        )
        scale[i] = s
        if centre_test:
            for k in range(nv):
                fx[k] = s * vx[k]
                fy[k] = s * vy[k]
            h = _square_cells_kernel(fx, fy, resolution, max_cells)
            if h >= 0 and h < size_x and h < size_y:
                half[i] = h
                r = (h + (1 << shift) - 1) >> shift
                r_lo = min(r_lo, r)
                r_hi = max(r_hi, r)
    nby, nbx = block_max.shape
    # one table of block neighbourhood maxima per square size, built when first needed
    tables = np.zeros((max(r_hi - r_lo + 1, 0), nby, nbx), dtype=np.uint8)
    built = np.zeros(tables.shape[0], dtype=np.bool_)
    for i in range(n):
        if not alive[i]:
            continue
        s = scale[i]
        for k in range(nv):
            fx[k] = s * vx[k]
            fy[k] = s * vy[k]
        h = half[i]
        t = 0
        if h >= 0:
            t = ((h + (1 << shift) - 1) >> shift) - r_lo
            if not built[t]:
                r = t + r_lo
                if r < cache.shape[0]:
                    if not cached[r]:
                        cache[r] = _neighbourhood_max_kernel(block_max, r)
                        cached[r] = True
                    tables[t] = cache[r]
                else:
                    tables[t] = _neighbourhood_max_kernel(block_max, r)
                built[t] = True
        square = tables[t] if h >= 0 else block_max
        sh = max(shift, 0)
        cost = 0.0
        first, last = offsets[i], offsets[i + 1]
        for q in range(last - first):
            # the maximum does not depend on the order: the end of a rollout, usually its
            # costliest pose, comes first and raises the floor for the others
            p = first + q if sum_scores else last - 1 - q
            x, y = poses[p, 0], poses[p, 1]
            mx, my = _world_to_cell_kernel(x, y, origin_x, origin_y, resolution, size_x, size_y)
            if mx < 0:
                cost = FOOTPRINT_COLLISION  # the footprint check fails first (-3)
                break
            centre = np.float64(data[my, mx])
            floor = centre if sum_scores else max(cost, centre)
            if not outline:
                f = _footprint_cost_kernel(
                    data, resolution, origin_x, origin_y, fx, fy, x, y, poses[p, 2]
                )
            elif (
                h >= 0
                and h <= mx < size_x - h
                and h <= my < size_y - h
                and square[my >> sh, mx >> sh] <= floor
                and floor < 254.0
            ):
                f = floor  # the centre test
            else:
                # inline, not a call: this is the common path near obstacles
                c, sn = trig[p, 0], trig[p, 1]
                lo_x, lo_y, hi_x, hi_y = size_x, size_y, -1, -1
                f = 0.0
                for k in range(nv):
                    cx, cy = _world_to_cell_kernel(
                        x + (fx[k] * c - fy[k] * sn),
                        y + (fx[k] * sn + fy[k] * c),
                        origin_x, origin_y, resolution, size_x, size_y,
                    )  # fmt: skip
                    if cx < 0:
                        f = -1.0
                        break
                    cells[k, 0] = cx
                    cells[k, 1] = cy
                    lo_x, hi_x = min(lo_x, cx), max(hi_x, cx)
                    lo_y, hi_y = min(lo_y, cy), max(hi_y, cy)
                if f == 0.0:
                    bound = 255
                    if blocks:
                        bound = _box_max_kernel(
                            sparse, lo_x >> sh, lo_y >> sh, hi_x >> sh, hi_y >> sh
                        )
                    if bound < 254 and bound <= floor:
                        f = floor  # the box test
                    else:
                        f = _edges_above_kernel(data, sparse, shift if blocks else -1, cells, floor)
            if f < 0.0:
                cost = FOOTPRINT_COLLISION
                break
            occ = max(f, centre)
            cost = cost + occ if sum_scores else max(cost, occ)
        out[i] = cost


@kernel
def _obstacle_tables_kernel(data: U8, shift: int, levels: int, vertices: int) -> tuple[U8, U8]:
    """The block maxima of ``data`` (blocks of ``2^shift`` cells) and their sparse table of
    ``levels``, as :func:`_obstacle_kernel` reads them for a footprint of ``vertices``."""
    if vertices >= 3 and shift >= 0:
        block_max = _block_max_kernel(data, shift)
        return block_max, _sparse_table_kernel(block_max, levels)
    block_max = np.zeros((1, 1), dtype=np.uint8)
    return block_max, _sparse_table_kernel(block_max, 0)


def obstacle_costs(
    costmap: Costmap,
    footprint: Footprint,
    rollouts: Rollouts,
    alive: NDArray[np.bool_],
    scaling_speed: float,
    max_vel_trans: float,
    max_scaling_factor: float,
    sum_scores: bool,
    block_shift: int = BLOCK_SHIFT,
) -> F64:
    """Return each alive trajectory's obstacle cost (or -6 / -7); NaN where not alive.

    ``block_shift`` < 0 turns the shortcut off: every pose's outline is rasterised.
    """
    out = np.full(alive.shape[0], np.nan)
    v = footprint.vertices
    block_max, sparse = _obstacle_tables_kernel(
        costmap.data, int(block_shift), SPARSE_LEVELS, v.shape[0]
    )
    none = np.zeros((0, *block_max.shape), dtype=np.uint8)
    _obstacle_kernel(
        costmap.data,
        float(costmap.resolution),
        float(costmap.origin_x),
        float(costmap.origin_y),
        np.ascontiguousarray(v[:, 0]),
        np.ascontiguousarray(v[:, 1]),
        rollouts.poses,
        rollouts.trig,
        rollouts.offsets,
        np.ascontiguousarray(alive),
        rollouts.commands,
        float(scaling_speed),
        float(max_vel_trans),
        float(max_scaling_factor),
        bool(sum_scores),
        int(block_shift),
        MAX_CELLS,
        block_max,
        sparse,
        none,
        np.zeros(0, dtype=np.bool_),
        out,
    )
    return out


class ObstacleCritic(Critic):
    """ObstacleCostFunction with the cycle's footprint and the profile's scaling (occdist_scale).

    A scale of 0 skips the critic, so occdist_scale = 0 switches the footprint check off, as in
    the original.
    """

    name = "obstacle"
    scale_param = "occdist_scale"
    rejections = MappingProxyType({FOOTPRINT_COLLISION: "collision", CENTRE_OFF_MAP: "collision"})

    def score(self, batch: Batch, alive: NDArray[np.bool_]) -> F64:
        """Return :func:`obstacle_costs` of the alive samples."""
        t = batch.tick
        p = t.params
        return obstacle_costs(
            t.costmap,
            t.footprint,
            batch.rollouts,
            alive,
            p.scaling_speed,
            p.max_vel_trans,
            p.max_scaling_factor,
            p.sum_scores,
        )
