"""A recording's own world, start, goal and laser, for ``dwatune simulate REC``.

The world is the recording's ``/map`` (nav_msgs/OccupancyGrid), or a map accumulated from its
scans along its recorded path (:func:`scan_map`), as a mapper would: each scan kept once the
laser has moved 0.1 m or turned 0.1 rad since the last one kept (and the first); every beam
marks the cells it passes through as seen free and, where it hit, its end cell as seen
occupied (beams with no return clear out to ``range_max``); a cell is occupied (100) when at
least :data:`OCCUPIED_RATIO` of its sightings were hits (gmapping's ``occ_thresh``), free (0)
when it was seen otherwise, unknown (-1) when never seen. The grid covers the hits and the
laser's path with a margin of :data:`MARGIN_M`.

The world's frame is the map's frame, else ``map`` when the tf tree connects it to the
odometry's frame, else the odometry's frame. The start is the first odometry pose and the goal
the last goal message (or, with none, the last odometry pose), both moved into that frame. The
laser is the first scan's: its geometry and its mount on the base from tf.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

import numpy as np

from dwatune.errors import RecordingError, TransformError
from dwatune.geometry import compose, wrap_angle
from dwatune.recording import Recording, open_recording
from dwatune.simulate.config import LaserSpec
from dwatune.simulate.world import OCCUPIED, OccupancyMap
from dwatune.types import F64

WorldSource = Literal["auto", "map", "scans"]
OCCUPIED_RATIO = 0.25
MARGIN_M = 1.0
KEEP_DISTANCE_M, KEEP_TURN_RAD = 0.1, 0.1


@dataclass(frozen=True, slots=True)
class RecordedTask:
    """What ``simulate REC`` drives on: the world, its frame, start, goal and the laser, and
    where the world and the goal came from (``"/map"`` or ``"scans"``; ``"goal"`` or
    ``"last pose"``)."""

    world: OccupancyMap
    frame: str
    start: F64
    goal: F64
    laser: LaserSpec
    world_from: str
    goal_from: str


def _frame(rec: Recording, use_map: bool) -> str:
    if use_map and rec.map is not None and rec.map.frame_id:
        return rec.map.frame_id.lstrip("/")
    try:
        rec.tf.require_connected("map", rec.odom_frame)
    except TransformError:
        return rec.odom_frame
    return "map"


def _in(rec: Recording, frame: str, source: str, pose: F64, t_ns: int) -> F64:
    source = source.lstrip("/") or rec.odom_frame
    if source == frame:
        return np.asarray(pose, dtype=np.float64).copy()
    return compose(rec.tf.lookup(frame, source, t_ns), pose)


def scan_map(rec: Recording, frame: str, resolution: float) -> OccupancyMap:
    """The map accumulated from ``rec``'s scans in ``frame`` at ``resolution`` (module
    docstring).

    Raises:
        RecordingError: No scan has a known laser pose in ``frame``, or none hit anything.
    """
    if not (math.isfinite(resolution) and resolution > 0.0):
        msg = f"--resolution {resolution}: expected a positive number of metres"
        raise RecordingError(msg)
    rays: list[tuple[F64, F64, F64, float]] = []  # origin, angles, ranges, clearing length
    for timed in rec.scans:
        s = timed.stream
        poses, known = rec.tf.lookup_many(frame, s.frame_id, timed.t)
        last: F64 | None = None
        for i in np.flatnonzero(known).tolist():
            p = poses[i]
            if last is not None and (
                math.hypot(*(p[:2] - last[:2])) < KEEP_DISTANCE_M
                and abs(float(wrap_angle(p[2] - last[2]))) < KEEP_TURN_RAD
            ):
                continue
            last = p
            r = np.asarray(s.ranges[i], dtype=np.float64)
            angles = p[2] + s.angle_min[i] + s.angle_increment[i] * np.arange(r.shape[0])
            rays.append((p, angles, r, float(s.range_max[i])))
    hits = [
        np.column_stack([p[0] + r * np.cos(a), p[1] + r * np.sin(a)])[
            np.isfinite(r) & (r <= top) & (r > 0.0)
        ]
        for p, a, r, top in rays
    ]
    points = np.concatenate(hits) if hits else np.zeros((0, 2))
    if not rays or points.shape[0] == 0:
        msg = f"{rec.name}: no scan with a laser pose in {frame!r} saw an obstacle to map"
        raise RecordingError(msg)
    path = np.stack([p[:2] for p, _, _, _ in rays])
    lo = np.minimum(points.min(axis=0), path.min(axis=0)) - MARGIN_M
    hi = np.maximum(points.max(axis=0), path.max(axis=0)) + MARGIN_M
    cols, rows = (np.ceil((hi - lo) / resolution).astype(int)).tolist()
    seen_hit = np.zeros(rows * cols, dtype=np.int64)
    seen_free = np.zeros(rows * cols, dtype=np.int64)
    step = resolution / 2.0

    def cells(xy: F64) -> F64:
        ij = np.floor((xy - lo) / resolution).astype(np.int64)
        inside = (ij[:, 0] >= 0) & (ij[:, 0] < cols) & (ij[:, 1] >= 0) & (ij[:, 1] < rows)
        return np.unique(ij[inside, 1] * cols + ij[inside, 0])

    for (p, a, r, top), hit in zip(rays, hits, strict=True):
        returned = np.isfinite(r) & (r <= top) & (r > 0.0)
        length = np.where(returned, r - resolution / 2.0, top)
        d = np.arange(0.0, float(length.max(initial=0.0)), step)
        along = d[None, :] < length[:, None]
        xs = p[0] + d[None, :] * np.cos(a)[:, None]
        ys = p[1] + d[None, :] * np.sin(a)[:, None]
        seen_free[cells(np.column_stack([xs[along], ys[along]]))] += 1
        seen_hit[cells(hit)] += 1
    seen = seen_hit + seen_free
    data = np.full(rows * cols, -1, dtype=np.int8)
    data[seen > 0] = 0
    data[(seen_hit > 0) & (seen_hit >= OCCUPIED_RATIO * seen)] = OCCUPIED
    origin = np.array([lo[0], lo[1], 0.0])
    return OccupancyMap(data.reshape(rows, cols), resolution, origin, f"{rec.name} scans")


def _recorded_laser(rec: Recording) -> LaserSpec:
    timed = rec.scans[0]
    s = timed.stream
    n = s.ranges[0].shape[0]
    t0 = int(timed.t[0])
    mount = rec.tf.lookup(rec.base_frame, s.frame_id, t0)
    a0, inc = float(s.angle_min[0]), float(s.angle_increment[0])
    # A laser's scan is centred on its x axis here: an off-centre one turns the mount instead.
    centre = a0 + inc * (n - 1) / 2.0
    yaw = float(wrap_angle(mount[2] + centre))
    span = (int(timed.t[-1]) - t0) / 1e9
    rate = (timed.t.shape[0] - 1) / span if span > 0.0 else 10.0
    return LaserSpec(
        (float(mount[0]), float(mount[1]), yaw), float(s.range_min[0]), float(s.range_max[0]),
        math.degrees(abs(inc) * (n - 1)), n, rate, s.frame_id,
    )  # fmt: skip


def recorded_task(
    paths: Sequence[Path | str], world: WorldSource = "auto", resolution: float = 0.05
) -> RecordedTask:
    """The world, start, goal and laser of the recording at ``paths`` (module docstring);
    ``world`` picks ``/map`` or the scans (``auto``: the map when there is one).

    Raises:
        RecordingError: The recording cannot be read, has no odometry, neither a map nor scans
            (or not the one asked for), or a pose that cannot be moved into the world's frame.
    """
    rec = open_recording(paths)
    odom = rec.require_odom()
    if world == "map" and rec.map is None:
        msg = f"{rec.name}: no map (nav_msgs/OccupancyGrid on /map) to simulate in"
        msg += "; use --world scans"
        raise RecordingError(msg)
    if rec.map is None and not rec.scans:
        msg = (
            f"{rec.name}: neither a map (/map) nor laser scans to make the world from; "
            "simulate on a map file with --map"
        )
        raise RecordingError(msg)
    if world == "scans" and not rec.scans:
        msg = f"{rec.name}: no laser scans (sensor_msgs/LaserScan) to map; use --world map"
        raise RecordingError(msg)
    use_map = rec.map is not None and world != "scans"
    frame = _frame(rec, use_map)
    if use_map:
        g = rec.map
        assert g is not None
        grid = OccupancyMap(g.data, g.resolution, g.origin, f"{rec.name} /map")
    else:
        grid = scan_map(rec, frame, resolution)
    t_first, t_last = int(odom.t[0]), int(odom.t[-1])
    of = odom.stream.frame_id
    try:
        laser = _recorded_laser(rec) if rec.scans else LaserSpec()
        start = _in(rec, frame, of, odom.stream.pose[0], t_first)
        if rec.goal is not None and rec.goal.t.shape[0]:
            gs = rec.goal.stream
            goal = _in(rec, frame, gs.frame_ids[-1], gs.poses[-1][0], int(rec.goal.t[-1]))
            goal_from = f"goal on {gs.topic}"
        else:
            goal = _in(rec, frame, of, odom.stream.pose[-1], t_last)
            goal_from = "last pose"
    except TransformError as err:
        msg = f"{rec.name}: cannot place the start, goal and laser in {frame!r}: {err}"
        raise RecordingError(msg) from err
    return RecordedTask(grid, frame, start, goal, laser, "/map" if use_map else "scans", goal_from)
