"""The tick stream: a recording resampled at the controller frequency, in the odom frame.

At each tick the planner sees the latest message of each input at or before the tick, as a
controller running in move_base would; the recorded command is the one nearest in time, within
one tick, or the last one while a base driver would still hold it. Scans and plans are moved
into the odom frame once per message, not once per tick.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Literal, Protocol

import numpy as np
from numpy.typing import NDArray

from dwatune.errors import RecordingError, TransformError, UsageError
from dwatune.geometry import compose
from dwatune.recording.odometry import check_twist, pose_velocity
from dwatune.recording.streams import (
    F64,
    I64,
    OdomStream,
    PoseListStream,
    ScanStream,
    TwistStream,
)
from dwatune.recording.tf import TfBuffer
from dwatune.recording.timed import PlanSource, Timed
from dwatune.types import Frame, Path2D, Scan

log = logging.getLogger(__name__)

VelocitySource = Literal["odometry", "poses"]


class Recording(Protocol):
    """What the ticks are built from: a :class:`dwatune.recording.load.Recording`'s streams."""

    @property
    def name(self) -> str: ...
    @property
    def odom_frame(self) -> str: ...
    @property
    def start_ns(self) -> int: ...
    @property
    def scans(self) -> tuple[Timed[ScanStream], ...]: ...
    @property
    def plan(self) -> Timed[PoseListStream] | None: ...
    @property
    def goal(self) -> Timed[PoseListStream] | None: ...
    @property
    def cmd(self) -> Timed[TwistStream] | None: ...
    @property
    def tf(self) -> TfBuffer: ...
    def require_odom(self) -> Timed[OdomStream]:
        """The odometry stream (RecordingError when there is none)."""
        ...


def _span(
    rec: Recording, plan: PlanSource, require_scans: bool, start: int | None, end: int | None
) -> tuple[int, int]:
    odom = rec.require_odom()
    firsts, lasts = [int(odom.t[0])], [int(odom.t[-1])]
    if require_scans:
        if not rec.scans:
            msg = f"{rec.name}: no laser scans (sensor_msgs/LaserScan); name one with --scan-topic"
            raise RecordingError(msg)
        for s in rec.scans:
            if s.t.shape[0] == 0:
                msg = f"{rec.name}: scan topic {s.stream.topic} has no messages"
                raise RecordingError(msg)
        firsts += [int(s.t[0]) for s in rec.scans]
        lasts += [int(s.t[-1]) for s in rec.scans]
    if plan == "recorded":
        if rec.plan is None or rec.plan.t.shape[0] == 0:
            msg = (
                f"{rec.name}: no plan (nav_msgs/Path) recorded; "
                "replay with --plan odom-future or name one with --plan-topic"
            )
            raise RecordingError(msg)
        firsts.append(int(rec.plan.t[0]))
    lo, hi = max(firsts), min(lasts)
    inputs = (
        ["odometry"]
        + (["scans"] if require_scans else [])
        + (["plan"] if plan == "recorded" else [])
    )
    needed = ", ".join(inputs)
    if hi < lo:
        msg = f"{rec.name}: the inputs ({needed}) never overlap in time"
        raise RecordingError(msg)
    want_lo = lo if start is None else start
    want_hi = hi if end is None else end
    if want_lo > want_hi or want_lo > hi or want_hi < lo:
        origin = rec.start_ns
        asked = " ".join(
            f"{flag} {(value - origin) / 1e9:.3f}"
            for flag, value in (("--from", start), ("--to", end))
            if value is not None
        )
        msg = (
            f"{rec.name}: {asked} s is outside the span where the inputs ({needed}) all exist: "
            f"{(lo - origin) / 1e9:.3f} to {(hi - origin) / 1e9:.3f} s after the start"
        )
        raise RecordingError(msg)
    return max(lo, want_lo), min(hi, want_hi)


# Sensor poses are looked up for this many scans at a time: vectorised, bounded memory.
_SCAN_CHUNK = 256


