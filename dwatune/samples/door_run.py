"""The scripted door run: a carrot follower drives the robot through the door, in fixed steps.

The driver commands body twists at 10 Hz with velocity and acceleration limits; the simulator's
base (:class:`dwatune.simulate.robot.Base`: holonomic, no realism knobs) follows the command
with its own acceleration limits and integrates at 200 Hz, in the odom frame: its pose is the
odometry, and the true pose in the map is the map -> odom correction times it. The correction
drifts slowly, so map and odom differ and the transform moves.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import partial

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dwatune.geometry import FloatArray, compose, inverse, wrap_angle
from dwatune.recording.writer import RecordingWriter
from dwatune.samples.world import (
    ANGLE_INCREMENT,
    ANGLE_MIN,
    LASER_MOUNT,
    MAP_RESOLUTION,
    RANGE_MAX,
    RANGE_MIN,
    RANGE_NOISE,
    SCAN_BEAMS,
    occupancy,
    ray_cast,
)
from dwatune.simulate.robot import Base, BaseSpec, ramp

START_NS = 1_700_000_000 * 1_000_000_000
STEP_NS = 5_000_000  # integration step: 200 Hz
START = (1.0, 1.2, math.pi / 2)
GOAL = (6.8, 1.5, -math.pi / 2)
ROUTE = ((1.0, 1.2), (2.3, 3.55), (5.7, 3.55), (6.8, 1.5))  # through the middle of the door

# Driver and base limits.
V_MAX, W_MAX = 0.5, 1.0
ACC_CMD, ACC_ROT_CMD = 0.5, 1.5  # the driver's limits, per 10 Hz command
ACC_BASE, ACC_ROT_BASE = 1.0, 3.0  # the base follows the command with these
LOOKAHEAD, HEADING_LOOKAHEAD, HEADING_SWITCH = 0.6, 0.9, 1.0
K_LIN, K_YAW, V_MIN = 1.2, 1.5, 0.06
XY_TOL, YAW_TOL = 0.03, 0.03
HOLD_S, MAX_S = 1.5, 60.0
PLAN_SPACING = 0.05

# name, type, frame, rate text, receive latency (ns) before jitter
TOPICS: tuple[tuple[str, str, str, str, int], ...] = (
    ("/odom", "nav_msgs/Odometry", "odom, child base_link", "20 Hz", 2_000_000),
    ("/scan", "sensor_msgs/LaserScan", "laser", "10 Hz", 6_000_000),
    ("/plan", "nav_msgs/Path", "map", "1 Hz until the goal", 15_000_000),
    ("/cmd_vel", "geometry_msgs/Twist", "none (base_link velocities)", "10 Hz", 1_000_000),
    ("/tf", "tf2_msgs/TFMessage", "map -> odom 10 Hz, odom -> base_link 20 Hz", "30 Hz", 1_000_000),
    ("/tf_static", "tf2_msgs/TFMessage", "base_link -> laser", "once", 1_000_000),
    ("/map", "nav_msgs/OccupancyGrid", "map", "once", 20_000_000),
    ("/move_base_simple/goal", "geometry_msgs/PoseStamped", "map", "once", 1_000_000),
)


@dataclass(frozen=True)
class Message:
    """One message of the run: its receive time, topic and how to write it."""

    t_ns: int
    topic: str
    write: Callable[[RecordingWriter], None]


@dataclass(frozen=True)
class DoorRun:
    """The simulated run: map poses at every step, when the goal was reached, the messages."""

    t_ns: NDArray[np.int64]  # (N,), simulated time since START_NS
    map_pose: FloatArray  # (N, 3) base_link in map
    reached_ns: int
    messages: list[Message]  # sorted by receive time


def map_to_odom(t_s: float) -> FloatArray:
    """The map -> odom correction at ``t_s`` seconds: an offset drifting ~5 cm and ~1 degree."""
    u = t_s / 20.0
    return np.array(
        [
            0.12 + 0.04 * u + 0.005 * math.sin(0.7 * t_s),
            -0.08 + 0.03 * u,
            0.015 + math.radians(1.0) * u,
        ]
    )


class _Route:
    """The reference polyline, by arc length."""

    def __init__(self, points: ArrayLike) -> None:
        self.points = np.asarray(points, dtype=np.float64)
        self.seg = np.diff(self.points, axis=0)
        self.seg_len = np.hypot(self.seg[:, 0], self.seg[:, 1])
        self.cum = np.concatenate([[0.0], np.cumsum(self.seg_len)])
        self.length = float(self.cum[-1])

    def _segment(self, s: float) -> int:
        return int(np.clip(np.searchsorted(self.cum, s, side="right") - 1, 0, len(self.seg) - 1))

    def at(self, s: float) -> FloatArray:
        s = min(max(s, 0.0), self.length)
        i = self._segment(s)
        return np.asarray(self.points[i] + self.seg[i] * (s - self.cum[i]) / self.seg_len[i])

    def heading(self, s: float) -> float:
        i = self._segment(min(max(s, 0.0), self.length))
        return math.atan2(self.seg[i, 1], self.seg[i, 0])

    def project(self, xy: FloatArray, not_before: float) -> float:
        rel = xy - self.points[:-1]
        r = np.clip(np.einsum("ij,ij->i", rel, self.seg) / self.seg_len**2, 0.0, 1.0)
        dist = np.hypot(*(rel - r[:, None] * self.seg).T)
        i = int(np.argmin(dist))
        return max(not_before, float(self.cum[i] + r[i] * self.seg_len[i]))

    def plan_from(self, xy: FloatArray, s: float) -> FloatArray:
        """Poses (M, 3) from ``xy`` along the rest of the route, about PLAN_SPACING apart."""
        ahead = [self.points[i] for i in range(len(self.points)) if self.cum[i] > s + 1e-6]
        pts = np.vstack([xy, *ahead])
        out = []
        for a, b in itertools.pairwise(pts):
            n = max(1, math.ceil(float(np.hypot(*(b - a))) / PLAN_SPACING))
            yaw = math.atan2(b[1] - a[1], b[0] - a[0])
            out += [[*(a + (b - a) * k / n), yaw] for k in range(n)]
        out.append([*pts[-1], GOAL[2]])
        return np.asarray(out, dtype=np.float64)


def _drive(route: _Route, pose: FloatArray, s: float) -> tuple[FloatArray, bool]:
    """The driver's wish: a body twist (vx, vy, wz) toward the carrot, and whether it is done."""
    d_goal = float(np.hypot(*(np.asarray(GOAL[:2]) - pose[:2])))
    remaining = route.length - s
    yaw_target = GOAL[2] if remaining < HEADING_SWITCH else route.heading(s + HEADING_LOOKAHEAD)
    yaw_err = float(wrap_angle(yaw_target - pose[2]))
    if d_goal < XY_TOL and abs(float(wrap_angle(GOAL[2] - pose[2]))) < YAW_TOL:
        return np.zeros(3), True
    v_world = np.zeros(2)
    if d_goal >= XY_TOL:
        to_carrot = route.at(s + LOOKAHEAD) - pose[:2]
        speed = min(V_MAX, math.sqrt(2.0 * 0.8 * ACC_CMD * d_goal), max(K_LIN * d_goal, V_MIN))
        v_world = speed * to_carrot / max(float(np.hypot(*to_carrot)), 1e-9)
    c, sn = math.cos(pose[2]), math.sin(pose[2])
    vx, vy = c * v_world[0] + sn * v_world[1], -sn * v_world[0] + c * v_world[1]
    mag = abs(yaw_err)
    wz = math.copysign(min(W_MAX, K_YAW * mag, math.sqrt(2.0 * 0.8 * ACC_ROT_CMD * mag)), yaw_err)
    return np.array([vx, vy, wz if mag >= YAW_TOL / 2 else 0.0]), False


