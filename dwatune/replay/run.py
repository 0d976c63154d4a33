"""Open-loop replay: every tick of a recording through a planner, one result row per tick.

The robot moves as recorded; at each controller tick the planner sees the local costmap (built
from the recorded scans, or the recorded costmap), the odometry and the plan, and its decision is
recorded beside what the robot really did. Rows are produced as ticks are planned, so an
interrupted or failing replay keeps every finished tick.
"""

from __future__ import annotations

import dataclasses
import functools
import logging
import math
import time
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal, Protocol

import numpy as np

from dwatune.costmap import LocalCostmap, RecordedCostmaps
from dwatune.errors import RecordingError, UsageError
from dwatune.planners.base import Planner, build_planner, load_planner
from dwatune.profiles import Profile, resolve_profile
from dwatune.recording import ReadOptions, Recording, open_recording
from dwatune.recording.ticks import TickGrid, VelocitySource, grid_frames, tick_grid
from dwatune.recording.windows import ScanWindows
from dwatune.replay.clearance import ObstacleDistance, constant_velocity_rollout, judge_rollout
from dwatune.types import Costmap, Decision, DecisionStatus, Frame, PlannerInput, SampleStatus

log = logging.getLogger(__name__)

DBL_MAX = float(np.finfo(np.float64).max)

PlanChoice = Literal["recorded", "odom-future"]
CostmapChoice = Literal["scans", "recorded"]

# Statuses that mean the limits removed a sample before any rollout, and that a rollout was
# illegal: each status's group (0 neither), to tally samples with one bincount.
_GROUP = np.zeros(len(SampleStatus), dtype=np.intp)
_GROUP[[SampleStatus.TOO_SLOW, SampleStatus.TOO_FAST, SampleStatus.NO_MOTION]] = 1
_GROUP[[SampleStatus.COLLISION, SampleStatus.OFF_MAP, SampleStatus.NO_PATH]] = 2
_GROUP[SampleStatus.OSCILLATION] = 2
# Horizon (s) over which a command without a rollout (eband) is checked for collisions.
COMMAND_HORIZON_S = 1.7
# diff_drive_controller's cmd_vel_timeout default, the base driver timeout most robots run
CMD_HOLD_S = 0.5


@dataclass(frozen=True, slots=True)
class ReplayOptions:
    """What to replay: span (s from the recording's start), plan and costmap sources."""

    start_s: float | None = None
    end_s: float | None = None
    plan: PlanChoice = "recorded"
    costmap: CostmapChoice = "scans"
    read: ReadOptions = field(default_factory=ReadOptions)
    window_s: float | None = 60.0
    """Ticks planned per read of the scans' beams and the plans' poses, so that memory does not
    grow with the recording; None reads them all up front. The results are the same either
    way."""
    future_horizon_m: float | None = None
    """odom-future: metres of path ahead in the plan (None: half the costmap's smaller side)."""
    cmd_hold_s: float = CMD_HOLD_S
    """A recorded command counts for this long after it (the base driver's command timeout)."""
    velocity_from: VelocitySource = "odometry"
    """The planners' velocity: the odometry's twist, or the velocity its poses imply."""

    def __post_init__(self) -> None:
        if self.window_s is not None and not (math.isfinite(self.window_s) and self.window_s > 0.0):
            msg = f"replay window {self.window_s} s: expected a positive number of seconds"
            raise UsageError(msg)


@dataclass(frozen=True, slots=True)
class TickResult:
    """One tick as the replay saw and decided it (the row, and the objects behind it)."""

    row: dict[str, Any]
    frame: Frame
    input: PlannerInput
    decision: Decision


class TickSink(Protocol):
    """Receives every tick as it is planned (e.g. the MCAP writer)."""

    def add(self, tick: TickResult) -> None:
        """Take one planned tick."""


