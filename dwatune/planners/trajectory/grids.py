"""TrajectoryPlanner's tick map with its path and goal grids searched only as far as reads need.

findBestPath resets and propagates both MapGrid grids over the whole costmap (planners.md
section 2, step 4), but a rollout reads a few hundred cells near the robot. The two grids are
:class:`~dwatune.planners.shared.bfs.LazyGrids` searches instead: the same seeds (the densified
plan's first on-map run; the goal grid from its last cell), the same blocking (cost 253-255, the
path grid with the current footprint's cells ``within_robot``), run on when a read needs a cell
not yet reached; every value read is the complete grid's (:mod:`dwatune.planners.shared.bfs`).
"""

from __future__ import annotations

import numpy as np

from dwatune._jit import kernel
from dwatune.planners.shared.bfs import STOP, _init_kernel
from dwatune.planners.shared.footprint_cost import _footprint_cells_kernel
from dwatune.planners.shared.grids import _densify_plan_kernel, _path_seeds_kernel
from dwatune.planners.shared.raster import _block_max_kernel
from dwatune.planners.trajectory.footprint import BLOCK_SHIFT
from dwatune.planners.trajectory.scene import SearchMap
from dwatune.types import F64, Costmap

NOT_STOP = np.uint8(0xFF ^ int(STOP))


@kernel
def _tp_scene_kernel(
    data: np.ndarray, res: float, ox: float, oy: float, fx: F64, fy: F64, plan: F64, x: float,
    y: float, th: float,
) -> SearchMap:  # fmt: skip
    """The tick's :class:`SearchMap` for the robot at ``(x, y, th)`` and the local ``plan``
    (K, 3): block maxima (``BLOCK_SHIFT``) and the two searches, none run yet."""
    size_y, size_x = data.shape
    seeds = _path_seeds_kernel(data, res, ox, oy, _densify_plan_kernel(plan, res))
    ns = seeds.shape[0]
    # the path grid's seeds, then the goal grid's: the last of them
    total = ns + 1 if ns > 0 else 0
    mx = np.empty(total, dtype=np.int64)
    my = np.empty(total, dtype=np.int64)
    mx[:ns] = seeds[:, 0]
    my[:ns] = seeds[:, 1]
    if ns > 0:
        mx[ns] = seeds[ns - 1, 0]
        my[ns] = seeds[ns - 1, 1]
    offsets = np.array([0, ns, total], dtype=np.int64)
    padded = (size_y + 2) * (size_x + 2)
    dist = np.empty((2, padded))
    flags = np.empty((2, padded), dtype=np.uint8)
    queue = np.empty((2, size_x * size_y), dtype=np.int64)
    state = np.zeros((2, 2), dtype=np.int64)
    _init_kernel(data >= 253, mx, my, offsets, dist, flags, queue, state)
    # the path grid's within_robot: the footprint's cells (outline and fill) never block
    cells = _footprint_cells_kernel(size_x, size_y, res, ox, oy, fx, fy, x, y, th, True)
    width = size_x + 2
    for r in range(cells.shape[0]):
        c = (cells[r, 1] + 1) * width + cells[r, 0] + 1
        flags[0, c] &= NOT_STOP
    return SearchMap(
        data, res, ox, oy, fx, fy, _block_max_kernel(data, BLOCK_SHIFT), dist, flags, queue,
        state, np.ascontiguousarray(plan[:, :2]),
    )  # fmt: skip


def searched_map(
    costmap: Costmap, footprint: F64, plan: F64, x: float, y: float, th: float
) -> SearchMap:
    """The tick's map for the robot at ``(x, y, th)``: the costmap, the footprint's vertices
    (K, 2), the local plan (K, 3) and both grids searched on demand (module docstring)."""
    v = np.asarray(footprint, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 1:
        msg = f"footprint vertices must be (K, 2) with K >= 1, got {v.shape}"
        raise ValueError(msg)
    p = np.ascontiguousarray(plan, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        msg = f"plan must be (K, 3), got {p.shape}"
        raise ValueError(msg)
    return _tp_scene_kernel(
        np.ascontiguousarray(costmap.data), float(costmap.resolution), float(costmap.origin_x),
        float(costmap.origin_y), np.ascontiguousarray(v[:, 0]), np.ascontiguousarray(v[:, 1]),
        p, float(x), float(y), float(th),
    )  # fmt: skip
