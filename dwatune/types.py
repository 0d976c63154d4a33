"""Value types that cross module boundaries: frozen, slotted, holding checked numpy arrays.

All poses, points and paths are in the odometry frame of the recording unless a field says
otherwise; poses are ``[x, y, yaw]`` and twists ``[vx, vy, omega]`` (the twist in the robot frame).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

F64 = NDArray[np.float64]
F32 = NDArray[np.float32]


def _vector(name: str, value: F64, size: int = 3) -> None:
    if value.shape != (size,) or value.dtype != np.float64:
        msg = f"{name} must be float64 of shape ({size},), got {value.dtype} {value.shape}"
        raise ValueError(msg)


@dataclass(frozen=True, slots=True)
class Scan:
    """One laser scan moved into the odom frame.

    ``origin`` is the sensor's pose in odom at the scan's stamp; ``points`` are the returns
    (finite ranges within ``[range_min, range_max]``) in odom, ``ranges`` the raw beams.
    """

    topic: str
    frame_id: str
    time_ns: int
    origin: F64
    angle_min: float
    angle_increment: float
    range_min: float
    range_max: float
    ranges: F32
    points: F64

    def __post_init__(self) -> None:
        _vector("origin", self.origin)
        if self.ranges.ndim != 1:
            msg = f"ranges must be 1-D, got {self.ranges.shape}"
            raise ValueError(msg)
        if self.points.ndim != 2 or self.points.shape[1] != 2:
            msg = f"points must be (M, 2), got {self.points.shape}"
            raise ValueError(msg)

    @property
    def angles(self) -> F64:
        """The beam angles in the sensor frame."""
        return self.angle_min + self.angle_increment * np.arange(self.ranges.shape[0], dtype=float)


@dataclass(frozen=True, slots=True)
class Path2D:
    """A plan in the odom frame: ``poses`` (K, 3); ``source_frame`` is the frame it came in."""

    poses: F64
    source_frame: str
    time_ns: int

    def __post_init__(self) -> None:
        if self.poses.ndim != 2 or self.poses.shape[1] != 3 or self.poses.dtype != np.float64:
            msg = f"poses must be float64 (K, 3), got {self.poses.dtype} {self.poses.shape}"
            raise ValueError(msg)


@dataclass(frozen=True, slots=True)
class Frame:
    """What a local planner sees at one controller tick.

    ``pose`` and ``velocity`` come from the latest odometry at or before ``time_ns``; ``scans``
    has the latest scan of each scanner; ``cmd`` is the recorded command nearest in time within
    one tick (None when there is none so close).
    """

    index: int
    time_ns: int
    pose: F64
    velocity: F64
    scans: tuple[Scan, ...]
    plan: Path2D | None
    goal: F64 | None
    cmd: F64 | None

    def __post_init__(self) -> None:
        _vector("pose", self.pose)
        _vector("velocity", self.velocity)
        if self.goal is not None:
            _vector("goal", self.goal)
        if self.cmd is not None:
            _vector("cmd", self.cmd)
