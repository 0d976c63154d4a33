"""The ROS wrappers' plan handling (base_local_planner goal_functions, planners.md section 2).

Plans arrive already in the costmap frame, so the transform is the identity; what remains is the
windowing of transformGlobalPlan and the pruning of prunePlan, with the originals' comparisons
(squared distances; ``<=`` for the window, strict ``< 1`` for pruning).
"""

from __future__ import annotations

import hashlib

import numpy as np

from dwatune._jit import kernel
from dwatune.types import F64, Costmap, PlannerInput


def plan_key(inp: PlannerInput) -> str:
    """What identifies ``inp``'s global plan between ticks: its ``plan_id``, else its contents.

    A planner calls its setPlan when the key changes (a new plan from the global planner).
    """
    if inp.plan_id is not None:
        return f"id:{inp.plan_id}"
    plan = np.zeros((0, 3)) if inp.plan is None else np.ascontiguousarray(inp.plan)
    return "sha1:" + hashlib.sha1(plan.tobytes(), usedforsecurity=False).hexdigest()


def _check(plan: F64, pose: F64) -> None:
    if plan.ndim != 2 or plan.shape[1] != 3:
        msg = f"plan must be (K, 3), got {plan.shape}"
        raise ValueError(msg)
    if pose.shape[0] < 2:
        msg = f"pose must hold at least x and y, got {pose.shape}"
        raise ValueError(msg)


def transform_plan(plan: F64, pose: F64, costmap: Costmap) -> F64:
    """Return the part of ``plan`` the planner sees (transformGlobalPlan).

    With ``R = max(W, H) / 2`` (costmap size in metres): start at the first point within R of the
    robot (squared distance ``<= R^2``), copy points up to and including the first one beyond R.
    Empty when no point is within R.
    """
    _check(plan, pose)
    half = max(costmap.size_x * costmap.resolution / 2.0, costmap.size_y * costmap.resolution / 2.0)
    p = np.ascontiguousarray(plan, dtype=np.float64)
    start, stop = _window_kernel(p, float(pose[0]), float(pose[1]), half * half)
    return plan[start:stop].copy()


@kernel
def _window_kernel(plan: F64, x: float, y: float, threshold: float) -> tuple[int, int]:
    """transform_plan's span: from the first point not beyond ``threshold`` (squared distance
    to (x, y); NaN is not beyond) to the first one beyond it after that, included."""
    n = plan.shape[0]
    start = 0
    while start < n:
        dx, dy = x - plan[start, 0], y - plan[start, 1]
        if not dx * dx + dy * dy > threshold:
            break
        start += 1
    if start == n:
        return 0, 0
    stop = start + 1
    while stop < n:
        dx, dy = x - plan[stop, 0], y - plan[stop, 1]
        stop += 1
        if dx * dx + dy * dy > threshold:
            break
    return start, stop


def prune_plan(plan: F64, pose: F64) -> F64:
    """Return ``plan`` without its leading points 1 m or more from the robot (prunePlan)."""
    _check(plan, pose)
    dx = pose[0] - plan[:, 0]
    dy = pose[1] - plan[:, 1]
    near = np.flatnonzero(dx * dx + dy * dy < 1.0)
    if near.size == 0:
        return plan[:0].copy()
    return plan[int(near[0]) :].copy()