@dataclass(slots=True)
class Replay:
    """A prepared replay: the opened recording, resolved profile and a fresh planner."""

    recording: Recording
    profile: Profile[Any]
    planner: Planner
    planner_name: str
    options: ReplayOptions
    warm_up: Planner | None = None

    def ticks(self) -> Iterator[TickResult]:
        """Yield each tick's result in time order (the planner keeps its state across them)."""
        rec, opts, profile = self.recording, self.options, self.profile
        start_ns = None if opts.start_s is None else rec.start_ns + round(opts.start_s * 1e9)
        end_ns = None if opts.end_s is None else rec.start_ns + round(opts.end_s * 1e9)
        recorded = RecordedCostmaps(rec) if opts.costmap == "recorded" else None
        if recorded is not None:
            # Ticks start once a costmap exists, as they start once odometry and a plan do.
            first = int(recorded.times[0])
            start_ns = first if start_ns is None else max(start_ns, first)
        local = LocalCostmap(profile.costmap, profile.footprint, frame_id=rec.odom_frame)
        source = recorded or local
        grid = tick_grid(
            rec,
            profile.controller_frequency,
            plan=opts.plan,
            require_scans=opts.costmap == "scans",
            start_ns=start_ns,
            end_ns=end_ns,
            velocity_from=opts.velocity_from,
        )
        distance: ObstacleDistance | None = None
        for frame in self._frames(grid):
            if self.warm_up is not None and recorded is None:
                # As for the planner below: compile the costmap kernels outside the timings.
                fresh = LocalCostmap(profile.costmap, profile.footprint, frame_id=rec.odom_frame)
                fresh.update(frame.pose, frame.scans, frame.time_ns)
            t0 = time.perf_counter()
            costmap = source.update(frame.pose, frame.scans, frame.time_ns)
            costmap_s = time.perf_counter() - t0
            if distance is None or distance.costmap is not costmap:
                distance = ObstacleDistance(costmap)
            # The plan's receive time tells plan messages apart (each odom-future plan is new).
            plan, plan_id = (
                (None, None) if frame.plan is None else (frame.plan.poses, frame.plan.time_ns)
            )
            # eband's setPlan retry clears the costmap the replay owns (resetLayers).
            resets: list[bool] = []
            reset = functools.partial(_reset_costmap, source, resets)
            inp = PlannerInput(
                costmap, frame.pose, frame.velocity, plan, frame.time_ns, plan_id, reset
            )
            if self.warm_up is not None:
                # A throwaway planner compiles (or loads) the numba kernels, so that neither the
                # real planner's state nor the first tick's planning time carries that cost.
                self.warm_up.plan(dataclasses.replace(inp, reset_costmap=None))
                self.warm_up = None
            t1 = time.perf_counter()
            decision = self.planner.plan(inp)
            plan_s = time.perf_counter() - t1
            row = _row(rec, frame, decision, distance, profile, costmap_s, plan_s)
            row["costmap_reset"] = bool(resets)
            yield TickResult(row, frame, inp, decision)

    def _frames(self, grid: TickGrid) -> Iterator[Frame]:
        """The frames of ``grid``; with a window, a window of ticks at a time, each from the
        recording with only the scans and plans those ticks see (their beams and poses read
        then)."""
        rec, opts, cm = self.recording, self.options, self.profile.costmap
        scans = opts.costmap == "scans"
        horizon = opts.future_horizon_m or min(cm.width, cm.height) / 2.0
        kwargs: dict[str, Any] = {
            "plan": opts.plan,
            "require_scans": scans,
            "plan_time": "tick",
            "future_horizon_m": horizon,
            # far enough that the plan's end is off the costmap wherever the robot is
            "future_beyond_m": math.hypot(cm.width, cm.height) + horizon,
            "cmd_hold_s": opts.cmd_hold_s,
        }
        if opts.window_s is None:
            yield from grid_frames(rec, grid, range(grid.count), **kwargs)
            return
        step = max(1, round(opts.window_s * 1e9 / grid.period_ns))
        with ScanWindows(rec, opts.read) as windows:
            for first in range(0, grid.count, step):
                ticks = range(first, min(grid.count, first + step))
                seen: dict[str, Any] = {}
                if scans:
                    seen["scans"] = windows.read(_scans_received(rec, grid, ticks))
                if opts.plan == "recorded":
                    seen["plan"] = windows.plan(_plans_seen(rec, grid, ticks))
                yield from grid_frames(dataclasses.replace(rec, **seen), grid, ticks, **kwargs)


