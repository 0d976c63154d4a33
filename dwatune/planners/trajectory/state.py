"""TrajectoryPlanner's state between cycles: oscillation flags, escape mode, goal approach."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, fields
from typing import Any, Protocol

from dwatune.errors import PlannerError
from dwatune.planners.trajectory.candidates import shortest_angular_distance
from dwatune.types import F64

_FLAGS = (
    "rotating_left",
    "rotating_right",
    "strafe_left",
    "strafe_right",
    "stuck_left",
    "stuck_right",
    "stuck_left_strafe",
    "stuck_right_strafe",
)


class ResetParams(Protocol):
    """The parameters that end the oscillation flags and escape mode (TrajectoryPlanner's)."""

    @property
    def oscillation_reset_dist(self) -> float: ...
    @property
    def escape_reset_dist(self) -> float: ...
    @property
    def escape_reset_theta(self) -> float: ...


@dataclass(slots=True)
class TPState:
    """The original's members that outlive a cycle (a fresh planner starts at the origin)."""

    rotating_left: bool = False
    rotating_right: bool = False
    strafe_left: bool = False
    strafe_right: bool = False
    stuck_left: bool = False
    stuck_right: bool = False
    stuck_left_strafe: bool = False
    stuck_right_strafe: bool = False
    prev_x: float = 0.0
    prev_y: float = 0.0
    escaping: bool = False
    escape_x: float = 0.0
    escape_y: float = 0.0
    escape_theta: float = 0.0
    xy_latch: bool = False
    rotating_to_goal: bool = False

    def to_dict(self) -> dict[str, Any]:
        """Return the state as JSON values."""
        return asdict(self)

    @classmethod
    def from_dict(cls, state: dict[str, Any]) -> TPState:
        """Build the state from :meth:`to_dict` output; unknown keys are an error."""
        names = {f.name for f in fields(cls)}
        unknown = sorted(set(state) - names)
        if unknown:
            msg = f"trajectory planner state has unknown keys: {', '.join(unknown)}"
            raise PlannerError(msg)
        out = cls()
        for f in fields(cls):
            if f.name in state:
                value = state[f.name]
                setattr(out, f.name, bool(value) if f.type == "bool" else float(value))
        return out

    def _resets(self, p: ResetParams, x: float, y: float, th: float) -> None:
        if math.hypot(x - self.prev_x, y - self.prev_y) > p.oscillation_reset_dist:
            for name in _FLAGS:
                setattr(self, name, False)

    def _escape_reset(self, p: ResetParams, x: float, y: float, th: float) -> None:
        far = math.hypot(x - self.escape_x, y - self.escape_y) > p.escape_reset_dist
        turned = abs(shortest_angular_distance(self.escape_theta, th)) > p.escape_reset_theta
        if far or turned:
            self.escaping = False

    def after_sampling(
        self, p: ResetParams, best: F64, x: float, y: float, th: float, swapped: bool
    ) -> None:
        """Update the flags after a legal result of (A)-(C), or of (D) when ``swapped``.

        In (D) the original sets the opposite rotating/strafe flag to the one it checks.
        """
        vx, vy, w = float(best[0]), float(best[1]), float(best[2])
        if not vx > 0:
            if w < 0:
                if self.rotating_right:
                    self.stuck_right = True
                if swapped:
                    self.rotating_left = True
                else:
                    self.rotating_right = True
            elif w > 0:
                if self.rotating_left:
                    self.stuck_left = True
                if swapped:
                    self.rotating_right = True
                else:
                    self.rotating_left = True
            elif vy > 0:
                if self.strafe_right:
                    self.stuck_right_strafe = True
                if swapped:
                    self.strafe_left = True
                else:
                    self.strafe_right = True
            elif vy < 0:
                if self.strafe_left:
                    self.stuck_left_strafe = True
                if swapped:
                    self.strafe_right = True
                else:
                    self.strafe_left = True
            self.prev_x = x
            self.prev_y = y
        self._resets(p, x, y, th)
        self._escape_reset(p, x, y, th)

    def after_escape(self, p: ResetParams, x: float, y: float, th: float, cost: float) -> float:
        """Update the state after the escape sample; return its cost (-1 becomes +1)."""
        self._resets(p, x, y, th)
        if not self.escaping and cost > -2.0:
            self.escape_x = x
            self.escape_y = y
            self.escape_theta = th
            self.escaping = True
        self._escape_reset(p, x, y, th)
        return 1.0 if cost == -1.0 else cost
