"""The obstacle mosaic, cell by cell: the plain definition ObstacleMosaic's sorted merge is
checked against."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from dwatune.types import Cost, Costmap


def mosaic_grid(
    costmaps: list[Costmap],
) -> tuple[NDArray[np.uint8], float, float, float] | None:
    """Every inscribed or lethal cell of ``costmaps`` at its centre's odom cell (at the first
    costmap's resolution), its greatest cost; a costmap the same object as the one before it is
    taken once. ``(data [my, mx], resolution, origin_x, origin_y)`` or None."""
    cells: dict[tuple[int, int], int] = {}
    res = costmaps[0].resolution if costmaps else 1.0
    last = None
    for cm in costmaps:
        if cm is last:
            continue
        last = cm
        for my in range(cm.size_y):
            for mx in range(cm.size_x):
                c = int(cm.data[my, mx])
                if c < Cost.INSCRIBED or c == Cost.UNKNOWN:
                    continue
                x = math.floor((cm.origin_x + (mx + 0.5) * cm.resolution) / res)
                y = math.floor((cm.origin_y + (my + 0.5) * cm.resolution) / res)
                cells[(x, y)] = max(c, cells.get((x, y), 0))
    if not cells:
        return None
    xs = [x for x, _ in cells]
    ys = [y for _, y in cells]
    data = np.zeros((max(ys) - min(ys) + 1, max(xs) - min(xs) + 1), dtype=np.uint8)
    for (x, y), c in cells.items():
        data[y - min(ys), x - min(xs)] = c
    return data, res, min(xs) * res, min(ys) * res