def _reset_costmap(source: LocalCostmap | RecordedCostmaps, resets: list[bool]) -> Costmap:
    """Clear ``source`` as ``resetLayers`` does, note it in ``resets``, return the cleared map."""
    resets.append(True)
    return source.reset()


def _plans_seen(rec: Recording, grid: TickGrid, ticks: range) -> range:
    """The plan messages (indices in time order) ``ticks`` see: from the latest at or before
    the first tick to the latest at or before the last."""
    if rec.plan is None:
        return range(0)
    first = grid.start_ns + grid.period_ns * ticks.start
    last = grid.start_ns + grid.period_ns * (ticks.stop - 1)
    a, b = (np.searchsorted(rec.plan.t, [first, last], side="right") - 1).tolist()
    return range(max(a, 0), b + 1)


def _scans_received(rec: Recording, grid: TickGrid, ticks: range) -> tuple[int, int]:
    """The receive times (first, last) of the scans ``ticks`` see: for each scanner, from its
    latest scan at or before the first tick to its latest at or before the last."""
    first = grid.start_ns + grid.period_ns * ticks.start
    last = grid.start_ns + grid.period_ns * (ticks.stop - 1)
    lo, hi = [], []
    for s in rec.scans:
        a, b = np.searchsorted(s.t, [first, last], side="right") - 1
        if b >= 0:
            received = s.stream.receive[max(a, 0) : b + 1]
            lo.append(int(received.min()))
            hi.append(int(received.max()))
    return (min(lo), max(hi)) if lo else (0, -1)


def _row(
    rec: Recording,
    frame: Frame,
    decision: Decision,
    distance: ObstacleDistance,
    profile: Profile[Any],
    costmap_s: float,
    plan_s: float,
) -> dict[str, Any]:
    cmd = frame.cmd if frame.cmd is not None else np.full(3, np.nan)
    row: dict[str, Any] = {
        "tick": frame.index,
        "time_s": (frame.time_ns - rec.start_ns) / 1e9,
        "stamp_ns": frame.time_ns,
        "x": frame.pose[0],
        "y": frame.pose[1],
        "yaw": frame.pose[2],
        "vx": frame.velocity[0],
        "vy": frame.velocity[1],
        "omega": frame.velocity[2],
        "cmd_vx": decision.command[0],
        "cmd_vy": decision.command[1],
        "cmd_omega": decision.command[2],
        "rec_vx": cmd[0],
        "rec_vy": cmd[1],
        "rec_omega": cmd[2],
        "status": decision.status.value,
        "mode": decision.mode,
        "has_plan": frame.plan is not None,
        "odom_age_s": math.nan if frame.odom_ns is None else (frame.time_ns - frame.odom_ns) / 1e9,
    }
    samples = decision.samples
    if samples is not None:
        status = samples.status.astype(np.intp)
        _, limited, illegal = np.bincount(_GROUP[status], minlength=3).tolist()
        n = len(samples)
        row["samples_tried"] = n
        row["samples_within_limits"] = n - limited
        row["samples_collision_free"] = n - limited - illegal
        row["samples_kept"] = int(np.count_nonzero(status == SampleStatus.KEPT))
        chosen = samples.chosen
        row["best_total"] = _applicable(samples.total[chosen]) if chosen >= 0 else math.nan
        terms = (
            [_applicable(v) for v in samples.terms[chosen].tolist()]
            if chosen >= 0
            else [math.nan] * len(samples.term_names)
        )
        row.update(zip(_term_columns(samples.term_names), terms, strict=True))
        rollout = samples.chosen_rollout
        judged = chosen >= 0 and rollout is not None
    else:
        row.update(samples_tried=0, samples_within_limits=0, samples_collision_free=0)
        row.update(samples_kept=0, best_total=_applicable(decision.cost))
        rollout = None
        judged = False
    # A NaN command (eband with fix_zero_speed_nan false) has no rollout to check.
    moving = bool(np.any(decision.command != 0.0)) and bool(np.isfinite(decision.command).all())
    if rollout is None and decision.status is DecisionStatus.OK and moving:
        rollout = constant_velocity_rollout(
            frame.pose, decision.command, COMMAND_HORIZON_S, 1.0 / profile.controller_frequency
        )
    row.update(judge_rollout(distance, profile.footprint, rollout, judged))
    here = distance.along(profile.footprint, frame.pose[None, :])
    row["actual_clearance_m"] = here if math.isfinite(here) else math.nan
    row["actual_collision"] = bool(here == 0.0)
    row["costmap_ms"] = 1e3 * costmap_s
    row["plan_ms"] = 1e3 * plan_s
    return row


