"""Revisited DWA's goal distance along the plan (planners.md section 6 step 7, figure 5.12).

TrajectoryPlanner seeds its goal grid with the local goal alone, so a local goal behind an
obstacle pulls the robot into a pocket in front of it. Here every cell of the plan is a seed
holding its remaining length along the plan to the local goal, in cells; the propagation is
MapGrid's (4-connected unit steps, 253/254/255 block unless seeded), which with seeds of
different values is a Dijkstra. A cell on the plan then costs its distance to go along the
plan, a cell off it that distance plus its way to the plan.

The seeded points are the first contiguous run of on-map, non-unknown points of the densified
plan, the run whose last point is TrajectoryPlanner's local goal.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from dwatune._jit import kernel
from dwatune.planners.shared.grids import propagate_distances
from dwatune.planners.shared.raster import _world_to_cell_kernel
from dwatune.types import F64, Costmap

I64 = NDArray[np.int64]


@kernel
def _along_plan_seeds_kernel(
    data: NDArray[np.uint8], resolution: float, origin_x: float, origin_y: float, plan: F64
) -> tuple[I64, I64, F64]:
    size_y, size_x = data.shape
    k = plan.shape[0]
    cx = np.empty(k, dtype=np.int64)
    cy = np.empty(k, dtype=np.int64)
    start = -1
    m = 0
    for i in range(k):
        mx, my = _world_to_cell_kernel(
            plan[i, 0], plan[i, 1], origin_x, origin_y, resolution, size_x, size_y
        )
        if mx >= 0 and data[my, mx] != 255:
            if start < 0:
                start = i
            cx[m] = mx
            cy[m] = my
            m += 1
        elif start >= 0:
            break
    values = np.zeros(m, dtype=np.float64)
    for j in range(m - 2, -1, -1):
        a = start + j
        dx = plan[a + 1, 0] - plan[a, 0]
        dy = plan[a + 1, 1] - plan[a, 1]
        # sqrt rather than hypot: correctly rounded, so Python and numba agree to the bit.
        values[j] = values[j + 1] + math.sqrt(dx * dx + dy * dy) / resolution
    return cx[:m].copy(), cy[:m].copy(), values


def along_plan_seeds(costmap: Costmap, plan: F64) -> tuple[I64, I64, F64]:
    """Return the seeds ``(mx, my, value)`` of a densified ``plan`` (K, 3).

    One seed per point of the first on-map, non-unknown run, in plan order (cells may repeat);
    its value is the run's remaining polyline length to the run's last point (the local goal),
    in cells (metres / resolution). Empty arrays when no point qualifies.
    """
    p = np.ascontiguousarray(plan, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        msg = f"plan must be (K, 3), got {p.shape}"
        raise ValueError(msg)
    return _along_plan_seeds_kernel(
        costmap.data, costmap.resolution, costmap.origin_x, costmap.origin_y, p
    )


def along_plan_goal_grid(costmap: Costmap, plan: F64) -> tuple[F64, bool]:
    """Return (the goal grid seeded along the densified ``plan``, whether any seed was found).

    Without a seed the grid is all unreachable (N + 1), as MapGrid leaves it.
    """
    mx, my, values = along_plan_seeds(costmap, plan)
    grid = propagate_distances(costmap, mx, my, values)
    return grid, values.shape[0] > 0
