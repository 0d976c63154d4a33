"""A user's planner, as a plugin would be written: drive straight at a set speed unless blocked."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from dwatune.params import param
from dwatune.planners.base import PlannerConfig
from dwatune.planners.description import DynamicWindow, VelocitySpace, WindowDescription
from dwatune.types import Cost, Decision, DecisionStatus, PlannerInput


@dataclass(frozen=True, slots=True)
class StraightParams:
    """StraightPlannerROS: drive forward at ``speed`` while the cell ``lookahead`` ahead is free."""

    NAMESPACE: ClassVar[str] = "StraightPlannerROS"
    IGNORED: ClassVar[frozenset[str]] = frozenset()

    speed: float = param(0.3, unit="m/s")
    lookahead: float = param(0.5, unit="m")
    accel: float = param(0.5, unit="m/s^2", note="how fast it may change speed (its window)")


class StraightPlanner:
    """Commands ``speed`` ahead, or nothing when the look-ahead cell is lethal; counts its ticks."""

    name: ClassVar[str] = "straight"
    Params: ClassVar[type[Any]] = StraightParams

    def __init__(self, config: PlannerConfig[StraightParams]) -> None:
        self.config = config
        self.ticks = 0

    def plan(self, inp: PlannerInput) -> Decision:
        self.ticks += 1
        p = self.config.params
        x, y, yaw = inp.pose
        cell = inp.costmap.world_to_cell(
            x + p.lookahead * np.cos(yaw), y + p.lookahead * np.sin(yaw)
        )
        blocked = cell is None or inp.costmap.data[cell[1], cell[0]] >= Cost.INSCRIBED
        if blocked:
            return Decision(np.zeros(3), DecisionStatus.NO_VALID_TRAJECTORY, "straight")
        return Decision(np.array([p.speed, 0.0, 0.0]), DecisionStatus.OK, "straight", cost=0.0)

    def get_state(self) -> dict[str, Any]:
        return {"ticks": self.ticks}

    def set_state(self, state: dict[str, Any]) -> None:
        self.ticks = int(state["ticks"])

    def describe(
        self, inp: PlannerInput | None = None, decision: Decision | None = None
    ) -> WindowDescription:
        """Its velocity sets, as a plugin describes them with plain floats: speeds 0 to
        ``speed`` straight ahead, a window of ``accel`` over one control period."""
        p = self.config.params
        space = VelocitySpace(lo=(0.0, 0.0, 0.0), hi=(p.speed, 0.0, 0.0))
        window = None
        if inp is not None:
            centre = (float(inp.velocity[0]), float(inp.velocity[1]), float(inp.velocity[2]))
            window = DynamicWindow(centre, (p.accel, 0.0, 0.0), self.config.sim_period, "h")
        no_vy = "StraightPlannerROS drives straight: it commands no vy"
        return WindowDescription(space, "vx-omega", no_vy, window, braking=(p.accel, 0.0, 0.0))
