"""move_base's local costmap: a rolling costmap_2d with an obstacle and an inflation layer.

One update (``LayeredCostmap::updateMap`` at the robot pose):

1. The master grid's window is recentred on the robot (``updateOrigin`` toward
   ``pose - size_in_meters / 2``, whole cells truncated toward zero, the origin accumulating
   from 0 as the original's does); cells that come in are free, or unknown with
   ``track_unknown_space``.
2. The obstacle layer recentres its own grid the same way, clears and marks from the scans and
   grows the update bounds (:mod:`dwatune.costmap.obstacle`).
3. The inflation layer's bounds: the whole map at the first update; afterwards the union of
   this and the previous update's bounds, grown by ``inflation_radius``.
4. Inside the bounds (cells ``[x0, xn) x [y0, yn)`` from ``worldToMapEnforceBounds``, the upper
   cell included), the master is reset, the obstacle layer clears the filled footprint in its
   own grid and is maxed in, and the inflation runs on the master from the 254 cells of the box
   grown by ``R`` cells. Cells outside the bounds keep their last value, as in the original.

``reset`` is ``Costmap2DROS::resetLayers`` (eband's setPlan retry calls it): the master grid
and the obstacle layer's grid go back to their default value (free, or unknown with
``track_unknown_space``); the inflation layer keeps no grid and its reset leaves its bounds as
they were (its parameters are unchanged, so no full reinflation is asked for). The cleared grid
is the costmap until the next due update, which marks the obstacles again from the scans then
current and rebuilds the cells inside its bounds; cells outside them stay cleared, as in the
original.

Updates are throttled like the map update thread's ``ros::Rate`` of ``update_frequency``: the
first call updates and starts the schedule; a later call updates when the next period is due
(an update more than a full period late restarts the schedule from its own time) and otherwise
returns the last costmap, the same object.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from dwatune.costmap.grid import U8, shift_window, size_in_meters, world_to_map_enforce_bounds
from dwatune.costmap.inflation import Inflation
from dwatune.costmap.obstacle import ObstacleLayer
from dwatune.costmap.params import CostmapParams
from dwatune.errors import ProfileError
from dwatune.footprint import Footprint
from dwatune.types import F64, Costmap, Scan

_FLT_MAX = float(np.finfo(np.float32).max)
_NONNEGATIVE = ("obstacle_range", "raytrace_range", "inflation_radius", "cost_scaling_factor")


def _check_params(params: CostmapParams) -> tuple[int, int]:
    """The grid size in cells, or a ProfileError naming the bad parameter."""
    for name in ("width", "height", "resolution", "update_frequency"):
        value = getattr(params, name)
        if not (math.isfinite(value) and value > 0.0):
            msg = f"local_costmap/{name} must be a positive number, got {value}"
            raise ProfileError(msg)
    for name in _NONNEGATIVE:
        value = getattr(params, name)
        if not (math.isfinite(value) and value >= 0.0):
            msg = f"local_costmap/{name} must be a number >= 0, got {value}"
            raise ProfileError(msg)
    size_x = int(params.width / params.resolution)
    size_y = int(params.height / params.resolution)
    if size_x < 1 or size_y < 1:
        msg = (
            f"local_costmap is {params.width} x {params.height} m at {params.resolution} m: "
            "less than one cell; make width and height at least one resolution"
        )
        raise ProfileError(msg)
    return size_x, size_y


class LocalCostmap:
    """The local costmap of move_base, updated from the robot pose and the latest scans.

    ``footprint`` is the padded footprint; its inscribed radius is the inflation layer's.
    """

    def __init__(
        self, params: CostmapParams, footprint: Footprint, *, frame_id: str = "odom"
    ) -> None:
        self.params = params
        self.footprint = footprint
        self.frame_id = frame_id
        size_x, size_y = _check_params(params)
        self.default = 255 if params.track_unknown_space else 0
        self._master: U8 = np.full((size_y, size_x), self.default, dtype=np.uint8)
        self._origin = (0.0, 0.0)
        self._obstacles = ObstacleLayer(params, footprint, size_x, size_y, self._origin)
        self._inflation = Inflation(
            params.resolution,
            footprint.inscribed_radius,
            params.inflation_radius,
            params.cost_scaling_factor,
        )
        self._reinflate = True
        self._last_bounds = np.array([-_FLT_MAX, -_FLT_MAX, _FLT_MAX, _FLT_MAX])
        self._period_ns = max(1, round(1e9 / params.update_frequency))
        self._start_ns: int | None = None
        self._wake_ns = 0
        self._costmap: Costmap | None = None

    @property
    def costmap(self) -> Costmap | None:
        """The costmap of the last update (None before the first)."""
        return self._costmap

    @property
    def obstacles(self) -> U8:
        """The obstacle layer's grid (a view: marks before footprint clearing and inflation)."""
        return self._obstacles.grid

    def update(self, pose: F64, scans: Sequence[Scan], time_ns: int) -> Costmap:
        """Run an update cycle at ``pose`` (``[x, y, yaw]`` in odom) if one is due at
        ``time_ns``; return the current costmap. Times are expected not to decrease."""
        if pose.shape != (3,) or not np.all(np.isfinite(pose)):
            msg = f"pose must be 3 finite numbers [x, y, yaw], got {pose!r}"
            raise ValueError(msg)
        if self._costmap is not None and time_ns < self._wake_ns:
            return self._costmap
        self._costmap = self._cycle(pose, scans)
        self._schedule(time_ns)
        return self._costmap

    def reset(self) -> Costmap:
        """Clear the master grid and the obstacle layer (see the module docstring); return the
        cleared costmap, which :meth:`update` returns until its next update is due."""
        self._master.fill(self.default)
        self._obstacles.grid.fill(self._obstacles.default)
        ox, oy = self._origin
        self._costmap = Costmap(self._master.copy(), self.params.resolution, ox, oy, self.frame_id)
        return self._costmap

    def _schedule(self, now: int) -> None:
        """``ros::Rate::sleep`` after an update at ``now``: when the next one is due.

        A late update does not sleep and the original runs the next one at once, on the same
        inputs; that rerun is not repeated here, only its effect on the schedule is kept.
        """
        start = now if self._start_ns is None else self._start_ns
        while True:
            expected_end = start + self._period_ns
            start = expected_end
            if expected_end > now:
                break
            if now > expected_end + self._period_ns:
                start = now
        self._start_ns = start
        self._wake_ns = expected_end

    def _cycle(self, pose: F64, scans: Sequence[Scan]) -> Costmap:
        res = self.params.resolution
        size_y, size_x = self._master.shape
        x, y = float(pose[0]), float(pose[1])
        target = (x - size_in_meters(size_x, res) / 2, y - size_in_meters(size_y, res) / 2)
        self._origin = shift_window(self._master, self._origin, res, target, self.default)
        return self._update(pose, scans)

    def _update(self, pose: F64, scans: Sequence[Scan]) -> Costmap:
        """The layers' bounds, costs and inflation over the updated box of the window where it
        now is; the master grid's copy."""
        res = self.params.resolution
        size_y, size_x = self._master.shape
        bounds = np.array([1e30, 1e30, -1e30, -1e30])
        self._obstacles.update_bounds(pose, scans, bounds)
        bounds = self._inflation_bounds(bounds)
        ox, oy = self._origin
        x0, y0 = world_to_map_enforce_bounds(bounds[0], bounds[1], ox, oy, res, size_x, size_y)
        xn, yn = world_to_map_enforce_bounds(bounds[2], bounds[3], ox, oy, res, size_x, size_y)
        x0, y0 = max(0, x0), max(0, y0)
        xn, yn = min(size_x, xn + 1), min(size_y, yn + 1)
        if xn >= x0 and yn >= y0:
            self._master[y0:yn, x0:xn] = self.default
            self._obstacles.update_costs(self._master, x0, y0, xn, yn)
            self._inflation.apply(self._master, x0, y0, xn, yn)
        return Costmap(self._master.copy(), res, ox, oy, self.frame_id)

    def _inflation_bounds(self, bounds: F64) -> F64:
        """``InflationLayer::updateBounds``."""
        if self._reinflate:
            self._reinflate = False
            self._last_bounds = bounds.copy()
            return np.array([-_FLT_MAX, -_FLT_MAX, _FLT_MAX, _FLT_MAX])
        last, self._last_bounds = self._last_bounds, bounds.copy()
        r = self.params.inflation_radius
        return np.array(
            [
                min(last[0], bounds[0]) - r,
                min(last[1], bounds[1]) - r,
                max(last[2], bounds[2]) + r,
                max(last[3], bounds[3]) + r,
            ]
        )