@dataclass(slots=True)
class _ScanMover:
    """Moves one scanner's scans into odom: sensor poses looked up a chunk of scans at a time."""

    rec: Recording
    timed: Timed[ScanStream]
    _chunk: int = -1
    _origins: F64 = field(default_factory=lambda: np.zeros((0, 3)))
    _known: NDArray[np.bool_] = field(default_factory=lambda: np.zeros(0, dtype=bool))

    def _poses(self, chunk: int) -> tuple[F64, NDArray[np.bool_]]:
        t = self.timed.t[chunk * _SCAN_CHUNK : (chunk + 1) * _SCAN_CHUNK]
        return self.rec.tf.lookup_many(self.rec.odom_frame, self.timed.stream.frame_id, t)

    def clip(self, lo: int, hi: int) -> tuple[int, int]:
        """The span ``[lo, hi]`` cut to the scans whose sensor pose in odom is known: from the
        first to just before the scan after the last (tf that starts late or ends early).

        Raises:
            TransformError: It is known for no scan (the error says why).
        """
        times = self.timed.t
        first = last = -1
        for chunk in range(-(-times.shape[0] // _SCAN_CHUNK)):
            index = np.flatnonzero(self._poses(chunk)[1]) + chunk * _SCAN_CHUNK
            if index.shape[0]:
                first = int(index[0]) if first < 0 else first
                last = int(index[-1])
        if first < 0:
            self.rec.tf.lookup(self.rec.odom_frame, self.timed.stream.frame_id, int(times[0]))
        end = int(times[last + 1]) - 1 if last + 1 < times.shape[0] else hi
        return max(lo, int(times[first])), min(hi, end)

    def scan(self, i: int) -> Scan:
        s, t = self.timed.stream, int(self.timed.t[i])
        chunk, offset = divmod(i, _SCAN_CHUNK)
        if chunk != self._chunk:
            self._origins, self._known = self._poses(chunk)
            self._chunk = chunk
        if not self._known[offset]:
            self.rec.tf.lookup(self.rec.odom_frame, s.frame_id, t)  # raises the reason
        return Scan(
            topic=s.topic,
            frame_id=s.frame_id,
            time_ns=t,
            origin=np.array(self._origins[offset], np.float64),
            angle_min=float(s.angle_min[i]),
            angle_increment=float(s.angle_increment[i]),
            range_min=float(s.range_min[i]),
            range_max=float(s.range_max[i]),
            ranges=s.ranges[i],
        )


def odom_future(
    pose: F64,
    future: F64,
    horizon_m: float,
    beyond_m: float | None = None,
    spacing_m: float = 0.025,
    chunk: int = 256,
) -> F64:
    """The path ``future`` (the recorded poses from now on) over ``horizon_m`` of path ahead.

    The path starts at ``pose`` and keeps the poses within ``horizon_m`` of path length; of each
    ``spacing_m`` of path one pose is kept (a robot standing still gives one). Only the
    recording's last pose may end it: a path cut by the horizon goes on straight, in the
    direction it was heading, for ``beyond_m`` more (default ``4 * horizon_m``), so that its end,
    which the planners take for the goal, is off the costmap and never reached (a loop drive
    would otherwise end its plan where the robot is). Reads ``future`` a chunk at a time, so the
    cost follows the path kept, not the recording's length.
    """
    parts, length, last = [pose[None, :]], 0.0, pose
    cut = False
    for start in range(0, future.shape[0], chunk):
        block = future[start : start + chunk]
        steps = np.hypot(*np.diff(np.vstack([last[None, :2], block[:, :2]]), axis=0).T)
        arc = length + np.cumsum(steps)
        within = arc <= horizon_m
        parts.append(block[within])
        if not within.all():
            cut = True
            break
        length, last = float(arc[-1]), block[-1]
    path = np.concatenate(parts)
    arc = np.concatenate([[0.0], np.cumsum(np.hypot(*np.diff(path[:, :2], axis=0).T))])
    bins = np.floor(arc / spacing_m)
    keep = np.concatenate([[True], bins[1:] != bins[:-1]])
    kept = np.asarray(path[keep], np.float64)
    if not cut:
        return kept
    tail = _straight_on(path, arc, 4.0 * horizon_m if beyond_m is None else beyond_m, spacing_m)
    return np.concatenate([kept, tail])


def _straight_on(path: F64, arc: F64, length_m: float, spacing_m: float) -> F64:
    """Poses (K, 3) going on from ``path``'s end for ``length_m``, ``spacing_m`` apart, in the
    direction of its last ``spacing_m`` of travel (its last yaw where it did not move)."""
    end = path[-1]
    back = int(np.searchsorted(arc, arc[-1] - spacing_m, side="right")) - 1
    dx, dy = end[:2] - path[max(back, 0), :2]
    heading = math.atan2(dy, dx) if math.hypot(dx, dy) > 0.0 else float(end[2])
    steps = spacing_m * np.arange(1, math.ceil(length_m / spacing_m) + 1)
    return np.column_stack(
        [end[0] + steps * math.cos(heading), end[1] + steps * math.sin(heading),
         np.full(steps.shape[0], heading)]
    )  # fmt: skip


@dataclass(frozen=True, slots=True)
class TickGrid:
    """The ticks of a replay: tick ``k`` is at ``start_ns + k * period_ns``, for ``k`` from 0
    to ``count - 1``."""

    start_ns: int
    period_ns: int
    count: int
    with_goal: bool
    """Whether the recorded goal can be moved into odom (else frames have no goal)."""
    velocity: F64 | None = None
    """Each odometry message's velocity from its poses, used instead of its twist (else None)."""


def tick_grid(
    rec: Recording,
    frequency: float,
    *,
    plan: PlanSource,
    require_scans: bool,
    start_ns: int | None,
    end_ns: int | None,
    velocity_from: VelocitySource = "odometry",
) -> TickGrid:
    """The ticks :meth:`Recording.ticks` yields (see there); needs the scans' times and
    geometry, not their beams. Warns when the odometry's twist disagrees with its poses;
    ``velocity_from="poses"`` gives the frames the poses' velocity instead of the twist.

    Raises:
        UsageError: The frequency is out of range.
        RecordingError: A needed input is missing, or the span is empty.
        TransformError: A frame cannot be transformed into the odom frame.
    """
    if not (math.isfinite(frequency) and 1e-3 <= frequency <= 1e6):
        msg = f"controller frequency {frequency} Hz: expected 0.001 to 1000000 Hz"
        raise UsageError(msg)
    lo, hi = _span(rec, plan, require_scans, start_ns, end_ns)
    _check_frames(rec, plan, require_scans)
    movers = [_ScanMover(rec, timed) for timed in rec.scans] if require_scans else []
    for mover in movers:
        lo, hi = mover.clip(lo, hi)
        if hi < lo:
            msg = (
                f"{rec.name}: no ticks left: the pose of {mover.timed.stream.frame_id!r} "
                f"({mover.timed.stream.topic}) in {rec.odom_frame!r} is known only outside the "
                "span where the other inputs exist (and --from/--to)"
            )
            raise RecordingError(msg)
    period = round(1e9 / frequency)
    with_goal = rec.goal is not None and _goal_connected(rec)
    odom = rec.require_odom()
    velocity = None
    if velocity_from == "odometry":
        for found in check_twist(odom.t, odom.stream.pose, odom.stream.twist):
            log.warning("%s: %s", rec.name, found.describe(odom.stream.topic))
    elif velocity_from == "poses":
        # NaN only where no other message exists at all: standing still
        velocity = np.nan_to_num(pose_velocity(odom.t, odom.stream.pose), nan=0.0)
    else:
        msg = f"velocity source {velocity_from!r}: expected odometry or poses"
        raise UsageError(msg)
    return TickGrid(lo, period, (hi - lo) // period + 1, with_goal, velocity)


def grid_frames(
    rec: Recording,
    grid: TickGrid,
    ticks: range,
    *,
    plan: PlanSource,
    require_scans: bool,
    plan_time: Literal["stamp", "tick"],
    future_horizon_m: float,
    future_beyond_m: float | None = None,
    cmd_hold_s: float = 0.0,
) -> Iterator[Frame]:
    """The frames of ticks ``ticks`` (a part of ``range(grid.count)``) of ``grid``, from
    ``rec``, whose scans may be only those the ticks see (the rest as when ``grid`` was made).

    The odom-future plan is :func:`odom_future` over ``future_horizon_m`` (going on
    ``future_beyond_m`` where cut); a tick's recorded command is the one nearest within one
    tick, else the last one before it if at most ``cmd_hold_s`` old (a base driver holds it
    until its timeout).
    """
    if not (math.isfinite(future_horizon_m) and future_horizon_m > 0.0):
        msg = f"future horizon {future_horizon_m} m: expected a positive number of metres"
        raise UsageError(msg)
    if not (cmd_hold_s >= 0.0 and not math.isnan(cmd_hold_s)):
        msg = f"command hold {cmd_hold_s} s: expected 0 or more seconds"
        raise UsageError(msg)
    movers = [_ScanMover(rec, timed) for timed in rec.scans] if require_scans else []
    future = _Future(future_horizon_m, future_beyond_m)
    hold_ns = round(cmd_hold_s * 1e9) if math.isfinite(cmd_hold_s) else 2**62
    return _generate(rec, movers, grid, ticks, plan, plan_time, future, hold_ns)


@dataclass(frozen=True, slots=True)
class _Future:
    """How odom-future plans are cut (see :func:`odom_future`)."""

    horizon_m: float
    beyond_m: float | None


def iter_ticks(
    rec: Recording,
    frequency: float,
    *,
    plan: PlanSource,
    require_scans: bool,
    start_ns: int | None,
    end_ns: int | None,
    plan_time: Literal["stamp", "tick"],
    future_horizon_m: float,
    cmd_hold_s: float = 0.0,
    velocity_from: VelocitySource = "odometry",
) -> Iterator[Frame]:
    """The generator behind :meth:`Recording.ticks` (see there)."""
    grid = tick_grid(rec, frequency, plan=plan, require_scans=require_scans, start_ns=start_ns,
                     end_ns=end_ns, velocity_from=velocity_from)  # fmt: skip
    return grid_frames(rec, grid, range(grid.count), plan=plan, require_scans=require_scans,
                       plan_time=plan_time, future_horizon_m=future_horizon_m,
                       cmd_hold_s=cmd_hold_s)  # fmt: skip


def _check_frames(rec: Recording, plan: PlanSource, require_scans: bool) -> None:
    """Fail before the first tick when a frame the ticks need is not connected to odom."""
    needed = [s.stream.frame_id for s in rec.scans] if require_scans else []
    if plan == "recorded" and rec.plan is not None:
        needed += [f for f in rec.plan.stream.frame_ids if f]
    for frame in dict.fromkeys(needed):
        rec.tf.require_connected(rec.odom_frame, frame)


def _goal_connected(rec: Recording) -> bool:
    """Whether the goal can be moved into odom; the goal is optional, so a warning if not."""
    assert rec.goal is not None
    for frame in dict.fromkeys(f for f in rec.goal.stream.frame_ids if f):
        try:
            rec.tf.require_connected(rec.odom_frame, frame)
        except TransformError as err:
            log.warning("%s: goal on %s left out: %s", rec.name, rec.goal.stream.topic, err)
            return False
    return True


def _latest_many(t: I64, at: I64) -> list[int]:
    """For each of ``at``, the index of the last time at or before it (-1 if none)."""
    return (np.searchsorted(t, at, side="right") - 1).tolist()  # type: ignore[no-any-return]


def _nearest_many(times: I64, at: I64, within: int) -> list[int]:
    """For each of ``at``, the index of the nearest time if it is ``within`` ns (else -1):
    the earlier time when two are as near, the last message of several at the same time."""
    if times.shape[0] == 0:
        return [-1] * at.shape[0]
    j = np.searchsorted(times, at)
    before = np.clip(j - 1, 0, times.shape[0] - 1)
    after = np.searchsorted(times, times[np.clip(j, 0, times.shape[0] - 1)], side="right") - 1
    nearer = np.abs(times[after] - at) < np.abs(times[before] - at)
    pick = np.where((j == 0) | nearer, after, before)
    return np.where(np.abs(times[pick] - at) <= within, pick, -1).tolist()  # type: ignore[no-any-return]


def _held_many(times: I64, at: I64, within: int, hold: int) -> list[int]:
    """For each of ``at``, :func:`_nearest_many`'s index, else the last time before it if at
    most ``hold`` ns earlier (else -1)."""
    nearest = np.asarray(_nearest_many(times, at, within), dtype=np.intp)
    if hold <= 0 or times.shape[0] == 0:
        return nearest.tolist()  # type: ignore[no-any-return]
    latest = np.asarray(_latest_many(times, at), dtype=np.intp)
    fresh = (latest >= 0) & (at - times[np.maximum(latest, 0)] <= hold)
    return np.where(nearest >= 0, nearest, np.where(fresh, latest, -1)).tolist()  # type: ignore[no-any-return]


# Tick times are resolved to message indices this many at a time: vectorised, bounded memory.
_BLOCK = 1024


def _generate(
    rec: Recording,
    movers: list[_ScanMover],
    grid: TickGrid,
    ticks: range,
    plan: PlanSource,
    plan_time: Literal["stamp", "tick"],
    future: _Future,
    hold_ns: int,
) -> Iterator[Frame]:
    o = rec.require_odom()
    scan_cache: list[tuple[int, Scan | None]] = [(-1, None) for _ in movers]
    plan_cache: tuple[int, Path2D | None] = (-1, None)
    no_index = [-1] * _BLOCK
    lo, period, with_goal = grid.start_ns, grid.period_ns, grid.with_goal
    for first in range(ticks.start, ticks.stop, _BLOCK):
        at = lo + period * np.arange(first, min(ticks.stop, first + _BLOCK), dtype=np.int64)
        odom_i = _latest_many(o.t, at)
        odom_t = o.t[np.asarray(odom_i, dtype=np.intp)].tolist()
        scan_i = [_latest_many(m.timed.t, at) for m in movers]
        plan_i = _latest_many(rec.plan.t, at) if rec.plan is not None else no_index
        goal_i = _latest_many(rec.goal.t, at) if rec.goal is not None and with_goal else no_index
        cmd_i = _held_many(rec.cmd.t, at, period, hold_ns) if rec.cmd is not None else no_index
        moves = _Moves(rec, at if plan_time == "tick" else None)
        for b, t in enumerate(at.tolist()):
            i = odom_i[b]
            pose = o.stream.pose[i]
            scans: list[Scan] = []
            for j, mover in enumerate(movers):
                si = scan_i[j][b]
                if si < 0:
                    continue
                if scan_cache[j][0] != si:
                    scan_cache[j] = (si, mover.scan(si))
                cached = scan_cache[j][1]
                if cached is not None:
                    scans.append(cached)
            path: Path2D | None = None
            pi = plan_i[b]
            if plan == "recorded" and rec.plan is not None and pi >= 0:
                if plan_time == "tick" or plan_cache[0] != pi:
                    plan_cache = (pi, _plan_at(rec, moves, pi, b))
                path = plan_cache[1]
            elif plan == "odom-future":
                poses = odom_future(pose, o.stream.pose[i + 1 :], future.horizon_m, future.beyond_m)
                path = Path2D(poses, rec.odom_frame, t)
            ci = cmd_i[b]
            yield Frame(
                index=first + b,
                time_ns=t,
                pose=pose.copy(),
                velocity=(o.stream.twist if grid.velocity is None else grid.velocity)[i].copy(),
                scans=tuple(scans),
                plan=path,
                goal=_goal(rec, moves, goal_i[b], b),
                cmd=np.array(rec.cmd.stream.twist[ci], np.float64) if ci >= 0 and rec.cmd else None,
                odom_ns=odom_t[b],
            )


@dataclass(slots=True)
class _Moves:
    """Moves plans and goals into odom: at the ticks ``at`` (a block of them), each frame's
    transforms looked up for the whole block at once; without ``at``, at the message stamps."""

    rec: Recording
    at: I64 | None
    _known: dict[str, tuple[F64, NDArray[np.bool_]]] = field(default_factory=dict)

    def into_odom(self, frame: str, poses: F64, b: int, stamp: int) -> F64:
        """``poses`` in ``frame`` moved into odom at tick ``b`` of the block (or at ``stamp``).

        Raises:
            TransformError: The transform is not known then.
        """
        rec = self.rec
        if not frame or frame == rec.odom_frame:
            return poses
        if self.at is None:
            return compose(rec.tf.lookup(rec.odom_frame, frame, stamp), poses)
        if frame not in self._known:
            self._known[frame] = rec.tf.lookup_many(rec.odom_frame, frame, self.at)
        moved, ok = self._known[frame]
        if not ok[b]:
            rec.tf.lookup(rec.odom_frame, frame, int(self.at[b]))  # raises the reason
        return compose(moved[b], poses)


def _plan_at(rec: Recording, moves: _Moves, pi: int, b: int) -> Path2D | None:
    """Plan message ``pi`` moved into odom; None for an empty Path (move_base's "no plan")."""
    assert rec.plan is not None
    p = rec.plan.stream
    stamp = int(rec.plan.t[pi])
    poses = moves.into_odom(p.frame_ids[pi], p.poses[pi], b, stamp)
    return Path2D(poses, p.frame_ids[pi], stamp) if len(poses) else None


def _goal(rec: Recording, moves: _Moves, gi: int, b: int) -> F64 | None:
    """Goal message ``gi`` in odom, or None (none yet, or its transform is not known then)."""
    if rec.goal is None or gi < 0:
        return None
    g = rec.goal.stream
    try:
        moved = moves.into_odom(g.frame_ids[gi], g.poses[gi], b, int(rec.goal.t[gi]))
    except TransformError:
        return None
    return np.array(moved[0], np.float64)
