"""Slow, obviously-correct planar transforms with 3x3 homogeneous matrices."""

from __future__ import annotations

import math

import numpy as np


def matrix(x: float, y: float, yaw: float) -> np.ndarray:
    """The homogeneous matrix of the pose (x, y, yaw)."""
    c, s = math.cos(yaw), math.sin(yaw)
    return np.array([[c, -s, x], [s, c, y], [0.0, 0.0, 1.0]])


def pose(m: np.ndarray) -> tuple[float, float, float]:
    """The pose (x, y, yaw) of a homogeneous matrix."""
    return float(m[0, 2]), float(m[1, 2]), math.atan2(m[1, 0], m[0, 0])


def angle_diff(a: float, b: float) -> float:
    """The smallest absolute difference of two angles."""
    d = (a - b) % (2 * math.pi)
    return min(d, 2 * math.pi - d)


def interpolate(a: tuple[float, float, float], b: tuple[float, float, float], r: float):
    """Linear x, y and yaw along the shorter arc, one step at a time."""
    dyaw = b[2] - a[2]
    while dyaw > math.pi:
        dyaw -= 2 * math.pi
    while dyaw < -math.pi:
        dyaw += 2 * math.pi
    return a[0] + r * (b[0] - a[0]), a[1] + r * (b[1] - a[1]), a[2] + r * dyaw
