"""The BARN benchmark on a folder in its layout: map_server maps, ``scenarios.yaml`` (each
world's ``name``, ``map``, ``start`` ``[x, y, yaw]``, ``goal`` ``[x, y]``, ``path_length``).

The benchmark's rules: a run succeeds once the robot is within 1 m of the goal, fails on a
collision, times out after 100 s. Each world's run is the plain function :func:`run_world`
of a picklable :class:`WorldJob`, so any executor (local processes here) can run it.
"""

from __future__ import annotations

import math
import multiprocessing
import statistics
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from dwatune.errors import DwatuneError, UsageError

GOAL_RADIUS_M = 1.0
TIME_LIMIT_S = 100.0
CSV_COLUMNS = (
    "world", "run", "status", "time_s", "path_length_m", "min_clearance_m", "recoveries",
    "barn_score", "reason",
)  # fmt: skip


@dataclass(frozen=True, slots=True)
class WorldJob:
    """One run of one world (picklable)."""

    folder: str
    name: str
    map_file: str
    start: tuple[float, float, float]
    goal: tuple[float, float]
    path_length: float
    planner: str
    profiles: tuple[str, ...]
    sets: tuple[str, ...]
    run: int = 0


def load_scenarios(folder: Path) -> list[dict[str, Any]]:
    """The worlds of ``folder``'s ``scenarios.yaml``; raises UsageError naming what is wrong."""
    path = folder / "scenarios.yaml"
    try:
        worlds = yaml.safe_load(path.read_text())["worlds"]
    except (OSError, yaml.YAMLError, KeyError, TypeError) as err:
        msg = f"{path}: not a BARN scenarios file with a 'worlds' list ({err})"
        raise UsageError(msg) from err
    for i, w in enumerate(worlds):
        if not isinstance(w, dict) or not {"name", "map", "start", "goal"} <= set(w):
            msg = f"{path}: world {i} needs name, map, start and goal"
            raise UsageError(msg)
    return list(worlds)


def select(worlds: Sequence[dict[str, Any]], spec: str) -> list[dict[str, Any]]:
    """The worlds ``spec`` picks by position: ``START:STOP[:STEP]`` (a Python slice) or ``I``."""
    try:
        parts = [int(p) if p else None for p in spec.split(":")]
    except ValueError:
        parts = []
    if not 1 <= len(parts) <= 3 or (len(parts) == 1 and parts[0] is None):
        msg = f"--worlds {spec!r}: expected START:STOP[:STEP] or an index"
        raise UsageError(msg)
    if len(parts) == 1:
        i = parts[0]
        assert i is not None
        if not -len(worlds) <= i < len(worlds):
            msg = f"--worlds {spec}: there are {len(worlds)} worlds"
            raise UsageError(msg)
        return [worlds[i]]
    chosen = list(worlds[slice(*parts)])
    if not chosen:
        msg = f"--worlds {spec} picks none of the {len(worlds)} worlds"
        raise UsageError(msg)
    return chosen


def jobs_for(
    folder: Path, worlds: Sequence[dict[str, Any]], planner: str, profiles: Sequence[Path],
    sets: Sequence[str], runs: int,
) -> list[WorldJob]:  # fmt: skip
    """One job per world and run."""
    return [
        WorldJob(
            str(folder),
            str(w["name"]),
            str(w["map"]),
            (float(w["start"][0]), float(w["start"][1]), float(w["start"][2])),
            (float(w["goal"][0]), float(w["goal"][1])),
            float(w.get("path_length", math.nan)),
            planner,
            tuple(str(p) for p in profiles),
            tuple(sets),
            run,
        )
        for w in worlds
        for run in range(runs)
    ]


def run_world(job: WorldJob) -> dict[str, Any]:
    """One world's run under the benchmark's rules: a CSV row (:data:`CSV_COLUMNS`); a world
    that cannot run (bad map, no path) gives status ``error`` with the reason."""
    from dwatune.simulate.run import run_simulation
    from dwatune.simulate.world import load_map

    row: dict[str, Any] = {"world": job.name, "run": job.run}
    try:
        world = load_map(Path(job.folder) / job.map_file)
        reference = job.path_length if math.isfinite(job.path_length) else None
        result = run_simulation(
            world, job.start, job.goal, job.planner, job.profiles, job.sets, TIME_LIMIT_S,
            reference_length_m=reference, goal_radius_m=GOAL_RADIUS_M,
        )  # fmt: skip
    except DwatuneError as err:
        nan = math.nan
        row.update(status="error", time_s=nan, path_length_m=nan, min_clearance_m=nan)
        row.update(recoveries=0, barn_score=0.0, reason=str(err))
        return row
    o = result.outcome
    row.update(
        status=o.status, time_s=o.time_s, path_length_m=o.path_length_m,
        min_clearance_m=o.min_clearance_m, recoveries=o.recoveries, barn_score=o.barn_score,
        reason=o.reason,
    )  # fmt: skip
    return row


def run_jobs(
    jobs: Sequence[WorldJob], processes: int, on_row: Callable[[dict[str, Any]], None]
) -> None:
    """Run ``jobs`` on ``processes`` spawned local processes (in this one for 1), calling
    ``on_row`` with each row as it finishes."""
    if processes <= 1:
        for job in jobs:
            on_row(run_world(job))
        return
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(processes, mp_context=context) as pool:
        for future in as_completed([pool.submit(run_world, job) for job in jobs]):
            on_row(future.result())


def summary(rows: Sequence[dict[str, Any]]) -> dict[str, float]:
    """The benchmark's table: success, collision and timeout rates (a run the supervisor gave
    up as stuck would have timed out in the benchmark), the error rate (worlds that could not
    run), the mean time of the successful runs and the mean score (0 for a failed run)."""
    n = len(rows)
    status = [r["status"] for r in rows]
    times = [float(r["time_s"]) for r in rows if r["status"] == "succeeded"]
    return {
        "runs": float(n),
        "success_rate": status.count("succeeded") / n,
        "collision_rate": status.count("collided") / n,
        "timeout_rate": (status.count("timed_out") + status.count("stuck")) / n,
        "error_rate": status.count("error") / n,
        "mean_time_s": statistics.mean(times) if times else math.nan,
        "mean_score": statistics.mean(float(r["barn_score"]) for r in rows),
    }
