"""Open-loop replay: every tick of a recording through a planner, one result row per tick.

The robot moves as recorded; at each controller tick the planner sees the local costmap (built
from the recorded scans, or the recorded costmap), the odometry and the plan, and its decision is
recorded beside what the robot really did. :class:`Replay` is a thin driver of the tick engine
(:mod:`dwatune.engine`) over an open :class:`Recording` and a resolved :class:`Profile`. Rows are
produced as ticks are planned, so an interrupted or failing replay keeps every finished tick.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Literal

from dwatune.costmap import LocalCostmap, RecordedCostmaps
from dwatune.engine import (
    BuiltCostmaps,
    CostmapSource,
    Engine,
    RecordingFrames,
    TickResult,
    TickSink,
)
from dwatune.engine.frames import PlanChoice
from dwatune.errors import RecordingError, UsageError
from dwatune.planners.base import Planner, build_planner, load_planner
from dwatune.profiles import Profile, resolve_profile
from dwatune.recording import ReadOptions, Recording, open_recording
from dwatune.recording.ticks import VelocitySource

CostmapChoice = Literal["scans", "recorded"]
# diff_drive_controller's cmd_vel_timeout default, the base driver timeout most robots run
CMD_HOLD_S = 0.5

__all__ = [
    "CMD_HOLD_S",
    "CostmapChoice",
    "PlanChoice",
    "Replay",
    "ReplayOptions",
    "TickResult",
    "TickSink",
    "open_for_replay",
    "prepare_replay",
    "recording_frames",
    "scan_costmaps",
]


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


@dataclass(slots=True)
class Replay:
    """A prepared replay: the opened recording, resolved profile and a fresh planner (with a
    throwaway of the same configuration that warms the kernels up)."""

    recording: Recording
    profile: Profile[Any]
    planner: Planner
    planner_name: str
    options: ReplayOptions
    warm_up: Planner | None = None

    def ticks(self) -> Iterator[TickResult]:
        """Yield each tick's result in time order (the planner keeps its state across them)."""
        rec, opts = self.recording, self.options
        recorded = RecordedCostmaps(rec) if opts.costmap == "recorded" else None
        costmaps: CostmapSource
        if recorded is None:
            costmaps = scan_costmaps(self.profile, rec.odom_frame)
        else:
            costmaps = BuiltCostmaps(recorded)
        frames = recording_frames(rec, self.profile, opts, recorded)
        engine = Engine(self.planner, costmaps, self.profile, rec.start_ns, self.warm_up)
        self.warm_up = None
        yield from engine.run_ticks(frames)


def scan_costmaps(profile: Profile[Any], frame_id: str) -> BuiltCostmaps:
    """Costmaps built from the scans with the profile's layers (and a throwaway to warm up)."""

    def fresh() -> LocalCostmap:
        return LocalCostmap(profile.costmap, profile.footprint, frame_id=frame_id)

    return BuiltCostmaps(fresh(), fresh)


def recording_frames(
    rec: Recording,
    profile: Profile[Any],
    opts: ReplayOptions,
    recorded: RecordedCostmaps | None = None,
) -> RecordingFrames:
    """The frames ``opts`` asks of ``rec`` at the profile's controller frequency; with recorded
    costmaps, from the first costmap on (as ticks start once odometry and a plan exist).

    Raises:
        RecordingError: A needed input is missing, or the span is empty.
    """
    start_ns = None if opts.start_s is None else rec.start_ns + round(opts.start_s * 1e9)
    end_ns = None if opts.end_s is None else rec.start_ns + round(opts.end_s * 1e9)
    if recorded is not None:
        first = int(recorded.times[0])
        start_ns = first if start_ns is None else max(start_ns, first)
    cm = profile.costmap
    horizon = opts.future_horizon_m or min(cm.width, cm.height) / 2.0
    return RecordingFrames(
        rec,
        profile.controller_frequency,
        plan=opts.plan,
        scans=opts.costmap == "scans",
        start_ns=start_ns,
        end_ns=end_ns,
        window_s=opts.window_s,
        read=opts.read,
        future_horizon_m=horizon,
        # far enough that the plan's end is off the costmap wherever the robot is
        future_beyond_m=math.hypot(cm.width, cm.height) + horizon,
        cmd_hold_s=opts.cmd_hold_s,
        velocity_from=opts.velocity_from,
    )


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
    rec = open_for_replay(paths, opts)
    config = profile.config()
    instance = build_planner(cls, config, keep_rollouts)
    return Replay(rec, profile, instance, planner, opts, build_planner(cls, config))


def open_for_replay(paths: Sequence[Path | str], options: ReplayOptions) -> Recording:
    """Open the recording as a replay with ``options`` reads it, and check it has what that
    replay needs (odometry, the plan and costmap sources asked for).

    Raises:
        RecordingError: The recording cannot be read or lacks an input (named in the message).
    """
    opts = options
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
    return rec


def _fields(read: ReadOptions) -> dict[str, Any]:
    return {name: getattr(read, name) for name in read.__dataclass_fields__}
