"""A replay's ticks gathered into its result: the table, the summary and the manifest."""

from __future__ import annotations

import logging
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from dwatune.engine import TickResult, TickSink
from dwatune.errors import DwatuneError
from dwatune.profiles import Profile, on_defaults
from dwatune.recording import Recording
from dwatune.replay.mosaic import ObstacleMosaic
from dwatune.replay.results import build_manifest, write_run
from dwatune.replay.run import Replay, ReplayOptions
from dwatune.replay.summary import summarize

log = logging.getLogger(__name__)


@dataclass(frozen=True, slots=True)
class ReplayResult:
    """A finished (or stopped) replay: per-tick table, summary and manifest.

    ``stopped`` is None for a complete replay, else why it ended early ("interrupted" or the
    error message); the table then holds every tick finished before that.
    """

    ticks: pd.DataFrame
    summary: dict[str, Any]
    manifest: dict[str, Any]
    stopped: str | None = None
    obstacles: ObstacleMosaic | None = None

    def write(self, out: Path, csv: bool = False) -> list[Path]:
        """Write the run folder (``ticks.parquet``, ``summary.json``, ``manifest.json`` and
        ``obstacles.npz``, the obstacles the costmaps held, for ``plot-replay``)."""
        written = write_run(out, self.ticks, self.summary, self.manifest, csv)
        if self.obstacles is not None:
            self.obstacles.write(out)
        return written


def collect(
    replay: Replay,
    sinks: Sequence[TickSink] = (),
    progress: Callable[[TickResult], None] | None = None,
    argv: Sequence[str] | None = None,
) -> ReplayResult:
    """Plan every tick of ``replay``; stop early (keeping what is done) on Ctrl-C or a data error.

    A :class:`DwatuneError` or KeyboardInterrupt part-way ends the loop; the result says why in
    ``stopped`` and the caller decides what to report. Other exceptions are bugs and propagate.
    """
    return gather(
        replay.ticks(),
        replay.recording,
        replay.planner_name,
        replay.profile,
        replay.options,
        sinks,
        progress,
        argv,
    )


def gather(
    ticks: Iterator[TickResult],
    recording: Recording,
    planner_name: str,
    profile: Profile[Any],
    options: ReplayOptions,
    sinks: Sequence[TickSink] = (),
    progress: Callable[[TickResult], None] | None = None,
    argv: Sequence[str] | None = None,
    obstacles: ObstacleMosaic | None = None,
) -> ReplayResult:
    """The result of the replay of ``recording`` whose ticks ``ticks`` yields, as
    :func:`collect` describes it. ``obstacles``, when given, is the mosaic of the costmaps the
    ticks will see, gathered before (it depends on the costmaps alone)."""
    rows: list[dict[str, Any]] = []
    stopped: str | None = None
    mosaic = ObstacleMosaic() if obstacles is None else obstacles
    try:
        for tick in ticks:
            rows.append(tick.row)
            if obstacles is None:
                mosaic.add(tick)
            for sink in sinks:
                sink.add(tick)
            if progress is not None:
                progress(tick)
    except KeyboardInterrupt:
        stopped = "interrupted"
    except DwatuneError as err:
        if not rows:
            raise
        stopped = str(err)
    table = pd.DataFrame(rows)
    tolerance = options.read.tf_tolerance_s
    summary = summarize(table, stale_odometry_s=tolerance)
    if summary.get("stale_odometry_ticks"):
        log.warning(
            "%s: %d ticks saw odometry older than %g s (up to %.3f s): each used the last pose",
            recording.name,
            summary["stale_odometry_ticks"],
            tolerance,
            summary["max_odometry_age_s"],
        )
    summary["planner"] = planner_name
    summary["recording"] = recording.name
    summary["stopped"] = stopped
    summary["profile_note"] = on_defaults(profile)
    settings = {
        "from_s": options.start_s,
        "to_s": options.end_s,
        "plan": options.plan,
        "costmap": options.costmap,
        "future_horizon_m": options.future_horizon_m,
        "cmd_hold_s": options.cmd_hold_s,
        "velocity_from": options.velocity_from,
        "controller_frequency": profile.controller_frequency,
    }
    manifest = build_manifest(recording.files, planner_name, profile, settings, argv)
    return ReplayResult(table, summary, manifest, stopped, mosaic)
