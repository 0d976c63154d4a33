"""The ``dwa`` planner: dwa_local_planner's DWAPlanner on base_local_planner's generic parts.

SimpleTrajectoryGenerator (:mod:`.generator`), SimpleScoredSamplingPlanner (:mod:`.scoring`),
the critics (:mod:`.critics`), the latched stop-rotate controller (:mod:`.goal`) and the cycle
(:mod:`.planner`), reproducing the C++ decisions (planners.md sections 3 and 4).
"""

from dwatune.planners.dwa.planner import DWAPlanner
from dwatune.planners.params import DWAParams

name = "dwa"
Params = DWAParams

__all__ = ["DWAParams", "DWAPlanner", "Params", "name"]
