"""The sample world: two rooms joined by a door, the robot's footprint, its laser, the map.

Lengths in metres, angles in radians, poses ``(x, y, yaw)`` in the map frame.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dwatune.geometry import FloatArray, transform_points
from dwatune.simulate.raycast import cast_boxes

FOOTPRINT = (0.96, 0.793)  # length along x, width along y of base_link (Ridgeback)
LASER_MOUNT = (0.3, 0.0, 0.0)  # base_link -> laser

# Two rooms in [0, 8] x [0, 5], split at x = 4 by a wall with a 1.1 m doorway.
DOOR_X = 4.0
DOOR_Y = (3.0, 4.1)
OBSTACLES: tuple[tuple[float, float, float, float], ...] = (  # xmin, ymin, xmax, ymax
    (-0.1, -0.1, 8.1, 0.0),
    (-0.1, 5.0, 8.1, 5.1),
    (-0.1, 0.0, 0.0, 5.0),
    (8.0, 0.0, 8.1, 5.0),
    (3.95, 0.0, 4.05, DOOR_Y[0]),
    (3.95, DOOR_Y[1], 4.05, 5.0),
    (2.7, 0.4, 3.3, 1.0),  # a cabinet in the first room
    (6.6, 4.1, 7.2, 4.7),  # a cabinet in the second room
)

SCAN_BEAMS = 541
ANGLE_MIN = -0.75 * math.pi
ANGLE_INCREMENT = math.radians(0.5)
RANGE_MIN, RANGE_MAX, RANGE_NOISE = 0.05, 10.0, 0.005
MAP_RESOLUTION = 0.05


def footprint_clearance(poses: ArrayLike) -> float:
    """Smallest distance (m) between the footprint at any of ``poses`` (N, 3) and an obstacle."""
    half_l, half_w = FOOTPRINT[0] / 2.0, FOOTPRINT[1] / 2.0
    s = np.linspace(-1.0, 1.0, 97)
    ones = np.ones_like(s)
    outline = np.concatenate(
        [
            np.stack([half_l * s, half_w * ones], -1),
            np.stack([half_l * s, -half_w * ones], -1),
            np.stack([half_l * ones, half_w * s], -1),
            np.stack([-half_l * ones, half_w * s], -1),
        ]
    )
    boxes = np.asarray(OBSTACLES)
    best = math.inf
    for pose in np.asarray(poses, dtype=np.float64):
        pts = transform_points(pose, outline)[:, None, :]
        dx = np.maximum(np.maximum(boxes[:, 0] - pts[..., 0], pts[..., 0] - boxes[:, 2]), 0.0)
        dy = np.maximum(np.maximum(boxes[:, 1] - pts[..., 1], pts[..., 1] - boxes[:, 3]), 0.0)
        best = min(best, float(np.hypot(dx, dy).min()))
    return best


def ray_cast(pose: ArrayLike, angles: ArrayLike) -> FloatArray:
    """Distance from ``pose``'s origin to the first obstacle along each of ``angles`` (rad, in
    ``pose``'s frame); ``inf`` where nothing is hit within :data:`RANGE_MAX`."""
    return cast_boxes(pose, angles, OBSTACLES, RANGE_MAX)


def occupancy() -> tuple[tuple[float, float, float], NDArray[np.int8]]:
    """The map: its origin and int8 cells (H, W), 100 where a cell centre is in an obstacle."""
    origin = (-0.25, -0.25, 0.0)
    width, height = round(8.5 / MAP_RESOLUTION), round(5.5 / MAP_RESOLUTION)
    x = origin[0] + (np.arange(width) + 0.5) * MAP_RESOLUTION
    y = origin[1] + (np.arange(height) + 0.5) * MAP_RESOLUTION
    gx, gy = np.meshgrid(x, y)
    cells = np.zeros((height, width), dtype=np.int8)
    for x0, y0, x1, y1 in OBSTACLES:
        cells[(gx > x0) & (gx < x1) & (gy > y0) & (gy < y1)] = 100
    return origin, cells
