"""The ``revisited-dwa`` planner: the design chapter's holonomic DWA (planners.md section 6).

The cycle (:mod:`.planner`), the goal grid along the plan (:mod:`.goal`), the tick's limits and
half-ellipses (:mod:`.window`), the 3-D search kernel (:mod:`.search`) and the description for
``plot-window`` (:mod:`.describe`).
"""

from dwatune.planners.params import RevisitedParams
from dwatune.planners.revisited_dwa.planner import RevisitedDWAPlanner

__all__ = ["RevisitedDWAPlanner", "RevisitedParams"]
