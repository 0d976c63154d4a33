"""TrajectoryPlannerROS's local plan in one kernel: transformGlobalPlan's window, then prunePlan.

The same comparisons as :func:`~dwatune.planners.shared.plan.transform_plan` and
:func:`~dwatune.planners.shared.plan.prune_plan` (their plain versions, which tests compare this
with), without their dozen numpy calls a tick.
"""

from __future__ import annotations

import numpy as np

from dwatune._jit import kernel
from dwatune.types import F64, Costmap


@kernel
def _local_plan_kernel(plan: F64, px: float, py: float, half: float, prune: bool) -> F64:
    k = plan.shape[0]
    threshold = half * half
    start = k
    for i in range(k):
        dx = px - plan[i, 0]
        dy = py - plan[i, 1]
        if not dx * dx + dy * dy > threshold:
            start = i
            break
    stop = k
    for i in range(start, k):
        dx = px - plan[i, 0]
        dy = py - plan[i, 1]
        if dx * dx + dy * dy > threshold:
            stop = i + 1
            break
    if prune:
        near = stop
        for i in range(start, stop):
            dx = px - plan[i, 0]
            dy = py - plan[i, 1]
            if dx * dx + dy * dy < 1.0:
                near = i
                break
        start = near
    return plan[start:stop].copy()


def local_plan(plan: F64, pose: F64, costmap: Costmap, prune: bool) -> F64:
    """``prune_plan(transform_plan(plan, pose, costmap), pose)`` when ``prune``, else the
    transform alone: the plan (K, 3) the search sees, possibly empty."""
    p = np.ascontiguousarray(plan, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 3:
        msg = f"plan must be (K, 3), got {p.shape}"
        raise ValueError(msg)
    if pose.shape[0] < 2:
        msg = f"pose must hold at least x and y, got {pose.shape}"
        raise ValueError(msg)
    half = max(costmap.size_x * costmap.resolution / 2.0, costmap.size_y * costmap.resolution / 2.0)
    return _local_plan_kernel(p, float(pose[0]), float(pose[1]), half, bool(prune))
