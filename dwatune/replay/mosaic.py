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
    """Collects the cost of every cell any costmap of the replay held (the maximum seen).

    Each new costmap's obstacle cells are kept as flat (cell key, cost) arrays and merged into
    the sorted set seen so far once :data:`MERGE_AT` of them are pending, so a replay of
    thousands of costmaps costs a few numpy sorts, and memory is the distinct cells seen plus
    that buffer."""

    #: Pending cells that trigger a merge.
    MERGE_AT = 1 << 20

    def __init__(self) -> None:
        self._keys = np.empty(0, dtype=np.int64)
        self._costs = np.empty(0, dtype=np.uint8)
        self._pending: list[tuple[NDArray[np.int64], NDArray[np.uint8]]] = []
        self._pending_n = 0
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
        data = costmap.data
        my, mx = np.nonzero((data >= Cost.INSCRIBED) & (data != Cost.UNKNOWN))
        if mx.size == 0:
            return
        gx = np.floor((costmap.origin_x + (mx + 0.5) * costmap.resolution) / res).astype(np.int64)
        gy = np.floor((costmap.origin_y + (my + 0.5) * costmap.resolution) / res).astype(np.int64)
        self._pending.append((_key(gx, gy), data[my, mx].astype(np.uint8)))
        self._pending_n += mx.size
        if self._pending_n >= self.MERGE_AT:
            self._merge()

    def _merge(self) -> None:
        """Fold the pending cells into the sorted set, keeping each cell's greatest cost."""
        if not self._pending:
            return
        keys = np.concatenate([self._keys, *(k for k, _ in self._pending)])
        costs = np.concatenate([self._costs, *(c for _, c in self._pending)])
        self._pending.clear()
        self._pending_n = 0
        order = np.lexsort((costs, keys))  # by key, then cost: a key's last entry is its max
        keys, costs = keys[order], costs[order]
        last = np.ones(keys.size, dtype=bool)
        last[:-1] = keys[1:] != keys[:-1]
        self._keys, self._costs = keys[last], costs[last]

    def grid(self) -> tuple[NDArray[np.uint8], float, float, float] | None:
        """Return ``(data [my, mx], resolution, origin_x, origin_y)``, None if nothing was seen."""
        self._merge()
        if self._keys.size == 0 or self._resolution is None:
            return None
        gx, gy = _cell(self._keys)
        lo_x, lo_y = int(gx.min()), int(gy.min())
        data = np.zeros((int(gy.max()) - lo_y + 1, int(gx.max()) - lo_x + 1), dtype=np.uint8)
        data[gy - lo_y, gx - lo_x] = self._costs
        res = self._resolution
        return data, res, float(lo_x * res), float(lo_y * res)

    def write(self, folder: Path) -> None:
        """Write ``obstacles.npz`` (nothing when no obstacle was seen)."""
        grid = self.grid()
        if grid is None:
            return
        data, res, ox, oy = grid
        np.savez_compressed(folder / FILE, data=data, resolution=res, origin=np.array([ox, oy]))


# A cell's key: x and y, each offset to a non-negative 31-bit number, in one int64 (cells within
# 2**30 of the odom origin: 10,000 km at 1 cm).
_OFFSET = 1 << 30


def _key(gx: NDArray[np.int64], gy: NDArray[np.int64]) -> NDArray[np.int64]:
    return ((gx + _OFFSET) << 32) | (gy + _OFFSET)


def _cell(key: NDArray[np.int64]) -> tuple[NDArray[np.int64], NDArray[np.int64]]:
    return (key >> 32) - _OFFSET, (key & 0xFFFFFFFF) - _OFFSET
