"""One run of a sweep: one configuration over one recording, as one flat result row.

This module is the sweep's only contact with the replay: :func:`run_one` is what every executor
calls in its workers; :func:`recording_name` checks each recording up front. What does not
depend on the configuration (the opened recording, its frames and costmaps:
:func:`~dwatune.replay.prepare_inputs`) is kept per worker process and reused by every
configuration planned on it (:func:`~dwatune.replay.run_config`); so are the loaded planner
classes, and a planner's kernels are loaded once per process (:func:`warm`).
"""

from __future__ import annotations

import os
import socket
import time
from collections import OrderedDict
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import pandas as pd

from dwatune.errors import DwatuneError
from dwatune.planners.base import Planner
from dwatune.profiles import Profile
from dwatune.replay import (
    PreparedInputs,
    ReplayOptions,
    open_for_replay,
    prepare_inputs,
    prepare_replay,
    run_config,
)
from dwatune.replay.summary import AXES
from dwatune.simulate.barn import BarnWorld
from dwatune.sweep import scenarios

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

#: Recordings whose prepared inputs a worker keeps (the latest used); an executor sends a
#: worker the runs of the recordings it holds, so more would only cost memory.
KEEP_PREPARED = 2

# Inputs prepared in this process, by recording and options: the opened recording, its frames
# and the costmaps of the first configuration's costmap parameters, reused by every run on it;
# or the error that preparing it raised (each of its runs is that error row).
_PREPARED: OrderedDict[tuple[tuple[str, ...], str], PreparedInputs | DwatuneError] = OrderedDict()
# Planner classes loaded in this process (entry points are scanned once), and those whose
# kernels a run has loaded already (later runs skip the engine's warm-up planner).
_CLASSES: dict[str, type[Planner]] = {}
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
    profile: Profile[Any] | None = None
    """The configuration's resolved profile (the sweep resolves it when checking); None: the
    worker resolves ``profiles`` and ``sets`` itself."""
    scenario: BarnWorld | None = None
    """A map scenario's world to simulate instead of replaying a recording
    (:mod:`dwatune.sweep.scenarios`; ``recording`` then holds the world's map files)."""

    @property
    def inputs_key(self) -> tuple[tuple[str, ...], str]:
        """What the run's prepared inputs are made from (runs with equal keys share them)."""
        return (self.recording, repr(self.options))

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


def planner_class(name: str) -> type[Planner]:
    """The planner class of ``name``, loaded once per process."""
    from dwatune.planners.base import load_planner

    cls = _CLASSES.get(name)
    if cls is None:
        cls = _CLASSES[name] = load_planner(name)
    return cls


def task_profile(task: Task) -> Profile[Any]:
    """The run's profile: the one the sweep resolved, else resolved from its files."""
    if task.profile is not None:
        return task.profile
    from dwatune.profiles import resolve_profile

    return resolve_profile(planner_class(task.planner).Params, task.profiles, task.sets)


def _prepared(task: Task, profile: Profile[Any]) -> tuple[PreparedInputs, float]:
    """The inputs of ``task``'s recording from this worker's cache, prepared with ``profile``
    (the first configuration this worker plans on it) when not there yet; and the seconds
    preparing them took in this call (0 when cached). Raises the error that preparing them
    raised, for every run on them."""
    key = task.inputs_key
    prepared = _PREPARED.get(key)
    seconds = 0.0
    if prepared is None:
        t0 = time.perf_counter()
        try:
            # The task's own options, windows and all: the recording is read once per worker
            # either way, and a window at a time reads only the span's beams.
            rec = open_for_replay([Path(p) for p in task.recording], task.options)
            prepared = prepare_inputs(rec, profile, task.options)
        except DwatuneError as err:
            prepared = err
        seconds = time.perf_counter() - t0
        _PREPARED[key] = prepared
        while len(_PREPARED) > KEEP_PREPARED:
            _, dropped = _PREPARED.popitem(last=False)
            if isinstance(dropped, PreparedInputs):
                dropped.close()
    _PREPARED.move_to_end(key)
    if isinstance(prepared, DwatuneError):
        raise prepared
    return prepared, seconds


def warm(task: Task) -> float:
    """Ready this process for ``task`` before it is sent: prepare its recording's inputs and
    load its planner's kernels (a throwaway plans the first tick); the seconds that took. An
    error is left for the runs to report."""
    from dwatune.engine import CostmapSequence, Engine

    if task.scenario is not None:
        return scenarios.warm(task)
    t0 = time.perf_counter()
    try:
        profile = task_profile(task)
        prepared, _ = _prepared(task, profile)
        if task.planner not in _WARM:
            frame, costmap, seconds = next(prepared.ticks())
            costmaps = CostmapSequence([(frame.time_ns, costmap, seconds)])
            cls = planner_class(task.planner)
            Engine.build(cls, profile, costmaps, prepared.recording.start_ns).step(frame)
            _WARM.add(task.planner)
    except DwatuneError:
        pass
    return time.perf_counter() - t0


def _plan_all(task: Task) -> tuple[pd.DataFrame, dict[str, Any], str | None, float, float]:
    """Every tick of ``task``'s configuration over its prepared recording: the table, its
    summary, why it stopped early (None when it did not), as a fresh replay gives them
    (:func:`flatten` leaves the summary's text fields out of the row); the seconds spent
    preparing the recording's inputs for it (0 when they were prepared before); and the CPU
    seconds this process spent planning (all its threads: an executor's own work in them too)."""
    cls = planner_class(task.planner)
    profile = task_profile(task)
    prepared, prepare_s = _prepared(task, profile)
    c0 = time.process_time()
    result = run_config(prepared, cls, profile, warm_up=task.planner not in _WARM)
    cpu_s = time.process_time() - c0
    _WARM.add(task.planner)
    return result.ticks, result.summary, result.stopped, prepare_s, cpu_s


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
    # Samples skipped (never rolled out) are neither collision-free nor illegal.
    if "rejected_skipped" in ticks:
        free += int(ticks["rejected_skipped"].sum())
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
    keeps the metrics of its ticks) or ``interrupted`` (Ctrl-C: not a result, run it again).
    ``prepare_s`` is the time this run spent preparing its recording's inputs (shared with the
    later runs on it; 0 when they were ready), ``compute_s`` the rest of the run, ``cpu_s``
    the worker process's CPU seconds planning (more than ``compute_s``: other threads of the
    worker took CPU too; less: the run waited for a core)."""
    t0 = time.perf_counter()
    prepare_s = cpu_s = 0.0
    row: dict[str, Any] = {
        "config": task.config,
        "planner": task.planner,
        "recording": task.recording_name,
        **task.values,
    }
    if task.scenario is not None:  # a map scenario's run: simulated, not replayed
        return scenarios.run_scenario(task)
    try:
        ticks, summary, stopped, prepare_s, cpu_s = _plan_all(task)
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
    row["compute_s"] = time.perf_counter() - t0 - prepare_s
    row["prepare_s"] = prepare_s
    row["cpu_s"] = cpu_s
    row["worker"] = f"{socket.gethostname()}:{os.getpid()}"
    return row
