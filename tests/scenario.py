"""A small recording with hand-computable contents, written in any format for the tests.

The robot drives along odom x at 1 m/s (odometry 10 Hz), map -> odom moves at 0.5 m/s and
0.1 rad/s, the laser sits 0.2 m ahead of base_link facing backwards, and the receive times are
decades after the header stamps, as in a simulation recorded on a wall clock. The recorded
command is an unstamped Twist, so only the measured clock offset can line it up.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from dwatune.recording.writer import RecordingWriter

S = 1_000_000_000
T0 = 1_000 * S  # simulation time
DELTA = 40 * 365 * 86400 * S  # receive time is T0 + DELTA + ...
DURATION_S = 3.0
LASER = (0.2, 0.0, math.pi)
PLAN_TIMES = (0.5, 1.5)
PLAN_POSES = np.array([[1.0, 0.0, 0.0], [2.0, 0.0, 0.0], [3.0, 0.5, 0.2]])
GOAL = (5.0, 1.0, 0.0)
CMD_LAG = 0.03  # seconds after each odometry message a command is received


def odom_x(t_rel: float) -> float:
    """The robot's odom x at time ``t_rel`` after T0."""
    return 1.0 * t_rel


def map_odom(t_rel: float) -> tuple[float, float, float]:
    """Pose of odom in map at ``t_rel``."""
    return (0.5 * t_rel, 0.0, 0.1 * t_rel)


def cmd_value(k: int) -> tuple[float, float, float]:
    """The k-th recorded command."""
    return (0.1 * k, -0.01 * k, 0.001 * k)


def ns(t_rel: float) -> int:
    return T0 + round(t_rel * S)


def write(
    path: Path,
    fmt: str,
    *,
    with_plan: bool = True,
    with_odom: bool = True,
    with_laser_tf: bool = True,
    custom_topic: bool = False,
    with_definitions: bool = True,
    tf_gap_s: tuple[float, float] | None = None,
) -> Path:
    """Write the scenario to ``path`` in ``fmt`` (a RecordingWriter format); return the path."""
    with RecordingWriter(path, fmt, with_definitions=with_definitions) as w:  # type: ignore[arg-type]
        if with_laser_tf:
            w.tf("/tf_static", DELTA + ns(0), [(ns(0), "base_link", "laser", LASER)])
        n = round(DURATION_S * 10) + 1
        for k in range(n):
            t = k / 10
            if with_odom:
                w.odometry(
                    "/odom",
                    DELTA + ns(t),
                    stamp_ns=ns(t),
                    frame_id="odom",
                    child_frame_id="base_link",
                    pose=(odom_x(t), 0.0, 0.0),
                    twist=(1.0, 0.0, 0.0),
                )
            if tf_gap_s is None or not tf_gap_s[0] < t < tf_gap_s[1]:
                w.tf(
                    "/tf",
                    DELTA + ns(t),
                    [
                        (ns(t), "map", "odom", map_odom(t)),
                        (ns(t), "odom", "base_link", (odom_x(t), 0.0, 0.0)),
                    ],
                )
            w.twist("/cmd_vel", DELTA + ns(t + CMD_LAG), cmd_value(k))
            if k % 2 == 0:
                w.laser_scan(
                    "/scan",
                    DELTA + ns(t),
                    stamp_ns=ns(t),
                    frame_id="laser",
                    angle_min=-math.pi / 2,
                    angle_increment=math.pi / 2,
                    range_min=0.1,
                    range_max=10.0,
                    ranges=[1.0, 2.0, math.inf],
                )
            if custom_topic:
                w.raw("/bump", "neato2_interfaces/msg/Bump", DELTA + ns(t), b"\x00\x01\x00\x00\x01")
            if k == 2:
                w.pose_stamped(
                    "/move_base_simple/goal",
                    DELTA + ns(t),
                    stamp_ns=ns(t),
                    frame_id="map",
                    pose=GOAL,
                )
            if with_plan and any(abs(t - p) < 1e-9 for p in PLAN_TIMES):
                w.path("/plan", DELTA + ns(t), stamp_ns=ns(t), frame_id="map", poses=PLAN_POSES)
    return path


# A ROS 2 bag is a folder; the others are files.
SUFFIX = {
    "ros1": ".bag",
    "mcap": ".mcap",
    "mcap-ros1": ".mcap",
    "ros2-mcap": "",
    "ros2-sqlite3": "",
}
FORMATS = tuple(SUFFIX)
