"""What TrajectoryPlanner's rollout kernels read and write, as named tuples numba takes whole.

:class:`RolloutMap` is the tick's map (costmap, footprint, block maxima, distance grids, plan)
and :class:`SearchMap` the same with grids searched on demand (TrajectoryPlanner's),
:class:`RolloutConfig` the cycle's constants (accelerations, simulation steps, cost weights,
goal) and :class:`SearchBuffers` a search's per-sample outputs; they are passed to the kernels
of :mod:`.rollout` and :mod:`.search` and to revisited DWA's search in place of long positional
lists. Build them with :func:`rollout_map` and :func:`rollout_config`, which fix every field's
type (a field of another type would compile the kernels again).
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

import numpy as np
from numpy.typing import NDArray

from dwatune.planners.shared.bfs import LazyGrids
from dwatune.types import F64, Costmap


class RolloutMap(NamedTuple):
    """The tick's map: costmap cells ``data[my, mx]`` with its resolution and origin, the
    footprint's vertices ``(fx, fy)`` (robot frame), ``block_max`` (:func:`~dwatune.planners.
    shared.raster.block_max` of ``data`` for some shift, read back from the shapes), the path
    and goal distance grids (``data``'s shape) and the plan's points ``plan_xy`` (K, 2)."""

    data: NDArray[np.uint8]
    resolution: float
    origin_x: float
    origin_y: float
    fx: F64
    fy: F64
    block_max: NDArray[np.uint8]
    path_grid: F64
    goal_grid: F64
    plan_xy: F64


class SearchMap(NamedTuple):
    """:class:`RolloutMap` with the path (0) and goal (1) grids as two
    :class:`~dwatune.planners.shared.bfs.LazyGrids` searches (``dist``, ``flags``, ``queue``,
    ``state``: complete, or run as far as reads need): the map TrajectoryPlanner's kernels
    read."""

    data: NDArray[np.uint8]
    resolution: float
    origin_x: float
    origin_y: float
    fx: F64
    fy: F64
    block_max: NDArray[np.uint8]
    dist: F64
    flags: NDArray[np.uint8]
    queue: NDArray[np.int64]
    state: NDArray[np.int64]
    plan_xy: F64


def search_map(m: RolloutMap) -> SearchMap:
    """``m`` with its complete grids as searches with nothing left to search."""
    grids = LazyGrids.complete([m.path_grid, m.goal_grid])
    return SearchMap(
        m.data, m.resolution, m.origin_x, m.origin_y, m.fx, m.fy, m.block_max, grids.dist,
        grids.flags, grids.queue, grids.state, m.plan_xy,
    )  # fmt: skip


class RolloutConfig(NamedTuple):
    """generateTrajectory's constants for one cycle.

    ``path_distance_bias`` and ``goal_distance_bias`` are already scaled (by the resolution with
    meter_scoring); ``impossible_cost`` is the grids' cell count, the distance of a cell with no
    path; ``goal_x``, ``goal_y`` the local goal (simple_attractor's target).
    """

    acc_x: float
    acc_y: float
    acc_theta: float
    sim_time: float
    sim_granularity: float
    angular_sim_granularity: float
    heading_scoring_timestep: float
    path_distance_bias: float
    goal_distance_bias: float
    occdist_scale: float
    impossible_cost: float
    goal_x: float
    goal_y: float
    heading_scoring: bool
    simple_attractor: bool


class SearchBuffers(NamedTuple):
    """What a search over N samples writes: sample i's rollout in ``buf`` from row
    ``offsets[i]`` (all offsets 0 keep only the best, copied to ``best_traj``), and per sample
    its ``status`` (:class:`~dwatune.types.SampleStatus` values), ``total`` cost, cost ``terms``
    (N, 4) and the poses ``npts`` stored."""

    offsets: NDArray[np.int64]
    buf: F64
    status: NDArray[np.int8]
    total: F64
    terms: F64
    npts: NDArray[np.int64]
    best_traj: F64


class RolloutParams(Protocol):
    """The parameters :func:`rollout_config` reads (TrajectoryPlanner's names)."""

    @property
    def acc_lim_x(self) -> float: ...
    @property
    def acc_lim_y(self) -> float: ...
    @property
    def acc_lim_theta(self) -> float: ...
    @property
    def sim_time(self) -> float: ...
    @property
    def sim_granularity(self) -> float: ...
    @property
    def angular_sim_granularity(self) -> float: ...
    @property
    def heading_scoring_timestep(self) -> float: ...
    @property
    def path_distance_bias(self) -> float: ...
    @property
    def goal_distance_bias(self) -> float: ...
    @property
    def occdist_scale(self) -> float: ...
    @property
    def meter_scoring(self) -> bool: ...
    @property
    def heading_scoring(self) -> bool: ...
    @property
    def simple_attractor(self) -> bool: ...


def rollout_config(p: RolloutParams, costmap: Costmap, plan: F64) -> RolloutConfig:
    """The cycle's constants from the parameters ``p``, the costmap and the local plan (K, 3)."""
    if plan.ndim != 2 or plan.shape[0] == 0 or plan.shape[1] < 2:
        msg = f"plan must be (K, 3) with K >= 1, got {plan.shape}"
        raise ValueError(msg)
    scale = costmap.resolution if p.meter_scoring else 1.0
    return RolloutConfig(
        acc_x=float(p.acc_lim_x),
        acc_y=float(p.acc_lim_y),
        acc_theta=float(p.acc_lim_theta),
        sim_time=float(p.sim_time),
        sim_granularity=float(p.sim_granularity),
        angular_sim_granularity=float(p.angular_sim_granularity),
        heading_scoring_timestep=float(p.heading_scoring_timestep),
        path_distance_bias=float(p.path_distance_bias * scale),
        goal_distance_bias=float(p.goal_distance_bias * scale),
        occdist_scale=float(p.occdist_scale),
        impossible_cost=float(costmap.size_x * costmap.size_y),
        goal_x=float(plan[-1, 0]),
        goal_y=float(plan[-1, 1]),
        heading_scoring=bool(p.heading_scoring),
        simple_attractor=bool(p.simple_attractor),
    )


def rollout_map(
    costmap: Costmap,
    footprint: F64,
    block_max: NDArray[np.uint8],
    path_grid: F64,
    goal_grid: F64,
    plan: F64,
) -> RolloutMap:
    """The tick's map from its costmap, the footprint's vertices (K, 2), ``block_max`` of the
    costmap's cells, the distance grids (the costmap's shape) and the plan (K, 2 or 3)."""
    shape = costmap.data.shape
    if path_grid.shape != shape or goal_grid.shape != shape:
        msg = (
            f"grids must have the costmap's shape {shape}, got {path_grid.shape} {goal_grid.shape}"
        )
        raise ValueError(msg)
    v = np.asarray(footprint, dtype=np.float64)
    if v.ndim != 2 or v.shape[1] != 2 or v.shape[0] < 1:
        msg = f"footprint vertices must be (K, 2) with K >= 1, got {v.shape}"
        raise ValueError(msg)
    if block_max.ndim != 2 or block_max.dtype != np.uint8:
        msg = f"block_max must be a 2-D uint8 grid, got {block_max.dtype} {block_max.shape}"
        raise ValueError(msg)
    if plan.ndim != 2 or plan.shape[1] < 2:
        msg = f"plan must be (K, 2) or (K, 3), got {plan.shape}"
        raise ValueError(msg)
    return RolloutMap(
        data=np.ascontiguousarray(costmap.data),
        resolution=float(costmap.resolution),
        origin_x=float(costmap.origin_x),
        origin_y=float(costmap.origin_y),
        fx=np.ascontiguousarray(v[:, 0]),
        fy=np.ascontiguousarray(v[:, 1]),
        block_max=np.ascontiguousarray(block_max),
        path_grid=np.ascontiguousarray(path_grid, dtype=np.float64),
        goal_grid=np.ascontiguousarray(goal_grid, dtype=np.float64),
        plan_xy=np.ascontiguousarray(plan[:, :2], dtype=np.float64),
    )
