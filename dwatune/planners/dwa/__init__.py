"""The ``dwa`` planner: dwa_local_planner's DWAPlanner on base_local_planner's generic parts.

SimpleTrajectoryGenerator (:mod:`.generator`), SimpleScoredSamplingPlanner (:mod:`.scoring`),
the critics (:mod:`.critics`), the latched stop-rotate controller (:mod:`.goal`), the cycle
(:mod:`.planner`) and the parameters (:mod:`.params`), reproducing the C++ decisions
(planners.md sections 3 and 4). The planner is imported on first use, so that the parameters
can be read without it (``profile show``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from dwatune.planners.dwa.params import DWAParams

if TYPE_CHECKING:
    from dwatune.planners.dwa.planner import DWAPlanner

name = "dwa"
Params = DWAParams

__all__ = ["DWAParams", "DWAPlanner", "Params", "name"]


def __getattr__(attr: str) -> Any:
    if attr == "DWAPlanner":
        from dwatune.planners.dwa.planner import DWAPlanner

        return DWAPlanner
    msg = f"module {__name__!r} has no attribute {attr!r}"
    raise AttributeError(msg)