def _applicable(value: float) -> float:
    """``value``, or NaN where it is not a real figure: an infinite total, or a term of
    DBL_MAX (dwa's map-grid critics on a stop or rotate check, whose grids were never made)."""
    return float(value) if abs(value) < DBL_MAX else math.nan


@functools.lru_cache(maxsize=32)
def _term_columns(names: tuple[str, ...]) -> tuple[str, ...]:
    return tuple(f"term_{name}" for name in names)


def prepare_replay(
    paths: Sequence[Path],
    planner: str,
    profiles: Sequence[Path] = (),
    sets: Sequence[str] = (),
    options: ReplayOptions | None = None,
    keep_rollouts: bool = False,
) -> Replay:
    """Open the recording, resolve the profile and build the planner; nothing is planned yet.

    Raises:
        PlannerError: The planner is unknown.
        ProfileError: A profile file or override is invalid.
        RecordingError: The recording lacks what the replay needs (named in the message).
    """
    opts = options or ReplayOptions()
    cls = load_planner(planner)
    profile = resolve_profile(cls.Params, profiles, sets)
    read = opts.read
    if opts.costmap == "recorded" and not read.read_costmap:
        read = ReadOptions(**{**_fields(read), "read_costmap": True})
    if opts.window_s is not None:
        read = ReadOptions(**{**_fields(read), "scan_beams": False, "plan_poses": False})
    rec = open_recording(paths, read)
    rec.require_odom()
    if opts.plan == "recorded" and rec.plan is None:
        msg = (
            f"{rec.name}: no global plan (nav_msgs/Path) found; name its topic with --plan-topic, "
            "or replay with --plan odom-future (the robot's own recorded path as the plan)"
        )
        raise RecordingError(msg)
    if opts.costmap == "recorded" and not rec.costmaps:
        msg = (
            f"{rec.name}: no recorded local costmap (nav_msgs/OccupancyGrid) found; name it with "
            "--costmap-topic, or build the costmap from scans with --costmap scans"
        )
        raise RecordingError(msg)
    if opts.costmap == "scans" and not rec.scans:
        msg = (
            f"{rec.name}: no laser scans (sensor_msgs/LaserScan) to build the costmap from; "
            "name them with --scan-topic, or use a recorded costmap with --costmap recorded"
        )
        raise RecordingError(msg)
    config = profile.config()
    instance = build_planner(cls, config, keep_rollouts)
    return Replay(rec, profile, instance, planner, opts, build_planner(cls, config))


def _fields(read: ReadOptions) -> dict[str, Any]:
    return {name: getattr(read, name) for name in read.__dataclass_fields__}
