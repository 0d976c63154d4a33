"""The BARN benchmark on a folder in its layout: map_server maps, ``scenarios.yaml`` (each
world's ``name``, ``map``, ``start`` ``[x, y, yaw]``, ``goal`` ``[x, y]``, ``path_length``).

The benchmark's rules: a run succeeds once the robot is within 1 m of the goal, fails on a
collision, times out after 100 s. Each world's run is the plain function :func:`run_world`
of a picklable :class:`BarnWorld`; the sweep's executors run them
(:mod:`dwatune.sweep.scenarios`), and ``dwatune bench barn`` is a sweep of one configuration.
"""

from __future__ import annotations

import math
import statistics
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml

from dwatune.errors import UsageError

if TYPE_CHECKING:
    from dwatune.profiles import Profile

GOAL_RADIUS_M = 1.0
TIME_LIMIT_S = 100.0
CSV_COLUMNS = (
    "world", "run", "status", "time_s", "path_length_m", "min_clearance_m", "recoveries",
    "barn_score", "reason",
)  # fmt: skip


@dataclass(frozen=True, slots=True)
class BarnWorld:
    """One run of one world of a BARN folder (picklable): what the simulation needs of it.
    ``run`` is the run's index on that world; run k draws its realism noise from the profile's
    seed plus k, so that repeated runs differ when a realism knob is on."""

    folder: str
    name: str
    map_file: str
    start: tuple[float, float, float]
    goal: tuple[float, float]
    path_length: float
    run: int = 0

    @property
    def map_path(self) -> Path:
        """The world's map_server ``map.yaml``."""
        return Path(self.folder) / self.map_file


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


def worlds_of(folder: Path, worlds: Sequence[dict[str, Any]], runs: int) -> list[BarnWorld]:
    """One entry per world and run, in the folder's order (a world's runs together)."""
    return [
        BarnWorld(
            str(folder),
            str(w["name"]),
            str(w["map"]),
            (float(w["start"][0]), float(w["start"][1]), float(w["start"][2])),
            (float(w["goal"][0]), float(w["goal"][1])),
            float(w.get("path_length", math.nan)),
            run,
        )
        for w in worlds
        for run in range(runs)
    ]


def run_world(
    world: BarnWorld, planner: str, profiles: Sequence[str], sets: Sequence[str],
    profile: Profile[Any] | None = None,
) -> dict[str, Any]:  # fmt: skip
    """One world's run under the benchmark's rules with ``planner`` and its profile (``profile``
    resolved already, else from ``profiles`` and ``sets``): a row of :data:`CSV_COLUMNS` plus
    the outcome's other figures and the mean planning time per tick (``plan_ms_mean``). A run
    that cannot start (a start or goal in an obstacle, no path, a map that does not load) has
    status ``error`` and the reason; the benchmark counts it as a failure (score 0). Any other
    error (a planner failing part-way, a bad ``dwatune:`` block) is raised."""
    from dwatune.simulate.navfn import NoPathError
    from dwatune.simulate.run import PlacementError, run_simulation
    from dwatune.simulate.world import MapError, load_map

    row: dict[str, Any] = {"world": world.name, "run": world.run}
    try:
        grid = load_map(world.map_path)
        reference = world.path_length if math.isfinite(world.path_length) else None
        result = run_simulation(
            grid, world.start, world.goal, planner, profiles, sets, TIME_LIMIT_S,
            reference_length_m=reference, goal_radius_m=GOAL_RADIUS_M, run=world.run,
            resolved=profile,
        )  # fmt: skip
    except (MapError, PlacementError, NoPathError) as err:
        nan = math.nan
        row.update(status="error", time_s=nan, path_length_m=nan, min_clearance_m=nan)
        row.update(recoveries=0, barn_score=0.0, reason=str(err))
        return row
    outcome = result.outcome.as_dict()
    row.update(outcome, status=outcome.pop("status"))
    ticks = max(1, result.outcome.ticks)
    row["plan_ms_mean"] = 1e3 * result.timings.get("planning", math.nan) / ticks
    return row


def csv_row(row: dict[str, Any], world: BarnWorld) -> dict[str, Any]:
    """A sweep's row of ``world`` (:mod:`dwatune.sweep.scenarios`) as a row of the benchmark's
    CSV: the outcome as its status; a run that broke (an ``error`` row of the sweep: a defect,
    or its worker lost) is an ``error`` with the sweep's reason."""
    nan = math.nan
    out: dict[str, Any] = {"world": world.name, "run": world.run}
    if row.get("status") != "ok":
        out.update(status="error", time_s=nan, path_length_m=nan, min_clearance_m=nan)
        out.update(recoveries=0, barn_score=0.0, reason=row.get("error", ""))
        return out
    for key in CSV_COLUMNS[3:]:
        value = row.get(key)
        out[key] = nan if value is None else value
    out["status"] = row["outcome"]
    return out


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
