"""The ``eband`` planner: eband_local_planner's elastic band and its controllers (planners.md 5).

The cycle (:mod:`.planner`), the band (:mod:`.band`), the differential and holonomic controllers
(:mod:`.controller`, :mod:`.holonomic`), the parameters (:mod:`.params`) and the description for
``plot-window`` (:mod:`.describe`). The planner is imported on first use, so that the parameters
can be read without it (``profile show``).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

from dwatune.planners.eband.params import EBandParams

if TYPE_CHECKING:
    from dwatune.planners.eband.planner import EBandPlanner, plan_window

__all__ = ["EBandParams", "EBandPlanner", "plan_window"]


def __getattr__(name: str) -> Any:
    if name in ("EBandPlanner", "plan_window"):
        from dwatune.planners.eband import planner

        return getattr(planner, name)
    msg = f"module {__name__!r} has no attribute {name!r}"
    raise AttributeError(msg)
