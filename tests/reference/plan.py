"""transformGlobalPlan's window in plain numpy (the reference of planners/shared/plan.py)."""

import numpy as np

from dwatune.types import Costmap


def transform_plan(plan: np.ndarray, pose: np.ndarray, costmap: Costmap) -> np.ndarray:
    """From the first point within R = max(W, H) / 2 of the robot to the first beyond it."""
    half = max(costmap.size_x * costmap.resolution / 2.0, costmap.size_y * costmap.resolution / 2.0)
    dx = pose[0] - plan[:, 0]
    dy = pose[1] - plan[:, 1]
    outside = dx * dx + dy * dy > half * half
    inside = np.flatnonzero(~outside)
    if inside.size == 0:
        return plan[:0].copy()
    start = int(inside[0])
    beyond = np.flatnonzero(outside[start:])
    stop = plan.shape[0] if beyond.size == 0 else start + int(beyond[0]) + 1
    return plan[start:stop].copy()
