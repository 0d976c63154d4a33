"""Map scenarios as a sweep's inputs: ``dwatune sweep --scenarios barn:DIR[:WORLDS] ...``.

``DIR`` is a folder in BARN's layout (map_server maps and ``scenarios.yaml``), ``WORLDS`` picks
worlds by position as ``bench barn --worlds`` does (``0:300:6``; default all). Each run is one
configuration on one world (and run index), simulated in closed loop under the benchmark's
rules (:func:`dwatune.simulate.barn.run_world`: within 1 m of the goal, no collision, 100 s).

A run's row has, besides the configuration's columns: ``recording`` (the world's name, ``#k``
added for run k when worlds are run more than once), ``world``, ``run``, ``outcome``
(succeeded, collided, timed_out, stuck, or error for a world the configuration cannot start
in: a start or goal in an obstacle, no path), its 0/1 columns (``succeeded``, ``collided``,
``timed_out``, ``stuck``, ``could_not_start``), ``barn_score`` (0 unless succeeded), the
outcome's figures (:class:`dwatune.simulate.metrics.Outcome`) and ``plan_ms_mean``. Every
simulated run is an ``ok`` row, whatever its outcome: a collision or a world it cannot start in
is the benchmark's result for that configuration (a failure, score 0), not a broken run. Only a
run that raises something else (a defect) or loses its worker is an ``error`` row.

Ranking (:data:`OBJECTIVE`): by the mean BARN score over the worlds, the benchmark's own
figure, which already counts a failure as 0 and rewards a faster success; then the success
rate, then the collision rate (ties of the score are rare, they matter for configurations that
all fail).
"""

from __future__ import annotations

import os
import socket
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from dwatune.errors import UsageError
from dwatune.simulate import barn

if TYPE_CHECKING:
    from dwatune.sweep.runner import Task

OBJECTIVE = "-barn_score, -succeeded, collided"
OUTCOMES = ("succeeded", "collided", "timed_out", "stuck")
#: The metric columns of a scenario run's row (what an ``--objective`` may use).
METRICS = (
    *OUTCOMES,
    "could_not_start",
    "barn_score",
    "time_s",
    "path_length_m",
    "min_clearance_m",
    "mean_abs_accel",
    "mean_abs_jerk",
    "mean_abs_accel_yaw",
    "mean_abs_jerk_yaw",
    "recoveries",
    "ticks",
    "reference_length_m",
    "plan_ms_mean",
)
#: What the report's sensitivity table and Pareto fronts show for a scenario sweep.
SENSITIVITY = ("barn_score", "succeeded", "collided", "time_s", "min_clearance_m")
PARETO = (("collided", "plan_ms_mean"),)
_SYNTAX = "expected barn:DIR[:WORLDS], e.g. barn:../shared/benchmarks/barn:0:300:6"


@dataclass(frozen=True, slots=True)
class Target:
    """One world (and run) of a scenario sweep: its files (hashed into the manifest), its name
    in the results, and what its runs simulate."""

    paths: tuple[str, ...]
    name: str
    world: barn.BarnWorld


def parse_source(text: str) -> tuple[Path, str]:
    """``barn:DIR[:WORLDS]`` as the folder and the worlds' selection (``0:`` for all).
    Raises UsageError for another form."""
    kind, sep, rest = text.partition(":")
    folder, _, worlds = rest.partition(":")
    if kind != "barn" or not sep or not folder:
        msg = f"--scenarios {text!r}: {_SYNTAX}"
        raise UsageError(msg)
    return Path(folder), worlds or "0:"


def _map_files(path: Path) -> tuple[str, ...]:
    """A map's ``map.yaml`` and its image; raises MapError (one line) when it does not load."""
    from dwatune.simulate.world import load_map

    load_map(path)
    image = yaml.safe_load(path.read_text(encoding="utf-8"))["image"]
    return (str(path), str(path.parent / str(image)))


def targets(sources: Sequence[str], runs: int = 1) -> list[Target]:
    """Every world (x run) the ``sources`` pick, in order. Raises UsageError (one line) for a
    malformed source, a folder without a BARN ``scenarios.yaml``, a selection that picks none,
    and MapError for a map that does not load: all before any run."""
    if runs < 1:
        msg = f"--runs {runs}: expected at least 1"
        raise UsageError(msg)
    out: list[Target] = []
    files: dict[Path, tuple[str, ...]] = {}
    for i, source in enumerate(sources):
        folder, spec = parse_source(source)
        chosen = barn.select(barn.load_scenarios(folder), spec)
        for world in barn.worlds_of(folder, chosen, runs):
            path = world.map_path
            if path not in files:
                files[path] = _map_files(path)
            name = world.name if runs == 1 else f"{world.name}#{world.run}"
            out.append(Target(files[path], f"{i}:{name}" if len(sources) > 1 else name, world))
    return out


def _worker() -> str:
    return f"{socket.gethostname()}:{os.getpid()}"


def run_scenario(task: Task) -> dict[str, Any]:
    """Simulate ``task`` (a run with a ``scenario``) and return its row (module docstring);
    a run that raises gives an ``error`` row, never an exception."""
    assert task.scenario is not None
    t0, c0 = time.perf_counter(), time.process_time()
    row: dict[str, Any] = {
        "config": task.config,
        "planner": task.planner,
        "recording": task.recording_name,
        **task.values,
    }
    try:
        result = barn.run_world(task.scenario, task.planner, task.profiles, task.sets, task.profile)
    except Exception as err:  # a crashing configuration is a row, not the end
        row.update(status="error", error=f"{type(err).__name__}: {' '.join(str(err).split())}")
    else:
        outcome = result.pop("status")
        row.update(result)
        row.update({name: int(outcome == name) for name in OUTCOMES})
        row.update(outcome=outcome, could_not_start=int(outcome == "error"))
        row.update(status="ok", error="")
    row.update(compute_s=time.perf_counter() - t0, prepare_s=0.0)
    row.update(cpu_s=time.process_time() - c0, worker=_worker())
    return row


def warm(task: Task) -> float:
    """Ready this process for ``task``'s runs: the simulator imported, the planner class
    loaded; the seconds that took (an error is left for the runs to report)."""
    from dwatune.errors import DwatuneError
    from dwatune.sweep.runner import planner_class

    t0 = time.perf_counter()
    try:
        import dwatune.simulate.run  # noqa: F401  (the simulator's imports, once per worker)

        planner_class(task.planner)
    except DwatuneError:
        pass
    return time.perf_counter() - t0
