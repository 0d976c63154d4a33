"""Robot footprints as costmap_2d builds them: polygon or ``robot_radius``, padded.

The planners check the padded polygon; a round robot becomes a 16-vertex polygon, so it is
outline-checked like any other (planners.md section 1).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dwatune.errors import ProfileError

F64 = NDArray[np.float64]

RADIUS_VERTICES = 16


def _segment_distance(a: F64, b: F64) -> float:
    """Distance from the origin to the segment ``a``-``b``."""
    d = b - a
    length2 = float(d @ d)
    t = 0.0 if length2 == 0.0 else min(1.0, max(0.0, float(-(a @ d)) / length2))
    return float(np.hypot(*(a + t * d)))


@dataclass(frozen=True, slots=True)
class Footprint:
    """A padded footprint polygon (K, 2) in the robot frame (K >= 3, or 1 for a point robot)."""

    vertices: F64

    def __post_init__(self) -> None:
        v = self.vertices
        if v.ndim != 2 or v.shape[1] != 2 or v.dtype != np.float64 or v.shape[0] < 1:
            msg = f"footprint must be float64 (K, 2), got {v.dtype} {v.shape}"
            raise ValueError(msg)
        if not np.all(np.isfinite(v)):
            msg = "footprint has a non-finite vertex"
            raise ValueError(msg)

    @classmethod
    def build(
        cls,
        footprint: ArrayLike | None = None,
        robot_radius: float | None = None,
        padding: float = 0.01,
    ) -> Footprint:
        """Return the padded footprint: the polygon if given, else a 16-gon of ``robot_radius``.

        Padding moves each vertex outward along each axis: ``x += sign(x) * padding`` (and y).
        """
        if footprint is not None:
            try:
                poly = np.asarray(footprint, dtype=np.float64)
            except (TypeError, ValueError) as err:
                msg = f"footprint must be a list of [x, y] points, got {footprint!r}"
                raise ProfileError(msg) from err
            if poly.ndim != 2 or poly.shape[1] != 2 or poly.shape[0] < 3:
                msg = f"footprint must have at least 3 [x, y] points, got {footprint!r}"
                raise ProfileError(msg)
        elif robot_radius is not None:
            if not robot_radius > 0.0:
                msg = f"robot_radius must be positive, got {robot_radius}"
                raise ProfileError(msg)
            angles = np.arange(RADIUS_VERTICES) * (2.0 * np.pi / RADIUS_VERTICES)
            poly = robot_radius * np.stack([np.cos(angles), np.sin(angles)], axis=1)
        else:
            msg = "the profile sets neither footprint nor robot_radius"
            raise ProfileError(msg)
        if not np.all(np.isfinite(poly)):
            msg = f"footprint has a non-finite vertex: {footprint!r}"
            raise ProfileError(msg)
        return cls(poly + np.sign(poly) * padding)

    @property
    def inscribed_radius(self) -> float:
        """The smallest distance from the origin to a vertex or an edge."""
        v = self.vertices
        if v.shape[0] == 1:
            return float(np.hypot(*v[0]))
        edges = [_segment_distance(v[i], v[(i + 1) % len(v)]) for i in range(len(v))]
        return min(float(np.min(np.hypot(v[:, 0], v[:, 1]))), *edges)

    @property
    def circumscribed_radius(self) -> float:
        """The largest distance from the origin to a vertex."""
        return float(np.max(np.hypot(self.vertices[:, 0], self.vertices[:, 1])))

    def placed(self, x: float, y: float, th: float, scale: float = 1.0) -> F64:
        """Return the vertices (scaled by ``scale``) rotated by ``th`` and moved to ``(x, y)``."""
        c, s = np.cos(th), np.sin(th)
        v = self.vertices * scale
        return np.stack([x + v[:, 0] * c - v[:, 1] * s, y + v[:, 0] * s + v[:, 1] * c], axis=1)
