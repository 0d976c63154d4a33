"""The obstacles a replay saw, gathered from every local costmap into one odom-frame grid.

``plot-replay`` draws the robot's path over it without re-running anything: the replay writes it
to ``obstacles.npz`` beside the tick table.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from dwatune.replay.run import TickResult
from dwatune.types import Cost, Costmap

FILE = "obstacles.npz"


class ObstacleMosaic:
    """Collects the cost of every cell any costmap of the replay held (the maximum seen)."""

    def __init__(self) -> None:
        self._cells: dict[tuple[int, int], int] = {}
        self._resolution: float | None = None
        self._last: Costmap | None = None

    def add(self, tick: TickResult) -> None:
        """Take the tick's costmap if it is new (costmaps change at the update rate)."""
        self.add_costmap(tick.input.costmap)

    def add_costmap(self, costmap: Costmap) -> None:
        """Take ``costmap`` unless it is the one taken last."""
        if costmap is self._last:
            return
        self._last = costmap
        res = self._resolution = self._resolution or costmap.resolution
        my, mx = np.nonzero(costmap.data >= Cost.INSCRIBED)
        if mx.size == 0:
            return
        cost = costmap.data[my, mx]
        gx = np.floor((costmap.origin_x + (mx + 0.5) * costmap.resolution) / res).astype(int)
        gy = np.floor((costmap.origin_y + (my + 0.5) * costmap.resolution) / res).astype(int)
        cells = self._cells
        for x, y, c in zip(gx.tolist(), gy.tolist(), cost.tolist(), strict=True):
            if c != Cost.UNKNOWN and c > cells.get((x, y), 0):
                cells[(x, y)] = c

    def grid(self) -> tuple[NDArray[np.uint8], float, float, float] | None:
        """Return ``(data [my, mx], resolution, origin_x, origin_y)``, None if nothing was seen."""
        if not self._cells or self._resolution is None:
            return None
        keys = np.array(list(self._cells))
        lo = keys.min(axis=0)
        size = keys.max(axis=0) - lo + 1
        data = np.zeros((size[1], size[0]), dtype=np.uint8)
        data[keys[:, 1] - lo[1], keys[:, 0] - lo[0]] = list(self._cells.values())
        res = self._resolution
        return data, res, float(lo[0] * res), float(lo[1] * res)

    def write(self, folder: Path) -> None:
        """Write ``obstacles.npz`` (nothing when no obstacle was seen)."""
        grid = self.grid()
        if grid is None:
            return
        data, res, ox, oy = grid
        np.savez_compressed(folder / FILE, data=data, resolution=res, origin=np.array([ox, oy]))
