"""The ``trajectory`` planner: base_local_planner's TrajectoryPlanner and its ROS wrapper's cycle.

The cycle (:mod:`.planner`), the candidate blocks (:mod:`.candidates`), the forward simulation
and cost kernels (:mod:`.rollout`, :mod:`.footprint`), the search over the blocks
(:mod:`.search`), the oscillation and escape state (:mod:`.state`) and the planner's
description for ``plot-window`` (:mod:`.describe`), reproducing the C++ (planners.md section 2).
"""

from dwatune.planners.params import TrajectoryParams
from dwatune.planners.trajectory.planner import TrajectoryPlanner

__all__ = ["TrajectoryParams", "TrajectoryPlanner"]
