"""Planar geometry: angles, SE(2) poses as ``[x, y, yaw]`` arrays, quaternion yaw.

Poses are float64 arrays whose last axis is ``(x, y, yaw)``; every function broadcasts over the
leading axes, so one call transforms a whole time series.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

FloatArray = NDArray[np.float64]


def wrap_angle(angle: ArrayLike) -> FloatArray:
    """Return ``angle`` wrapped into ``[-pi, pi)``."""
    a = np.asarray(angle, dtype=np.float64)
    return np.asarray((a + np.pi) % (2.0 * np.pi) - np.pi)


def yaw_from_quaternion(x: ArrayLike, y: ArrayLike, z: ArrayLike, w: ArrayLike) -> FloatArray:
    """Return the rotation about z of the quaternion ``(x, y, z, w)`` (roll and pitch dropped)."""
    qx, qy, qz, qw = (np.asarray(v, dtype=np.float64) for v in (x, y, z, w))
    return np.asarray(np.arctan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz)))


def _single(p: FloatArray) -> bool:
    return p.shape == (3,)


def compose(a: ArrayLike, b: ArrayLike) -> FloatArray:
    """Return ``a * b``: the pose ``b``, given in frame ``a``, expressed in ``a``'s parent."""
    pa = np.asarray(a, dtype=np.float64)
    pb = np.asarray(b, dtype=np.float64)
    if _single(pa) and _single(pb):
        # One pose by one (the simulator's per-tick transforms): numpy's scalar maths, the
        # same roundings as the broadcasting path, without its stack of 0-d arrays.
        ax, ay, ayaw = pa[0], pa[1], pa[2]
        bx, by, byaw = pb[0], pb[1], pb[2]
        c1, s1 = np.cos(ayaw), np.sin(ayaw)
        yaw1 = (ayaw + byaw + np.pi) % (2.0 * np.pi) - np.pi
        return np.array([ax + c1 * bx - s1 * by, ay + s1 * bx + c1 * by, yaw1])
    c, s = np.cos(pa[..., 2]), np.sin(pa[..., 2])
    x = pa[..., 0] + c * pb[..., 0] - s * pb[..., 1]
    y = pa[..., 1] + s * pb[..., 0] + c * pb[..., 1]
    return np.stack([x, y, wrap_angle(pa[..., 2] + pb[..., 2])], axis=-1)


def inverse(a: ArrayLike) -> FloatArray:
    """Return the inverse transform of ``a``, so that ``compose(a, inverse(a))`` is identity."""
    pa = np.asarray(a, dtype=np.float64)
    if _single(pa):
        ax, ay, ayaw = pa[0], pa[1], pa[2]
        c1, s1 = np.cos(ayaw), np.sin(ayaw)
        yaw1 = (-ayaw + np.pi) % (2.0 * np.pi) - np.pi
        return np.array([-(c1 * ax + s1 * ay), s1 * ax - c1 * ay, yaw1])
    c, s = np.cos(pa[..., 2]), np.sin(pa[..., 2])
    x = -(c * pa[..., 0] + s * pa[..., 1])
    y = s * pa[..., 0] - c * pa[..., 1]
    return np.stack([x, y, wrap_angle(-pa[..., 2])], axis=-1)


def transform_points(pose: ArrayLike, points: ArrayLike) -> FloatArray:
    """Return ``points`` (..., 2), given in the frame ``pose`` describes, in its parent frame."""
    p = np.asarray(pose, dtype=np.float64)
    pts = np.asarray(points, dtype=np.float64)
    c, s = np.cos(p[2]), np.sin(p[2])
    x = p[0] + c * pts[..., 0] - s * pts[..., 1]
    y = p[1] + s * pts[..., 0] + c * pts[..., 1]
    return np.stack([x, y], axis=-1)


def interpolate_pose(a: ArrayLike, b: ArrayLike, ratio: ArrayLike) -> FloatArray:
    """Return the pose ``ratio`` of the way from ``a`` to ``b`` (linear x, y; shortest-arc yaw).

    ``ratio`` is a scalar or broadcasts against the poses' leading axes (shape (N,) for N poses).
    """
    pa = np.asarray(a, dtype=np.float64)
    pb = np.asarray(b, dtype=np.float64)
    r = np.asarray(ratio, dtype=np.float64)
    xy = pa[..., :2] + r[..., None] * (pb[..., :2] - pa[..., :2])
    yaw = wrap_angle(pa[..., 2] + r * wrap_angle(pb[..., 2] - pa[..., 2]))
    return np.concatenate([xy, yaw[..., None]], axis=-1)
