"""OscillationCostFunction: forbid reversing a motion until the robot has moved on (planners.md 3).

Flags follow the chosen trajectory's velocity: a sign flip in x sets ``forward_pos_only`` or
``forward_neg_only``; the y and theta flags change only when |vx| <= min_vel_trans. Setting an
"only" flag records the position. While any "only" flag is set, every update after a legal
trajectory clears all flags once the robot is more than ``reset_dist`` from the recorded
position or its heading differs by more than ``reset_angle`` (not wrapped). A sample that
contradicts a set "only" flag costs -5. Positions are float32, as the original stores them.
"""

from __future__ import annotations

from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dwatune.planners.dwa.critics.base import Batch, Critic, Tick
from dwatune.planners.dwa.generator import F32
from dwatune.planners.dwa.params import DWAParams
from dwatune.types import F64

REJECTED = -5.0

_FLAGS = (
    "forward_pos",
    "forward_neg",
    "forward_pos_only",
    "forward_neg_only",
    "strafing_pos",
    "strafing_neg",
    "strafe_pos_only",
    "strafe_neg_only",
    "rotating_pos",
    "rotating_neg",
    "rot_pos_only",
    "rot_neg_only",
)

ONLY_FLAGS = (
    "forward_pos_only",
    "forward_neg_only",
    "strafe_pos_only",
    "strafe_neg_only",
    "rot_pos_only",
    "rot_neg_only",
)
"""The flags that forbid a sign: x below 0, above 0, y below, above, w below, above."""


class OscillationCritic(Critic):
    """The oscillation flags and the position where the last "only" flag was set (scale 1)."""

    name = "oscillation"
    rejections = MappingProxyType({REJECTED: "oscillation"})

    def __init__(self, params: DWAParams) -> None:
        super().__init__(params)
        self.reset_dist = params.oscillation_reset_dist
        self.reset_angle = params.oscillation_reset_angle
        self.flags: dict[str, bool] = dict.fromkeys(_FLAGS, False)
        self.prev_pos = np.zeros(3, dtype=np.float32)

    def reset(self) -> None:
        """Clear every flag (the position is kept, as the original keeps it)."""
        self.flags = dict.fromkeys(_FLAGS, False)

    def restricted(self) -> bool:
        """Return whether any "only" flag is set."""
        return any(self.flags[k] for k in _FLAGS if k.endswith("_only"))

    def score(self, batch: Batch, alive: NDArray[np.bool_]) -> F64:
        """Return :meth:`costs` of the batch's commands."""
        return self.costs(batch.rollouts.commands)

    def costs(self, commands: F32) -> F64:
        """Return -5 for each velocity (N, 3) a set "only" flag forbids, else 0."""
        c = commands.astype(np.float64)
        f = self.flags
        bad = (
            (f["forward_pos_only"] & (c[:, 0] < 0.0))
            | (f["forward_neg_only"] & (c[:, 0] > 0.0))
            | (f["strafe_pos_only"] & (c[:, 1] < 0.0))
            | (f["strafe_neg_only"] & (c[:, 1] > 0.0))
            | (f["rot_pos_only"] & (c[:, 2] < 0.0))
            | (f["rot_neg_only"] & (c[:, 2] > 0.0))
        )
        return np.where(bad, REJECTED, 0.0)

    def _flip(self, value: float, pos: str, neg: str, pos_only: str, neg_only: str) -> bool:
        f = self.flags
        flag_set = False
        if value < 0.0:
            if f[pos]:
                f[neg_only] = True
                flag_set = True
            f[pos], f[neg] = False, True
        if value > 0.0:
            if f[neg]:
                f[pos_only] = True
                flag_set = True
            f[neg], f[pos] = False, True
        return flag_set

    def update(self, pos: F32, command: F32, min_vel_trans: float) -> None:
        """Update the flags after a legal trajectory commanding ``command`` from ``pos``."""
        vx, vy, w = (float(v) for v in command)
        flag_set = self._flip(
            vx, "forward_pos", "forward_neg", "forward_pos_only", "forward_neg_only"
        )
        if abs(vx) <= min_vel_trans:
            flag_set |= self._flip(
                vy, "strafing_pos", "strafing_neg", "strafe_pos_only", "strafe_neg_only"
            )
            flag_set |= self._flip(
                w, "rotating_pos", "rotating_neg", "rot_pos_only", "rot_neg_only"
            )
        if flag_set:
            self.prev_pos = pos.astype(np.float32).copy()
        if self.restricted():
            # float32 differences, as Eigen::Vector3f subtraction gives
            dx, dy, dth = (float(d) for d in pos.astype(np.float32) - self.prev_pos)
            if dx * dx + dy * dy > self.reset_dist * self.reset_dist or abs(dth) > self.reset_angle:
                self.reset()

    def debrief(self, tick: Tick, command: F32) -> None:
        """Update the flags with the chosen ``command`` from the cycle's pose."""
        self.update(tick.pose, command, tick.params.min_vel_trans)

    def get_state(self) -> dict[str, Any]:
        """Return the flags and the recorded position as JSON values."""
        return {"flags": dict(self.flags), "prev_pos": [float(v) for v in self.prev_pos]}

    def set_state(self, state: dict[str, Any] | None) -> None:
        """Restore what :meth:`get_state` returned (None or missing keys: cleared, at 0)."""
        state = state or {}
        flags = state.get("flags", {})
        self.flags = {k: bool(flags.get(k, False)) for k in _FLAGS}
        self.prev_pos = np.asarray(state.get("prev_pos", [0.0, 0.0, 0.0]), dtype=np.float32)
