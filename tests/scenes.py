"""Recordings of simple scenes whose planner decisions are known, for replay tests.

The robot drives along odom x through a corridor 2 m wide (walls at y = +-1), optionally with a
wall across it; a laser on base_link sees the walls exactly (boxes ray-cast in closed form). The
plan is a straight line along the corridor, published in the ``map`` frame, with map -> odom
either fixed or moving. Recorded commands follow ``rec_cmd(k)``.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path

import numpy as np

from dwatune.recording.writer import RecordingWriter

S = 1_000_000_000
T0 = 50 * S
LASER = (0.3, 0.0, 0.0)
BEAMS = 271
ANGLE_MIN = -0.75 * math.pi
ANGLE_INC = 1.5 * math.pi / (BEAMS - 1)
RANGE_MAX = 8.0
Box = tuple[float, float, float, float]


def corridor(wall_x: float | None) -> list[Box]:
    """The scene's boxes (xmin, ymin, xmax, ymax) in odom."""
    boxes: list[Box] = [(-10.0, 1.0, 30.0, 1.2), (-10.0, -1.2, 30.0, -1.0)]
    if wall_x is not None:
        boxes.append((wall_x, -1.0, wall_x + 0.2, 1.0))
    return boxes


def ray_cast(origin: tuple[float, float, float], boxes: list[Box]) -> np.ndarray:
    """Exact ranges from ``origin`` (x, y, yaw) to the boxes (slab method); inf for no hit."""
    x, y, yaw = origin
    angles = yaw + ANGLE_MIN + ANGLE_INC * np.arange(BEAMS)
    dx, dy = np.cos(angles), np.sin(angles)
    best = np.full(BEAMS, np.inf)
    with np.errstate(divide="ignore", invalid="ignore"):
        for x0, y0, x1, y1 in boxes:
            tx0, tx1 = (x0 - x) / dx, (x1 - x) / dx
            ty0, ty1 = (y0 - y) / dy, (y1 - y) / dy
            tmin = np.maximum(np.minimum(tx0, tx1), np.minimum(ty0, ty1))
            tmax = np.minimum(np.maximum(tx0, tx1), np.maximum(ty0, ty1))
            hit = (tmax >= tmin) & (tmin > 0)
            best = np.where(hit & (tmin < best), tmin, best)
    return np.where(best <= RANGE_MAX, best, np.inf)


def write_scene(
    path: Path,
    fmt: str = "mcap",
    *,
    wall_x: float | None = None,
    speed: float = 0.2,
    duration_s: float = 3.0,
    map_odom: Callable[[float], tuple[float, float, float]] = lambda t: (0.0, 0.0, 0.0),
    rec_cmd: Callable[[int], tuple[float, float, float]] | None = None,
    odom_gap: tuple[float, float] | None = None,
) -> Path:
    """Write the scene; odometry and commands at 20 Hz, scans at 10 Hz, the plan at 1 Hz.

    ``odom_gap`` ``(start, end)`` s: no odometry message from ``start`` to before ``end``.

    The plan runs along odom y = 0 from x = -1 to x = 12 at 0.1 m spacing, written in map
    coordinates through ``map_odom`` at its stamp, so that in odom it is that straight line.
    """
    boxes = corridor(wall_x)
    rec = rec_cmd or (lambda k: (speed, 0.0, 0.0))
    line = np.stack([np.arange(-1.0, 12.0001, 0.1), np.zeros(131), np.zeros(131)], axis=1)
    with RecordingWriter(path, fmt) as w:  # type: ignore[arg-type]
        w.tf("/tf_static", T0, [(T0, "base_link", "laser", LASER)])
        n = round(duration_s * 20) + 1
        for k in range(n):
            t = k / 20
            stamp = T0 + round(t * S)
            pose = (speed * t, 0.0, 0.0)
            if odom_gap is None or not odom_gap[0] <= t < odom_gap[1]:
                w.odometry("/odom", stamp, stamp_ns=stamp, frame_id="odom",
                           child_frame_id="base_link", pose=pose, twist=(speed, 0, 0))  # fmt: skip
            w.tf(
                "/tf",
                stamp,
                [(stamp, "map", "odom", map_odom(t)), (stamp, "odom", "base_link", pose)],
            )
            w.twist_stamped(
                "/cmd_vel", stamp + 1000, stamp_ns=stamp, frame_id="base_link", twist=rec(k)
            )
            if k % 2 == 0:
                origin = (pose[0] + LASER[0], 0.0, 0.0)
                w.laser_scan("/scan", stamp, stamp_ns=stamp, frame_id="laser",
                             angle_min=ANGLE_MIN, angle_increment=ANGLE_INC, range_min=0.05,
                             range_max=RANGE_MAX, ranges=ray_cast(origin, boxes))  # fmt: skip
            if k % 20 == 0:
                mx, my, myaw = map_odom(t)
                c, s = math.cos(myaw), math.sin(myaw)
                x_map = mx + c * line[:, 0] - s * line[:, 1]
                y_map = my + s * line[:, 0] + c * line[:, 1]
                in_map = np.stack([x_map, y_map, line[:, 2] + myaw], axis=1)
                w.path("/plan", stamp, stamp_ns=stamp, frame_id="map", poses=in_map)
    return path
