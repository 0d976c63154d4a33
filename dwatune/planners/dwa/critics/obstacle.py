"""ObstacleCostFunction: footprint checks along the trajectory (planners.md section 3).

At each stored pose the footprint, scaled by ``s`` (1 up to ``scaling_speed``, then growing
linearly by ``max_scaling_factor`` at ``max_vel_trans``), is checked with the CostmapModel
footprint cost: a negative result rejects with -6, the centre off the map with -7; else the
pose costs max(outline maximum, centre cell). The trajectory costs the maximum over its poses
(their sum with ``sum_scores``). A trajectory without poses costs 0.

The outline cost depends only on the cells of the placed vertices (Bresenham runs between
cells), so it is memoised on them: neighbouring samples' trajectories share most placements.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from dwatune._jit import kernel
from dwatune.footprint import Footprint
from dwatune.planners.dwa.generator import F32, I64, Rollouts
from dwatune.planners.footprint_cost import _footprint_cost_kernel, _world_to_cell_kernel
from dwatune.types import F64, Costmap

FOOTPRINT_COLLISION = -6.0
CENTRE_OFF_MAP = -7.0

_PACK = 1 << 24
"""A vertex cell packs as ``mx * _PACK + my``; maps up to 2^24 cells a side are memoised."""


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
def _vertex_key_kernel(
    fx: F64,
    fy: F64,
    x: float,
    y: float,
    cos_th: float,
    sin_th: float,
    origin_x: float,
    origin_y: float,
    resolution: float,
    size_x: int,
    size_y: int,
    key: I64,
) -> int:
    """Fill ``key`` with each placed vertex's packed cell and return their hash (-1 off the map).

    The placement repeats the footprint cost's own expressions, so the cells are the ones it
    rasterises between. The hash is a multiply-xorshift mix kept below 2^32 (no overflow).
    """
    h = 0
    for k in range(fx.shape[0]):
        ax = x + (fx[k] * cos_th - fy[k] * sin_th)
        ay = y + (fx[k] * sin_th + fy[k] * cos_th)
        mx, my = _world_to_cell_kernel(ax, ay, origin_x, origin_y, resolution, size_x, size_y)
        if mx < 0:
            return -1
        key[k] = mx * _PACK + my
        h = ((h ^ mx) * 0x2545F491) & 0xFFFFFFFF
        h ^= h >> 15
        h = ((h ^ my) * 0x2545F491) & 0xFFFFFFFF
        h ^= h >> 15
    return h


@kernel
def _lookup_kernel(table: I64, keys: I64, key: I64, slot: int, mask: int) -> tuple[int, int]:
    """Probe from ``slot``: return (entry, slot) holding ``key``, or (-1, the free slot)."""
    nv = key.shape[0]
    while table[slot] >= 0:
        e = table[slot]
        same = True
        for k in range(nv):
            if keys[e, k] != key[k]:
                same = False
                break
        if same:
            return e, slot
        slot = (slot + 1) & mask
    return -1, slot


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
    out: F64,
) -> None:
    size_y, size_x = data.shape
    nv = vx.shape[0]
    fx = np.empty_like(vx)
    fy = np.empty_like(vy)
    npose = max(offsets[offsets.shape[0] - 1], 1)
    cap = 1024
    while cap < 2 * npose:
        cap *= 2
    mask = cap - 1
    table = np.full(cap, -1, dtype=np.int64)
    keys = np.empty((npose, nv), dtype=np.int64)
    values = np.empty(npose, dtype=np.float64)
    used = 0
    key = np.empty(nv, dtype=np.int64)
    cacheable = nv >= 3 and size_y < _PACK
    for i in range(alive.shape[0]):
        if not alive[i]:
            continue
        s = _scaling_kernel(
            np.float64(commands[i, 0]),
            np.float64(commands[i, 1]),
            scaling_speed,
            max_vel_trans,
            max_factor,
        )
        for k in range(nv):
            fx[k] = s * vx[k]
            fy[k] = s * vy[k]
        cost = 0.0
        for p in range(offsets[i], offsets[i + 1]):
            x, y = poses[p, 0], poses[p, 1]
            mx, my = _world_to_cell_kernel(x, y, origin_x, origin_y, resolution, size_x, size_y)
            h = -1
            if cacheable and mx >= 0:
                h = _vertex_key_kernel(
                    fx,
                    fy,
                    x,
                    y,
                    trig[p, 0],
                    trig[p, 1],
                    origin_x,
                    origin_y,
                    resolution,
                    size_x,
                    size_y,
                    key,
                )
            entry = -1
            slot = 0
            if h >= 0:
                entry, slot = _lookup_kernel(table, keys, key, h & mask, mask)
            if entry >= 0:
                f = values[entry]
            else:
                th = poses[p, 2]
                f = _footprint_cost_kernel(data, resolution, origin_x, origin_y, fx, fy, x, y, th)
                if h >= 0:
                    table[slot] = used
                    keys[used] = key
                    values[used] = f
                    used += 1
            if f < 0.0:
                cost = -6.0
                break
            if mx < 0:
                cost = -7.0
                break
            occ = max(max(0.0, f), np.float64(data[my, mx]))
            cost = cost + occ if sum_scores else max(cost, occ)
        out[i] = cost


def obstacle_costs(
    costmap: Costmap,
    footprint: Footprint,
    rollouts: Rollouts,
    alive: NDArray[np.bool_],
    scaling_speed: float,
    max_vel_trans: float,
    max_scaling_factor: float,
    sum_scores: bool,
) -> F64:
    """Return each alive trajectory's obstacle cost (or -6 / -7); NaN where not alive."""
    out = np.full(alive.shape[0], np.nan)
    v = footprint.vertices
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
        out,
    )
    return out
