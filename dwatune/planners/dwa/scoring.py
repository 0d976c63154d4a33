"""SimpleScoredSamplingPlanner over arrays: every critic scores every sample still alive.

The original scores one trajectory at a time: critics in order, a scale of 0 skips the critic,
a negative cost rejects the trajectory with that code, else ``J += scale * cost``; it stops
early once ``J`` exceeds the best so far, and keeps the first trajectory of the lowest
``J >= 0`` (strict ``<``). Here each critic runs over all samples the earlier critics accepted,
and the totals are summed in the same order with the same double operations, so every total
equals the original's complete cost bit for bit and the choice (first index of the minimum)
is the original's. The early stop only ever skipped terms of samples that could not win, so
the totals reported here are complete where the original's would have been partial.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dwatune.footprint import Footprint
from dwatune.planners.bfs import LazyGrids
from dwatune.planners.dwa.critics import (
    CRITICS,
    OscillationCritic,
    obstacle_costs,
    twirling_costs,
)
from dwatune.planners.dwa.critics.map_grid import dwa_map_grid_costs
from dwatune.planners.dwa.generator import Rollouts
from dwatune.planners.params import DWAParams
from dwatune.types import F64, Costmap, SampleStatus

DBL_MAX = float(np.finfo(np.float64).max)
"""What a MapGrid cell holds before its first prepare() (MapCell's initial target_dist)."""

_STATUS_OF_CODE = np.array(
    [
        SampleStatus.KEPT,  # unused: 0 and -1 are no critic's codes
        SampleStatus.KEPT,
        SampleStatus.NO_PATH,  # -2 unreachable
        SampleStatus.NO_PATH,  # -3 obstacle
        SampleStatus.OFF_MAP,  # -4
        SampleStatus.OSCILLATION,  # -5
        SampleStatus.COLLISION,  # -6 footprint
        SampleStatus.COLLISION,  # -7 centre off the map
    ],
    dtype=np.int8,
)
"""The status of each rejecting code, indexed by -code."""

_MAP_GRID_COLUMN = {"goal_front": 0, "alignment": 1, "path": 2, "goal": 3}
"""Each map-grid critic's column in :func:`dwa_map_grid_costs`."""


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


@dataclass(frozen=True, slots=True)
class Scales:
    """Each critic's scale for one cycle, in :data:`CRITICS` order."""

    oscillation: float
    obstacle: float
    goal_front: float
    alignment: float
    path: float
    goal: float
    twirling: float

    def as_array(self) -> F64:
        """Return the scales as a (7,) array in critic order."""
        return np.array([getattr(self, name) for name in CRITICS], dtype=np.float64)


@dataclass(frozen=True, slots=True)
class Scored:
    """Per-sample outcome: raw critic values (NaN where a critic did not run), totals, status."""

    terms: F64
    total: F64
    status: NDArray[np.int8]

    def best(self) -> int:
        """Return the index of the first sample of the lowest total among the kept ones, or -1."""
        kept = np.flatnonzero(self.status == SampleStatus.KEPT)
        if kept.size == 0:
            return -1
        return int(kept[int(np.argmin(self.total[kept]))])


def score_samples(
    params: DWAParams,
    costmap: Costmap,
    footprint: Footprint,
    rollouts: Rollouts,
    status: NDArray[np.int8],
    grids: Grids,
    scales: Scales,
    oscillation: OscillationCritic,
) -> Scored:
    """Run the critics in order over the samples whose ``status`` is KEPT (with rollouts).

    Returns the raw values, the totals (the rejecting code for a rejected sample, NaN for one
    never scored) and the statuses after the critics.
    """
    n = status.shape[0]
    status = status.copy()
    alive = status == SampleStatus.KEPT
    terms = np.full((n, len(CRITICS)), np.nan)
    total = np.where(alive, 0.0, np.nan)
    fpd = params.forward_point_distance
    map_grid: F64 | None = None
    for c, name in enumerate(CRITICS):
        scale = getattr(scales, name)
        if scale == 0.0 or not alive.any():
            continue
        if name == "oscillation":
            raw = oscillation.costs(rollouts.commands)
        elif name == "obstacle":
            raw = obstacle_costs(
                costmap,
                footprint,
                rollouts,
                alive,
                params.scaling_speed,
                params.max_vel_trans,
                params.max_scaling_factor,
                params.sum_scores,
            )
        elif name == "twirling":
            raw = twirling_costs(rollouts.commands)
        else:
            if map_grid is None:
                # the four map-grid critics in one walk, over the samples alive at the first
                # of them (a superset of those alive at the others)
                map_grid = dwa_map_grid_costs(
                    costmap, grids.searches, grids.rows, rollouts, alive, fpd
                )
            raw = map_grid[:, _MAP_GRID_COLUMN[name]]
        raw = np.where(alive, raw, np.nan)
        terms[:, c] = raw
        rejected = raw < 0.0
        if rejected.any():
            codes = raw[rejected]
            status[rejected] = _STATUS_OF_CODE[(-codes).astype(np.int64)]
            total[rejected] = codes
            alive &= ~rejected
        # the original multiplies only non-zero costs; J += cost in critic order (a grid never
        # prepared scores DBL_MAX, whose product overflows to inf as the original's does)
        with np.errstate(over="ignore"):
            scaled = np.where(raw != 0.0, raw * scale, raw)
        np.add(total, scaled, out=total, where=alive)
    return Scored(terms, total, status)
