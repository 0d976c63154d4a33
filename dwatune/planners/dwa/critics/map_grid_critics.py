"""DWAPlanner's four map-grid critics: goal_front, alignment, path and goal (planners.md 4).

Each reads a distance grid along the trajectory (:mod:`.map_grid`). The four grids come from one
lazy search prepared once per cycle, and the four reads from one walk over the samples alive
at the first of them to score (a superset of those alive at the others), both shared through
the cycle's and the batch's ``shared``. Their scales are the profile's biases times the
costmap's resolution, as the original scales them (``profile show`` says so).

The grids of the last prepare() are kept until the next: the stop-rotate checks, which the
original runs without preparing, read them. They are not part of the planner's state; after
set_state() they are those of critics never prepared (every cell DBL_MAX) until the next
sampling cycle.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dwatune.planners.dwa.critics.base import Batch, Critic, Tick
from dwatune.planners.dwa.critics.map_grid import (
    OBSTACLE,
    OFF_MAP,
    UNREACHABLE,
    dwa_map_grid_costs,
)
from dwatune.planners.dwa.params import DWAParams
from dwatune.planners.shared.bfs import LazyGrids
from dwatune.planners.shared.grids import densify_plan, path_seeds
from dwatune.types import F64, Costmap

DBL_MAX = float(np.finfo(np.float64).max)
"""What a MapGrid cell holds before its first prepare() (MapCell's initial target_dist)."""

_GRIDS = "dwa.map_grids"
_WALK = "dwa.map_grid_walk"


@dataclass(frozen=True, slots=True)
class Grids:
    """The four map-grid critics' grids as their last prepare() left them.

    Critic c of (goal_front, alignment, path, goal) reads search ``rows[c]`` of ``searches``,
    each searched only as far as the reads need; ``goal_front`` and ``goal`` are local-goal
    grids, ``alignment`` and ``path`` path grids (often one search: same plan, same costmap).
    """

    searches: LazyGrids
    rows: tuple[int, int, int, int]

    @property
    def shape(self) -> tuple[int, int]:
        """The costmap's shape the grids were prepared for."""
        return self.searches.shape

    @classmethod
    def fresh(cls, shape: tuple[int, int]) -> Grids:
        """Return the grids of critics never prepared: every cell DBL_MAX (no failure)."""
        return cls(LazyGrids.complete([np.full(shape, DBL_MAX)]), (0, 0, 0, 0))

    @classmethod
    def prepare(cls, tick: Tick) -> Grids:
        """Each map-grid critic's prepare(): reset and seed its grid for the cycle's costmap."""
        costmap: Costmap = tick.costmap
        res = costmap.resolution
        local = tick.local_plan
        path = path_seeds(costmap, densify_plan(local, res))
        front = path_seeds(costmap, densify_plan(tick.front_plan, res))[-1:]
        seeds = [path, path[-1:], front]
        targets = tick.alignment_targets
        alignment = 0
        if targets is not local:
            aligned = densify_plan(targets if targets is not None else np.zeros((0, 3)), res)
            seeds.append(path_seeds(costmap, aligned))
            alignment = 3
        # seeds: path, goal, goal_front (the last path cell of each plan), alignment
        return cls(LazyGrids.search(costmap.data >= 253, seeds), (2, alignment, 0, 1))


class MapGridCritic(Critic):
    """One column of the shared walk; ``column`` in (goal_front, alignment, path, goal)."""

    column = 0
    bias = "path_distance_bias"

    def __init__(self, params: DWAParams) -> None:
        super().__init__(params)
        self.grids: Grids | None = None

    def scale(self, tick: Tick) -> float:
        """Return the costmap's resolution times the profile's bias."""
        return tick.costmap.resolution * float(getattr(tick.params, self.bias))

    def prepare(self, tick: Tick) -> None:
        """Take the cycle's grids, searching them first if no other map-grid critic did."""
        grids = tick.shared.get(_GRIDS)
        if grids is None:
            grids = tick.shared[_GRIDS] = Grids.prepare(tick)
        self.grids = grids

    def score(self, batch: Batch, alive: NDArray[np.bool_]) -> F64:
        """Return this critic's column of the batch's walk (walking first if none did)."""
        walk = batch.shared.get(_WALK)
        if walk is None:
            shape = batch.tick.costmap.data.shape
            grids = self.grids
            if grids is None or grids.shape != shape:
                grids = Grids.fresh(shape)
            fpd = batch.tick.params.forward_point_distance
            walk = dwa_map_grid_costs(
                batch.tick.costmap, grids.searches, grids.rows, batch.rollouts, alive, fpd
            )
            batch.shared[_WALK] = walk
        column: F64 = walk[:, self.column]
        return column

    def set_state(self, state: dict[str, Any] | None) -> None:
        """Forget the grids: a restored planner's are those of critics never prepared."""
        self.grids = None


_FAILURES = MappingProxyType({OFF_MAP: "off_map", OBSTACLE: "no_path", UNREACHABLE: "no_path"})


class GoalFrontCritic(MapGridCritic):
    """The local-goal grid of the plan ending ahead, read at the pose ahead (no failure stop)."""

    name = "goal_front"
    scale_param = bias = "goal_distance_bias"
    column = 0
    rejections = MappingProxyType({OFF_MAP: "off_map"})


class AlignmentCritic(MapGridCritic):
    """The path grid of the alignment targets read at the pose ahead; scale 0 near the goal."""

    name = "alignment"
    scale_param = bias = "path_distance_bias"
    column = 1
    rejections = MappingProxyType({OFF_MAP: "off_map"})

    def scale(self, tick: Tick) -> float:
        """Return the path scale while far from the goal, else 0 (the critic is skipped)."""
        return super().scale(tick) if tick.far else 0.0


class PathCritic(MapGridCritic):
    """The path grid along the trajectory, stopping on obstacle and unreachable cells."""

    name = "path"
    scale_param = bias = "path_distance_bias"
    column = 2
    rejections = _FAILURES


class GoalCritic(MapGridCritic):
    """The local-goal grid along the trajectory, stopping on obstacle and unreachable cells."""

    name = "goal"
    scale_param = bias = "goal_distance_bias"
    column = 3
    rejections = _FAILURES
