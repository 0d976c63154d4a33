"""One run of a sweep: one configuration over one recording, as one flat result row.

This module is the sweep's only contact with the replay: :func:`run_one` is what every executor
calls in its workers; :func:`recording_name` checks each recording up front. What does not
depend on the configuration (the opened recording) is kept per worker process and reused by
every configuration planned on it.
"""

from __future__ import annotations

import dataclasses
import os
import socket
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from dwatune.errors import DwatuneError
from dwatune.replay import Replay, ReplayOptions, prepare_replay
from dwatune.replay.summary import AXES, summarize

#: The metric columns of an ``ok`` row: the replay summary flattened, the sample tallies and the
#: mean agreement RMSE (what an ``--objective`` may use).
METRICS = (
    "ticks",
    "no_valid_trajectory",
    "no_valid_share",
    "goal_reached",
    "predicted_collisions",
    "actual_collisions",
    "min_clearance_m",
    "span_s_start",
    "span_s_end",
    "stale_odometry_ticks",
    "max_odometry_age_s",
    *(f"command_{a}_{s}" for a in AXES for s in ("mean", "std", "min", "max", "mean_abs")),
    *(f"agreement_{a}_{s}" for a in AXES for s in ("ticks", "rmse", "pearson")),
    "plan_ms_mean",
    "plan_ms_p99",
    "costmap_ms_mean",
    "costmap_ms_p99",
    "samples_tried",
    "rejected_limits",
    "rejected_illegal",
    "agreement_rmse",
)

#: The row's entry holding the per-tick table (``keep_ticks``); the store writes it apart.
TICKS = "_ticks"

# Replays prepared in this process, by recording and options: their opened Recording is reused.
_PREPARED: dict[tuple[tuple[str, ...], str], Replay] = {}
# Planners whose numba kernels this process has already compiled (or loaded from the cache).
_WARM: set[str] = set()


@dataclass(frozen=True, slots=True)
class Task:
    """What a worker needs for one run (picklable; paths as strings for remote workers)."""

    config: int
    planner: str
    profiles: tuple[str, ...]
    sets: tuple[str, ...]
    recording: tuple[str, ...]
    recording_name: str
    options: ReplayOptions
    values: dict[str, Any] = field(default_factory=dict)
    recording_index: int = 0
    keep_ticks: bool = False

    @property
    def run_id(self) -> str:
        """The run's name in the store: configuration and recording."""
        return f"c{self.config:05d}-r{self.recording_index:03d}"


def flatten(summary: dict[str, Any], prefix: str = "") -> dict[str, Any]:
    """The replay summary as flat columns: ``agreement.vx.rmse`` becomes ``agreement_vx_rmse``,
    ``span_s`` ``span_s_start`` and ``span_s_end``; text fields (and ``stopped``, which the row's
    status and error say) are left out."""
    out: dict[str, Any] = {}
    for key, value in summary.items():
        if key == "stopped":
            continue
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            out.update(flatten(value, f"{name}_"))
        elif isinstance(value, list) and len(value) == 2:
            out[f"{name}_start"], out[f"{name}_end"] = value
        elif isinstance(value, bool | int | float) or value is None:
            out[name] = value
    return out


def _replay(task: Task) -> Replay:
    """The replay of ``task``: the recording from this worker's cache, profile and planner
    fresh (they are what the configuration changes)."""
    from dwatune.planners.base import build_planner, load_planner
    from dwatune.profiles import resolve_profile

    # The recording read whole, once per worker: reading a window at a time (what bounds a
    # long replay's memory) would open the source again in every run.
    options = dataclasses.replace(task.options, window_s=None)
    key = (task.recording, repr(options))
    paths = [Path(p) for p in task.recording]
    cached = _PREPARED.get(key)
    if cached is None:
        replay = prepare_replay(
            paths, task.planner, [Path(p) for p in task.profiles], task.sets, options
        )
        _PREPARED[key] = replay
    else:
        cls = load_planner(task.planner)
        profile = resolve_profile(cls.Params, task.profiles, task.sets)
        config = profile.config()
        warm = build_planner(cls, config) if task.planner not in _WARM else None
        replay = Replay(
            cached.recording, profile, build_planner(cls, config), task.planner, options, warm
        )
    _WARM.add(task.planner)
    return replay


def _plan_all(replay: Replay) -> tuple[pd.DataFrame, dict[str, Any], str | None]:
    """Every tick of ``replay``: the table, its summary and why it stopped early (None when
    it did not), as :func:`dwatune.replay.collect` gives them, without the obstacle mosaic
    and manifest a sweep's run does not keep."""
    rows: list[dict[str, Any]] = []
    stopped: str | None = None
    try:
        for tick in replay.ticks():
            rows.append(tick.row)
    except KeyboardInterrupt:
        stopped = "interrupted"
    except DwatuneError as err:
        if not rows:
            raise
        stopped = str(err)
    table = pd.DataFrame(rows)
    return table, summarize(table, stale_odometry_s=replay.options.read.tf_tolerance_s), stopped


def recording_name(
    paths: tuple[str, ...],
    planner: str,
    profiles: tuple[str, ...],
    sets: tuple[str, ...],
    options: ReplayOptions,
) -> str:
    """Open the recording as a run would (it must have what the replay needs) and return its
    name; the sweep checks every recording this way before the first run.

    Raises the replay's RecordingError (one line) for a recording that does not open.
    """
    replay = prepare_replay(
        [Path(p) for p in paths], planner, [Path(p) for p in profiles], sets, options
    )
    return replay.recording.name


def _tallies(ticks: Any) -> dict[str, Any]:
    """Samples tried over the run and how many the limits, and illegal rollouts, removed."""
    if not len(ticks) or "samples_tried" not in ticks:
        return {"samples_tried": 0, "rejected_limits": 0, "rejected_illegal": 0}
    tried = int(ticks["samples_tried"].sum())
    within = int(ticks["samples_within_limits"].sum())
    free = int(ticks["samples_collision_free"].sum())
    return {
        "samples_tried": tried,
        "rejected_limits": tried - within,
        "rejected_illegal": within - free,
    }


def agreement_rmse(row: dict[str, Any]) -> float | None:
    """The mean RMSE over the axes that have one (what "best agreement" ranks by)."""
    values = [row.get(f"agreement_{axis}_rmse") for axis in AXES]
    finite = [float(v) for v in values if v is not None]
    return sum(finite) / len(finite) if finite else None


def run_one(task: Task) -> dict[str, Any]:
    """Run ``task`` and return its row; a run that raises gives an error row, never an
    exception. ``status`` is ``ok``, ``error`` (``error`` says why; a replay stopped part-way
    keeps the metrics of its ticks) or ``interrupted`` (Ctrl-C: not a result, run it again)."""
    t0 = time.perf_counter()
    row: dict[str, Any] = {
        "config": task.config,
        "planner": task.planner,
        "recording": task.recording_name,
        **task.values,
    }
    try:
        ticks, summary, stopped = _plan_all(_replay(task))
    except Exception as err:  # a crashing configuration is a row, not the end
        row.update(status="error", error=f"{type(err).__name__}: {' '.join(str(err).split())}")
    else:
        metrics = flatten(summary)
        metrics.update(_tallies(ticks))
        metrics["agreement_rmse"] = agreement_rmse(metrics)
        row.update(metrics)
        status = "ok" if stopped is None else "interrupted" if stopped == "interrupted" else "error"
        row.update(status=status, error=stopped or "")
        if task.keep_ticks:
            row[TICKS] = ticks
    row["compute_s"] = time.perf_counter() - t0
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    return row
