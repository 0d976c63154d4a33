"""``replay``: a recording through a planner, open loop, tick by tick (product.md section 5).

From Python::

    from dwatune.replay import run_replay
    result = run_replay(["run.bag"], "dwa", profiles=["profiles/ridgeback_dwa.yaml"])
    result.ticks      # pandas DataFrame, one row per tick
    result.summary    # the summary dict also written as summary.json
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pandas as pd

from dwatune.errors import DwatuneError
from dwatune.profiles import on_defaults
from dwatune.replay.mosaic import ObstacleMosaic
from dwatune.replay.results import build_manifest, read_run, write_run
from dwatune.replay.run import Replay, ReplayOptions, TickResult, TickSink, prepare_replay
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
    rows: list[dict[str, Any]] = []
    stopped: str | None = None
    mosaic = ObstacleMosaic()
    try:
        for tick in replay.ticks():
            rows.append(tick.row)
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
    tolerance = replay.options.read.tf_tolerance_s
    summary = summarize(table, stale_odometry_s=tolerance)
    if summary.get("stale_odometry_ticks"):
        log.warning(
            "%s: %d ticks saw odometry older than %g s (up to %.3f s): each used the last pose",
            replay.recording.name,
            summary["stale_odometry_ticks"],
            tolerance,
            summary["max_odometry_age_s"],
        )
    summary["planner"] = replay.planner_name
    summary["recording"] = replay.recording.name
    summary["stopped"] = stopped
    summary["profile_note"] = on_defaults(replay.profile)
    options = {
        "from_s": replay.options.start_s,
        "to_s": replay.options.end_s,
        "plan": replay.options.plan,
        "costmap": replay.options.costmap,
        "future_horizon_m": replay.options.future_horizon_m,
        "cmd_hold_s": replay.options.cmd_hold_s,
        "velocity_from": replay.options.velocity_from,
        "controller_frequency": replay.profile.controller_frequency,
    }
    manifest = build_manifest(
        replay.recording.paths, replay.planner_name, replay.profile, options, argv
    )
    return ReplayResult(table, summary, manifest, stopped, mosaic)


def run_replay(
    paths: Sequence[Path | str],
    planner: str,
    profiles: Sequence[Path | str] = (),
    sets: Sequence[str] = (),
    options: ReplayOptions | None = None,
) -> ReplayResult:
    """Replay ``paths`` through ``planner`` and return the results (nothing is written).

    Raises the DwatuneError that stopped it when no tick could be planned at all.
    """
    replay = prepare_replay(
        [Path(p) for p in paths], planner, [Path(p) for p in profiles], sets, options
    )
    return collect(replay)


__all__ = [
    "Replay",
    "ReplayOptions",
    "ReplayResult",
    "TickResult",
    "TickSink",
    "collect",
    "prepare_replay",
    "read_run",
    "run_replay",
]
