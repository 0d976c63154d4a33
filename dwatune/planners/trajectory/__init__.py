"""The ``trajectory`` planner: base_local_planner's TrajectoryPlanner and its ROS wrapper's cycle.

The ROS wrapper's control cycle (:mod:`.cycle`), the planner and its findBestPath
(:mod:`.planner`), the candidate blocks (:mod:`.candidates`), the forward simulation and cost
kernels (:mod:`.rollout`, :mod:`.footprint`, :mod:`.scene`), the search over the blocks
(:mod:`.search`), the oscillation and escape state (:mod:`.state`), the parameters
(:mod:`.params`) and the planner's description for ``plot-window`` (:mod:`.describe`),
reproducing the C++ (planners.md section 2). The planner is imported on first use, so that the
parameters can be read without it (``profile show``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from dwatune.planners.trajectory.params import TrajectoryParams

if TYPE_CHECKING:
    from dwatune.planners.trajectory.planner import TrajectoryPlanner

__all__ = ["TrajectoryParams", "TrajectoryPlanner"]


def __getattr__(name: str) -> Any:
    if name == "TrajectoryPlanner":
        from dwatune.planners.trajectory.planner import TrajectoryPlanner

        return TrajectoryPlanner
    msg = f"module {__name__!r} has no attribute {name!r}"
    raise AttributeError(msg)
