"""A plugin that stops part-way, to test that a long replay keeps what it had finished."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from dwatune.errors import PlannerError
from dwatune.params import param
from dwatune.planners.base import PlannerConfig
from dwatune.types import Decision, DecisionStatus, PlannerInput


@dataclass(frozen=True, slots=True)
class FailingParams:
    """FailingPlannerROS: fail on tick ``fail_at`` (0-based) with ``how``."""

    NAMESPACE: ClassVar[str] = "FailingPlannerROS"
    IGNORED: ClassVar[frozenset[str]] = frozenset()

    fail_at: int = param(10)
    how: str = param("interrupt", note="'interrupt' (Ctrl-C) or 'error' (bad data)")


class FailingPlanner:
    """Commands 0.1 m/s, then raises KeyboardInterrupt or a PlannerError at tick ``fail_at``."""

    name: ClassVar[str] = "failing"
    Params: ClassVar[type[Any]] = FailingParams

    def __init__(self, config: PlannerConfig[FailingParams]) -> None:
        self.params = config.params
        self.ticks = 0

    def plan(self, inp: PlannerInput) -> Decision:
        if self.ticks == self.params.fail_at:
            if self.params.how == "interrupt":
                raise KeyboardInterrupt
            msg = f"tick {self.ticks}: the planner met bad data"
            raise PlannerError(msg)
        self.ticks += 1
        return Decision(np.array([0.1, 0.0, 0.0]), DecisionStatus.OK, "failing", cost=0.0)

    def get_state(self) -> dict[str, Any]:
        return {"ticks": self.ticks}

    def set_state(self, state: dict[str, Any]) -> None:
        self.ticks = int(state["ticks"])
