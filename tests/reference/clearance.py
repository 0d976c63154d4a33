"""Plain-Python clearance along a trajectory, for the replay's kernel."""

import math


def along(metres, res, ox, oy, outline, poses):
    """The smallest distance-grid value under any outline point at any pose (NaN: none on)."""
    size_y, size_x = metres.shape
    best, seen = math.inf, False
    for px, py, th in poses:
        c, s = math.cos(th), math.sin(th)
        for qx, qy in outline:
            x = px + c * qx - s * qy
            y = py + s * qx + c * qy
            mx, my = math.floor((x - ox) / res), math.floor((y - oy) / res)
            if 0 <= mx < size_x and 0 <= my < size_y:
                seen = True
                best = min(best, float(metres[my, mx]))
    return best if seen else math.nan
