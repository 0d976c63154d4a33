"""The critic protocol of ``dwa``: Nav2 DWB's TrajectoryCritic, scoring a batch of samples at once.

A critic has a ``name`` (its cost term and, by default, its rejection reason), a ``scale`` read
from the profile (``scale_param`` names the ROS parameter), and a lifecycle per cycle:
``scale`` every cycle, ``prepare`` before the sampling (not before the stop-rotate checks, as the
original prepares its critics only in findBestPath), ``score`` once per batch of samples, and
``debrief`` with the chosen command. ``reset`` is called when a new plan is set and before a
single velocity is checked (DWAPlanner::checkTrajectory). A critic with state between cycles
returns it from ``get_state`` as JSON values; ``set_state`` receives it back (None: fresh).

``score`` returns one raw cost per sample (read only where ``alive``): >= 0 is a cost, which
the planner multiplies by the scale and sums in critic order; < 0 rejects the sample. The
reason a rejection is tallied under is ``rejections[cost]``: a critic that lists its rejecting
costs may reject with no others (an empty list: it never rejects); one with ``rejections`` None
rejects with any negative cost, under its own name.

Adding a critic: a class with these members (subclass :class:`Critic` for the defaults) in its
own module, constructed from the profile's :class:`DWAParams`, and one entry in
:data:`dwatune.planners.dwa.critics.DWA_CRITICS` (or a planner built with ``critics=``).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np
from numpy.typing import NDArray

from dwatune.footprint import Footprint
from dwatune.planners.dwa.generator import F32, Rollouts
from dwatune.planners.dwa.params import DWAParams
from dwatune.types import F64, Costmap


@dataclass(frozen=True, slots=True)
class Tick:
    """What the critics may read in one cycle: updatePlanAndLocalCosts' outcome.

    ``pose`` and ``velocity`` are float32 ``[x, y, yaw]`` and ``[vx, vy, w]`` as the search
    sees them; ``local_plan`` is the pruned plan window, ``front_plan`` the same with its last
    point moved ``forward_point_distance`` along the bearing from the robot to the goal;
    ``alignment_targets`` the plan the alignment critic follows (the local plan while far from
    the goal, else the last one it had; None before any); ``far`` whether the robot is farther
    than ``forward_point_distance`` (with cheat_factor) from the goal. ``shared`` holds work
    several critics share within the cycle (the map-grid searches), keyed by its owner.
    """

    params: DWAParams
    costmap: Costmap
    footprint: Footprint
    pose: F32
    velocity: F32
    local_plan: F64
    front_plan: F64
    alignment_targets: F64 | None
    far: bool
    shared: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True, slots=True)
class Batch:
    """The samples scored together: their ``rollouts`` in ``tick``; ``shared`` as Tick's."""

    tick: Tick
    rollouts: Rollouts
    shared: dict[str, Any] = field(default_factory=dict)


class CriticLike(Protocol):
    """What :func:`dwatune.planners.dwa.scoring.score_samples` and the planner call."""

    @property
    def name(self) -> str:
        """The critic's cost term and its own rejection reason."""

    @property
    def scale_param(self) -> str | None:
        """The ROS parameter its scale comes from (None: a fixed scale)."""

    @property
    def rejections(self) -> Mapping[float, str] | None:
        """Each rejecting cost's reason; None: any negative cost, under :attr:`name`."""

    def scale(self, tick: Tick) -> float:
        """Return this cycle's scale (0 skips the critic)."""

    def prepare(self, tick: Tick) -> None:
        """Get ready to score this cycle's samples (called only before the sampling)."""

    def score(self, batch: Batch, alive: NDArray[np.bool_]) -> F64:
        """Return each sample's raw cost (N,), < 0 rejecting; only ``alive`` entries are read."""

    def debrief(self, tick: Tick, command: F32) -> None:
        """Take note of the chosen sample's ``command`` (N, 3 float32 row)."""

    def reset(self) -> None:
        """Forget what belongs to the last plan (a new plan, or a single velocity's check)."""

    def get_state(self) -> dict[str, Any] | None:
        """Return the state kept between cycles as JSON values, or None without one."""

    def set_state(self, state: dict[str, Any] | None) -> None:
        """Restore what :meth:`get_state` returned (None: a fresh critic's state)."""


CriticFactory = Callable[[DWAParams], CriticLike]
"""What the critic list holds: a critic built from the profile's parameters (its class)."""


class Critic:
    """Defaults for a critic: scale from ``scale_param``, no preparation, no state."""

    name: str = ""
    scale_param: str | None = None
    rejections: Mapping[float, str] | None = None

    def __init__(self, params: DWAParams) -> None:
        self.params = params

    def scale(self, tick: Tick) -> float:
        """Return the profile's ``scale_param`` (1 without one)."""
        if self.scale_param is None:
            return 1.0
        return float(getattr(tick.params, self.scale_param))

    def prepare(self, tick: Tick) -> None:
        """Nothing to prepare."""

    def score(self, batch: Batch, alive: NDArray[np.bool_]) -> F64:
        """Return each sample's raw cost; a subclass must say how."""
        raise NotImplementedError

    def debrief(self, tick: Tick, command: F32) -> None:
        """Nothing to note."""

    def reset(self) -> None:
        """Nothing to forget."""

    def get_state(self) -> dict[str, Any] | None:
        """No state between cycles."""
        return None

    def set_state(self, state: dict[str, Any] | None) -> None:
        """No state to restore."""
