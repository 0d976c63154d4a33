"""The ``revisited-dwa`` planner: the design chapter's holonomic DWA (planners.md section 6).

The planner and its search (:mod:`.planner`), the goal grid along the plan (:mod:`.goal`), the
tick's limits and half-ellipses (:mod:`.window`), the 3-D search kernel (:mod:`.search`), the
parameters (:mod:`.params`) and the description for ``plot-window`` (:mod:`.describe`). The
planner is imported on first use, so that the parameters can be read without it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from dwatune.planners.revisited_dwa.params import RevisitedParams

if TYPE_CHECKING:
    from dwatune.planners.revisited_dwa.planner import RevisitedDWAPlanner

__all__ = ["RevisitedDWAPlanner", "RevisitedParams"]


def __getattr__(name: str) -> Any:
    if name == "RevisitedDWAPlanner":
        from dwatune.planners.revisited_dwa.planner import RevisitedDWAPlanner

        return RevisitedDWAPlanner
    msg = f"module {__name__!r} has no attribute {name!r}"
    raise AttributeError(msg)
