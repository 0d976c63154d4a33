"""The ticks ``plot-window`` draws: replayed from a recording, or planned once on made-up input.

A recorded tick is replayed from the recording's start, so the planner's state (oscillation
flags, escape mode, stored plan) is the one ``dwatune replay`` has at that tick; every rollout
is kept. Without a recording the planner plans once, from a fresh state, at a given velocity on
an empty costmap or on a map image, with a straight plan.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dwatune.costmap.inflation import inflate
from dwatune.errors import RecordingError, UsageError
from dwatune.planners.base import build_planner, describe, load_planner
from dwatune.planners.description import WindowDescription
from dwatune.profiles import Profile, resolve_profile
from dwatune.replay import ReplayOptions, prepare_replay
from dwatune.replay.run import Replay
from dwatune.types import F64, Cost, Costmap, Decision, PlannerInput

# map_server's defaults for reading an occupancy image (negate 0).
OCCUPIED_THRESH = 0.65
FREE_THRESH = 0.196


@dataclass(frozen=True, slots=True)
class Side:
    """One planner with its profile: files merged in order, then ``--set`` overrides."""

    planner: str
    profiles: tuple[Path, ...] = ()
    sets: tuple[str, ...] = ()

    @property
    def label(self) -> str:
        """The profile as a title shows it: file names, then the overrides."""
        files = " + ".join(p.name for p in self.profiles) or "defaults"
        return " ".join([files, *(f"--set {s}" for s in self.sets)])


@dataclass(frozen=True, slots=True)
class WindowTick:
    """One planned tick and everything its figure needs.

    ``time_s`` is seconds after the recording's start and ``index`` the replay's tick number
    (both None without a recording); ``recorded`` the recorded command nearest the tick;
    ``description`` the planner's own account of what it searched (None: it gives none).
    """

    side: Side
    profile: Profile[Any]
    input: PlannerInput
    decision: Decision
    source: str
    time_s: float | None = None
    index: int | None = None
    recorded: F64 | None = None
    description: WindowDescription | None = None

    @property
    def sim_period(self) -> float:
        """h = 1 / controller_frequency."""
        return 1.0 / self.profile.controller_frequency


def _replay(paths: Sequence[Path], side: Side, options: ReplayOptions) -> Replay:
    return prepare_replay(
        list(paths), side.planner, list(side.profiles), list(side.sets), options, True
    )


def _ticks(replay: Replay, side: Side) -> Iterator[WindowTick]:
    name = replay.recording.name
    for t in replay.ticks():
        yield WindowTick(
            side,
            replay.profile,
            t.input,
            t.decision,
            name,
            float(t.row["time_s"]),
            int(t.frame.index),
            t.frame.cmd,
            describe(replay.planner, t.input, t.decision),
        )


def _duration(replay: Replay) -> float:
    rec = replay.recording
    return (rec.end_ns - rec.start_ns) / 1e9


def _check_time(replay: Replay, flag: str, value: float) -> None:
    span = _duration(replay)
    if not (math.isfinite(value) and 0.0 <= value <= span):
        msg = (
            f"{replay.recording.name}: {flag} {value:g} s is outside the recording, which spans "
            f"0 to {span:.2f} s after its start"
        )
        raise UsageError(msg)


def _outside_ticks(name: str, flag: str, value: float, first: float, last: float | None) -> str:
    where = f"{first:.2f} to {last:.2f} s" if last is not None else f"{first:.2f} s on"
    return (
        f"{name}: {flag} {value:g} s is outside the span the replay has ticks for ({where} after "
        "the start: where odometry, scans and a plan all exist)"
    )


def tick_at(
    paths: Sequence[Path], side: Side, at_s: float, options: ReplayOptions | None = None
) -> WindowTick:
    """Replay from the start and return the tick nearest ``at_s`` (s after the start).

    Raises:
        UsageError: ``at_s`` is outside the recording or the span it has ticks for.
        RecordingError, ProfileError, PlannerError: as ``dwatune replay``.
    """
    replay = _replay(paths, side, options or ReplayOptions())
    _check_time(replay, "--at", at_s)
    half = 0.5 / replay.profile.controller_frequency
    prev: WindowTick | None = None
    first: float | None = None
    for tick in _ticks(replay, side):
        assert tick.time_s is not None
        first = tick.time_s if first is None else first
        if tick.time_s >= at_s:
            if prev is not None and prev.time_s is not None:
                return prev if at_s - prev.time_s <= tick.time_s - at_s else tick
            if tick.time_s - at_s > half:
                raise UsageError(_outside_ticks(tick.source, "--at", at_s, tick.time_s, None))
            return tick
        prev = tick
    if prev is None or prev.time_s is None or first is None:
        msg = f"{replay.recording.name}: the replay has no ticks"
        raise RecordingError(msg)
    if at_s - prev.time_s > half:
        raise UsageError(_outside_ticks(prev.source, "--at", at_s, first, prev.time_s))
    return prev


def ticks_between(
    paths: Sequence[Path],
    side: Side,
    from_s: float | None,
    to_s: float | None,
    options: ReplayOptions | None = None,
    every: int = 1,
) -> Iterator[WindowTick]:
    """Replay from the start; yield every ``every``-th tick from ``from_s`` to ``to_s``.

    The span is checked before the first tick is planned (UsageError outside the recording);
    a span with no tick in it is a UsageError naming the ticks' span.
    """
    if every < 1:
        msg = f"--every {every}: expected a whole number >= 1"
        raise UsageError(msg)
    replay = _replay(paths, side, options or ReplayOptions())
    for flag, value in (("--from", from_s), ("--to", to_s)):
        if value is not None:
            _check_time(replay, flag, value)
    lo = -math.inf if from_s is None else from_s - 1e-6
    hi = math.inf if to_s is None else to_s + 1e-6
    if lo > hi:
        msg = f"--from {from_s:g} s is after --to {to_s:g} s"
        raise UsageError(msg)
    return _between(replay, side, lo, hi, every, (from_s, to_s))


def _between(
    replay: Replay,
    side: Side,
    lo: float,
    hi: float,
    every: int,
    asked: tuple[float | None, float | None],
) -> Iterator[WindowTick]:
    first: float | None = None
    last: float | None = None
    taken = 0
    for tick in _ticks(replay, side):
        assert tick.time_s is not None
        if tick.time_s > hi:
            if first is None:
                first = tick.time_s
            elif taken == 0:
                msg = (
                    f"{replay.recording.name}: no tick from --from {asked[0]:g} s to --to "
                    f"{asked[1]:g} s (ticks every {1.0 / replay.profile.controller_frequency:g} s)"
                )
                raise UsageError(msg)
            break
        first = tick.time_s if first is None else first
        last = tick.time_s
        if tick.time_s >= lo:
            if taken % every == 0:
                yield tick
            taken += 1
    if taken == 0:
        flag, value = ("--from", asked[0]) if asked[0] is not None else ("--to", asked[1])
        name = replay.recording.name
        raise UsageError(_outside_ticks(name, flag, value or 0.0, first or 0.0, last))


def paired(
    primary: Iterator[WindowTick], secondary: Iterator[WindowTick]
) -> Iterator[tuple[WindowTick, WindowTick]]:
    """Pair each primary tick with the last secondary tick at or before its time (the first
    secondary tick while there is none yet)."""
    pending = next(secondary, None)
    current: WindowTick | None = None
    for tick in primary:
        t = tick.time_s if tick.time_s is not None else math.inf
        while pending is not None and (current is None or (pending.time_s or 0.0) <= t + 1e-9):
            current, pending = pending, next(secondary, None)
        if current is None:
            return
        yield tick, current


# -- without a recording ----------------------------------------------------------------------


def read_map_image(path: Path, track_unknown: bool) -> NDArray[np.uint8]:
    """Costs of a map image read as map_server reads it (uint8 (rows, cols), row 0 lowest y):
    occupied cells lethal, free ones free, the rest unknown (free unless ``track_unknown``)."""
    from PIL import Image, UnidentifiedImageError

    try:
        with Image.open(path) as img:
            grey = np.asarray(img.convert("L"), dtype=np.float64)
    except (OSError, UnidentifiedImageError) as err:
        msg = f"cannot read map image {path}: {err}"
        raise UsageError(msg) from err
    occupancy = (255.0 - grey[::-1]) / 255.0
    unknown = int(Cost.UNKNOWN) if track_unknown else int(Cost.FREE)
    out = np.full(occupancy.shape, unknown, dtype=np.uint8)
    out[occupancy > OCCUPIED_THRESH] = Cost.LETHAL
    out[occupancy < FREE_THRESH] = Cost.FREE
    return out


def _straight_plan(start: F64, end: F64, spacing: float) -> F64:
    length = float(np.hypot(*(end - start)))
    n = max(2, math.ceil(length / spacing) + 1)
    s = np.linspace(0.0, 1.0, n)
    yaw = math.atan2(end[1] - start[1], end[0] - start[0]) if length > 0 else 0.0
    return np.stack(
        [start[0] + s * (end[0] - start[0]), start[1] + s * (end[1] - start[1]), np.full(n, yaw)],
        axis=1,
    )


def synthetic_tick(
    side: Side,
    velocity: F64,
    pose: F64 | None = None,
    map_image: Path | None = None,
    resolution: float | None = None,
    origin: tuple[float, float] = (0.0, 0.0),
    plan_to: tuple[float, float] | None = None,
) -> WindowTick:
    """Plan once from a fresh planner at ``velocity`` (robot frame) and ``pose``.

    The costmap is empty (the profile's local costmap size, centred on the robot) or, with
    ``map_image``, the image at ``resolution`` from ``origin`` with its obstacles inflated as
    the profile's inflation layer does. The plan runs straight to ``plan_to``, else ahead of
    the robot to the costmap's edge. The pose defaults to the origin of an empty costmap and to
    the middle of a map image.
    """
    cls = load_planner(side.planner)
    profile = resolve_profile(cls.Params, list(side.profiles), list(side.sets))
    cp = profile.costmap
    if map_image is None:
        here = np.zeros(3) if pose is None else pose
        nx, ny = max(1, int(cp.width / cp.resolution)), max(1, int(cp.height / cp.resolution))
        ox = float(here[0]) - 0.5 * nx * cp.resolution
        oy = float(here[1]) - 0.5 * ny * cp.resolution
        costmap = Costmap(np.zeros((ny, nx), dtype=np.uint8), cp.resolution, ox, oy)
    else:
        if resolution is None or not (math.isfinite(resolution) and resolution > 0.0):
            msg = f"--costmap {map_image} needs --resolution R (metres per pixel, > 0)"
            raise UsageError(msg)
        occupied = read_map_image(map_image, cp.track_unknown_space)
        data = inflate(
            occupied,
            resolution,
            profile.footprint.inscribed_radius,
            cp.inflation_radius,
            cp.cost_scaling_factor,
        )
        costmap = Costmap(data, resolution, float(origin[0]), float(origin[1]))
        middle = costmap.cell_to_world(costmap.size_x // 2, costmap.size_y // 2)
        here = np.array([*middle, 0.0]) if pose is None else pose
    if plan_to is not None:
        end = np.array(plan_to, dtype=np.float64)
    else:
        reach = 0.5 * max(costmap.size_x, costmap.size_y) * costmap.resolution
        end = here[:2] + reach * np.array([math.cos(here[2]), math.sin(here[2])])
    plan = _straight_plan(here[:2], end, costmap.resolution)
    inp = PlannerInput(costmap, np.asarray(here, dtype=np.float64), velocity, plan)
    planner = build_planner(cls, profile.config(), keep_rollouts=True)
    source = map_image.name if map_image is not None else "empty costmap"
    decision = planner.plan(inp)
    return WindowTick(
        side, profile, inp, decision, source, description=describe(planner, inp, decision)
    )