def simulate_door_run(rng: np.random.Generator) -> DoorRun:
    """Drive from :data:`START` through the door to :data:`GOAL` and hold there HOLD_S seconds.

    Raises RuntimeError if the scripted driver fails to reach the goal (a bug, not bad input).
    """
    route = _Route(ROUTE)
    dt = STEP_NS / 1e9
    origin, cells = occupancy()
    beams = ANGLE_MIN + ANGLE_INCREMENT * np.arange(SCAN_BEAMS)
    msgs: list[tuple[int, int, str, Callable[[RecordingWriter], None]]] = []
    latency = {name: ns for name, _, _, _, ns in TOPICS}

    def emit(topic: str, at_ns: int, fn: Callable[..., None], **kw: object) -> None:
        t = START_NS + at_ns + latency[topic] + int(rng.integers(0, 500_000))
        msgs.append((t, len(msgs), topic, partial(fn, topic=topic, t_ns=t, **kw)))

    W = RecordingWriter
    emit("/tf_static", 0, W.tf, transforms=[(START_NS, "base_link", "laser", LASER_MOUNT)])
    emit(
        "/map",
        0,
        W.occupancy_grid,
        stamp_ns=START_NS,
        frame_id="map",
        resolution=MAP_RESOLUTION,
        origin=origin,
        data=cells,
    )
    emit("/move_base_simple/goal", 0, W.pose_stamped, stamp_ns=START_NS, frame_id="map", pose=GOAL)

    spec = BaseSpec("holonomic", (ACC_BASE, ACC_BASE, ACC_ROT_BASE), dt)
    base = Base(spec, compose(inverse(map_to_odom(0.0)), START), rng)
    cmd = np.zeros(3)
    s, reached_ns, k = 0.0, -1, 0
    times, poses = [], []
    while True:
        t_ns = k * STEP_NS
        stamp = START_NS + t_ns
        m2o = map_to_odom(t_ns / 1e9)
        odom, vel = base.pose.copy(), base.velocity.copy()
        pose = compose(m2o, odom)
        times.append(t_ns)
        poses.append(pose)
        if k % 10 == 0:
            emit(
                "/odom",
                t_ns,
                W.odometry,
                stamp_ns=stamp,
                frame_id="odom",
                child_frame_id="base_link",
                pose=odom,
                twist=vel,
            )
            emit("/tf", t_ns, W.tf, transforms=[(stamp, "odom", "base_link", odom)])
        if k % 20 == 10:
            emit("/tf", t_ns, W.tf, transforms=[(stamp, "map", "odom", m2o)])
        if k % 20 == 5:
            ranges = ray_cast(compose(pose, LASER_MOUNT), beams)
            # Reported in whole millimetres, as lidar drivers do; it also lets the files compress.
            ranges = np.round(ranges + rng.normal(0.0, RANGE_NOISE, SCAN_BEAMS), 3)
            emit(
                "/scan",
                t_ns,
                W.laser_scan,
                stamp_ns=stamp,
                frame_id="laser",
                angle_min=ANGLE_MIN,
                angle_increment=ANGLE_INCREMENT,
                range_min=RANGE_MIN,
                range_max=RANGE_MAX,
                ranges=ranges.astype(np.float32),
            )
        if k % 20 == 0:
            s = route.project(pose[:2], s)
            if reached_ns < 0 and k % 200 == 0:
                emit(
                    "/plan",
                    t_ns,
                    W.path,
                    stamp_ns=stamp,
                    frame_id="map",
                    poses=route.plan_from(pose[:2], s),
                )
            wish, done = _drive(route, pose, s)
            if done and reached_ns < 0:
                reached_ns = t_ns
            cmd = ramp(cmd, wish, ACC_CMD * 0.1, ACC_ROT_CMD * 0.1)
            base.command(cmd)
            emit("/cmd_vel", t_ns, W.twist, twist=cmd)
        if reached_ns >= 0 and t_ns >= reached_ns + HOLD_S * 1e9:
            break
        if t_ns > MAX_S * 1e9:
            raise RuntimeError(f"the scripted driver did not reach the goal in {MAX_S} s")
        base.step()
        k += 1
    msgs.sort(key=lambda m: (m[0], m[1]))
    return DoorRun(
        t_ns=np.asarray(times, dtype=np.int64),
        map_pose=np.asarray(poses),
        reached_ns=reached_ns,
        messages=[Message(t, topic, fn) for t, _, topic, fn in msgs],
    )
