"""move_base's global costmap without a static layer (BARN's): marked from the laser alone.

A fixed window in odom (``global_costmap``'s ``width``, ``height``, ``resolution``,
``origin_x``, ``origin_y``; ``rolling_window: false``) with the common obstacle and inflation
layers: the local costmap's update cycle (:class:`~dwatune.costmap.LocalCostmap`: clearing
and marking from the scans within ``raytrace_range`` and ``obstacle_range``, the footprint
cleared, inflation over the update's bounds) without recentring. Space never seen is free
(``track_unknown_space`` false, costmap_2d's default), so navfn plans through it.

:func:`clear_outside` is clear_costmap_recovery's ``clearMap``: the obstacle
layer cleared outside a square of ``reset_distance`` centred on the robot, the whole window
updated next time (``addExtraBounds``); it applies to the local costmap too.
"""

from __future__ import annotations

from collections.abc import Sequence

from dwatune.costmap import LocalCostmap
from dwatune.costmap.obstacle import ObstacleLayer
from dwatune.costmap.params import CostmapParams
from dwatune.footprint import Footprint
from dwatune.types import F64, Costmap, Scan


class _FixedObstacleLayer(ObstacleLayer):
    """An obstacle layer whose window does not follow the robot."""

    def recentre(self, x: float, y: float) -> None:
        """A fixed window stays where it is."""


class SensedCostmap(LocalCostmap):
    """A non-rolling costmap of ``params`` at ``origin`` (m, in ``frame_id``), updated from the
    robot pose and the scans at ``params.update_frequency`` (module docstring)."""

    def __init__(
        self,
        params: CostmapParams,
        footprint: Footprint,
        origin: tuple[float, float],
        *,
        frame_id: str = "odom",
    ) -> None:
        super().__init__(params, footprint, frame_id=frame_id)
        self._origin = origin
        size_y, size_x = self._master.shape
        self._obstacles = _FixedObstacleLayer(params, footprint, size_x, size_y, origin)

    def _cycle(self, pose: F64, scans: Sequence[Scan]) -> Costmap:
        return self._update(pose, scans)  # a fixed window: no recentring


def clear_outside(costmap: LocalCostmap, x: float, y: float, reset_distance: float) -> None:
    """clear_costmap_recovery's ``clearMap`` on ``costmap``'s obstacle layer: ``clearArea``
    of the square of side ``reset_distance`` centred on ``(x, y)`` (its corner cells from
    ``worldToMapNoBounds``, truncated; the cells strictly between them kept), every other
    cell set to NO_INFORMATION (255, which the layer's max into the master skips); the next
    update then covers the whole window, as ``addExtraBounds`` of the whole map asks."""
    layer = costmap._obstacles
    res = costmap.params.resolution
    ox, oy = layer.origin
    start_x, start_y = x - reset_distance / 2.0, y - reset_distance / 2.0
    x0, y0 = int((start_x - ox) / res), int((start_y - oy) / res)
    x1 = int((start_x + reset_distance - ox) / res)
    y1 = int((start_y + reset_distance - oy) / res)
    rows = slice(max(0, y0 + 1), max(0, y1))
    cols = slice(max(0, x0 + 1), max(0, x1))
    keep = layer.grid[rows, cols].copy()
    layer.grid.fill(255)
    layer.grid[rows, cols] = keep
    costmap._reinflate = True
