"""Frame sources: the planner inputs of each tick, in time order.

The engine takes any iterable of :class:`~dwatune.types.Frame` (a simulator makes its own);
:class:`RecordingFrames` is the recording's: the ticks of its tick grid, read a window of
ticks at a time so that memory does not grow with the recording.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Iterator
from typing import Any, Literal

import numpy as np

from dwatune.recording import ReadOptions, Recording
from dwatune.recording.ticks import TickGrid, VelocitySource, grid_frames, tick_grid
from dwatune.recording.windows import ScanWindows
from dwatune.types import Frame

PlanChoice = Literal["recorded", "odom-future"]


class RecordingFrames:
    """The frames of ``rec`` at ``frequency`` from ``start_ns`` to ``end_ns`` (None: where the
    inputs exist), a ``window_s`` of ticks per read of the scans' beams and the plans' poses
    (None: the recording as read, all at once). Iterating again yields the same frames.
    ``future_horizon_m`` and ``future_beyond_m`` shape an odom-future plan, ``cmd_hold_s`` how
    long a recorded command counts, ``velocity_from`` where the velocity comes from (see
    :func:`~dwatune.recording.ticks.grid_frames` and :func:`~dwatune.recording.ticks.tick_grid`).

    Raises:
        RecordingError: A needed input is missing, or the span is empty.
    """

    def __init__(
        self,
        rec: Recording,
        frequency: float,
        *,
        plan: PlanChoice,
        scans: bool,
        start_ns: int | None,
        end_ns: int | None,
        window_s: float | None,
        read: ReadOptions,
        future_horizon_m: float,
        future_beyond_m: float | None = None,
        cmd_hold_s: float = 0.0,
        velocity_from: VelocitySource = "odometry",
    ) -> None:
        self.recording = rec
        self.grid: TickGrid = tick_grid(
            rec,
            frequency,
            plan=plan,
            require_scans=scans,
            start_ns=start_ns,
            end_ns=end_ns,
            velocity_from=velocity_from,
        )
        self._plan: PlanChoice = plan
        self._scans = scans
        self._window_s = window_s
        self._read = read
        self._future = (future_horizon_m, future_beyond_m)
        self._cmd_hold_s = cmd_hold_s

    def __iter__(self) -> Iterator[Frame]:
        for window in self.windows():
            yield from window

    def windows(self) -> Iterator[Iterator[Frame]]:
        """The frames, a window of ticks at a time, each from the recording with only the scans
        and plans those ticks see (their beams and poses read then). Consume each window before
        asking for the next."""
        rec, grid = self.recording, self.grid
        kwargs: dict[str, Any] = {
            "plan": self._plan,
            "require_scans": self._scans,
            "plan_time": "tick",
            "future_horizon_m": self._future[0],
            "future_beyond_m": self._future[1],
            "cmd_hold_s": self._cmd_hold_s,
        }
        if self._window_s is None:
            yield grid_frames(rec, grid, range(grid.count), **kwargs)
            return
        step = max(1, round(self._window_s * 1e9 / grid.period_ns))
        with ScanWindows(rec, self._read) as windows:
            for first in range(0, grid.count, step):
                ticks = range(first, min(grid.count, first + step))
                seen: dict[str, Any] = {}
                if self._scans:
                    seen["scans"] = windows.read(_scans_received(rec, grid, ticks))
                if self._plan == "recorded":
                    seen["plan"] = windows.plan(_plans_seen(rec, grid, ticks))
                yield grid_frames(dataclasses.replace(rec, **seen), grid, ticks, **kwargs)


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
