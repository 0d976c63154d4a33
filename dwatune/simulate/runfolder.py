"""A simulation's output folder (``dwatune simulate --out DIR``), which ``plot-run`` draws.

- ``trace.parquet``: one row per control tick: ``time_s``, the true pose (``x``, ``y``, ``yaw``,
  map frame), the odometry pose (``odom_x``, ``odom_y``, ``odom_yaw``), the true body velocity
  (``vx``, ``vy``, ``omega``), the command sent (``cmd_vx``, ``cmd_vy``, ``cmd_omega``) and
  ``status`` (the planner's decision, ``recovery`` while a recovery runs, ``collided`` on the
  tick the footprint met an obstacle);
- ``world.npz``: the occupancy grid (``data``, ``resolution``, ``origin``), the first global
  plan (``plan``, map frame), the robot's unpadded footprint (``footprint``), ``start`` and
  ``goal``;
- ``outcome.json``: the outcome (:class:`~dwatune.simulate.metrics.Outcome`), the planner, the
  profiles and ``--set`` overrides, the map's source and the wall seconds per part.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from dwatune.errors import UsageError
from dwatune.simulate.run import SimulationResult
from dwatune.simulate.world import OccupancyMap
from dwatune.types import F64

TRACE, WORLD, OUTCOME = "trace.parquet", "world.npz", "outcome.json"
POSE_COLUMNS = ("x", "y", "yaw")


@dataclass(frozen=True, slots=True)
class RunData:
    """A run folder read back: the trace, the world, the plan, the footprint and the outcome."""

    trace: pd.DataFrame
    world: OccupancyMap
    plan: F64
    footprint: F64
    start: F64
    goal: F64
    outcome: dict[str, Any]


def trace_frame(result: SimulationResult) -> pd.DataFrame:
    """The per-tick trace of ``result`` as the ``trace.parquet`` table."""
    tr = result.trace
    cols: dict[str, Any] = {"time_s": np.asarray(tr.time_s, dtype=np.float64)}
    for prefix, rows in (("", tr.pose), ("odom_", tr.odom)):
        arr = np.asarray(rows, dtype=np.float64).reshape(-1, 3)
        for i, name in enumerate(POSE_COLUMNS):
            cols[prefix + name] = arr[:, i]
    for prefix, rows in (("", tr.velocity), ("cmd_", tr.command)):
        arr = np.asarray(rows, dtype=np.float64).reshape(-1, 3)
        for i, name in enumerate(("vx", "vy", "omega")):
            cols[prefix + name] = arr[:, i]
    cols["status"] = list(tr.status)
    return pd.DataFrame(cols)


def write_run(
    folder: Path,
    result: SimulationResult,
    world: OccupancyMap,
    footprint: F64,
    start: F64,
    goal: F64,
    meta: dict[str, Any],
) -> None:
    """Write ``result`` into ``folder`` (created; files replaced) as the module docstring says."""
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        msg = f"{folder}: cannot create the output folder ({err.strerror})"
        raise UsageError(msg) from err
    trace_frame(result).to_parquet(folder / TRACE, index=False)
    np.savez_compressed(
        folder / WORLD,
        data=world.data,
        resolution=np.float64(world.resolution),
        origin=world.origin,
        plan=np.asarray(result.plan, dtype=np.float64),
        footprint=np.asarray(footprint, dtype=np.float64),
        start=np.asarray(start, dtype=np.float64),
        goal=np.asarray(goal, dtype=np.float64),
    )
    doc = {
        "outcome": result.outcome.as_dict(),
        **meta,
        "map": world.source,
        "timings_s": result.timings,
    }
    text = json.dumps(doc, indent=2, allow_nan=True, default=str)
    (folder / OUTCOME).write_text(text + "\n", encoding="utf-8")


def read_run(folder: Path) -> RunData:
    """Read a run folder; raises UsageError naming the folder and the missing file."""
    if not folder.is_dir():
        msg = f"{folder}: no such simulation folder"
        raise UsageError(msg)
    for name in (TRACE, WORLD, OUTCOME):
        if not (folder / name).is_file():
            msg = (
                f"{folder}: not a simulation folder (no {name}; `dwatune simulate --out` writes it)"
            )
            raise UsageError(msg)
    try:
        trace = pd.read_parquet(folder / TRACE)
        with np.load(folder / WORLD) as z:
            arrays = {k: z[k] for k in z.files}
        outcome = json.loads((folder / OUTCOME).read_text(encoding="utf-8"))
    except (OSError, ValueError, KeyError) as err:
        msg = f"{folder}: cannot read the simulation folder ({str(err).splitlines()[0]})"
        raise UsageError(msg) from err
    missing = [c for c in ("time_s", *POSE_COLUMNS, "status") if c not in trace.columns]
    need = ("data", "resolution", "origin", "plan", "footprint", "start", "goal")
    missing += [k for k in need if k not in arrays]
    if missing:
        msg = f"{folder}: the simulation folder lacks {', '.join(missing)}"
        raise UsageError(msg)
    world = OccupancyMap(
        np.ascontiguousarray(arrays["data"], dtype=np.int8),
        float(arrays["resolution"]),
        np.asarray(arrays["origin"], dtype=np.float64),
        str(outcome.get("map", "")),
    )
    return RunData(
        trace, world, arrays["plan"], arrays["footprint"], arrays["start"], arrays["goal"],
        outcome,
    )  # fmt: skip


def save_simulation(
    folder: Path,
    result: SimulationResult,
    world: OccupancyMap,
    planner: str,
    profiles: Sequence[Path | str],
    sets: Sequence[str],
    start: Sequence[float],
    goal: Sequence[float],
) -> None:
    """:func:`write_run` for one ``run_simulation`` call: the footprint from the profiles, the
    goal pose as the plan ends (its yaw filled in when the goal had none)."""
    from dwatune.footprint import Footprint
    from dwatune.planners.base import load_planner
    from dwatune.profiles import resolve_profile

    prof = resolve_profile(load_planner(planner).Params, list(profiles), list(sets))
    body = Footprint.build(prof.costmap.footprint, prof.costmap.robot_radius, 0.0)
    goal_pose = np.zeros(3)
    goal_pose[: len(goal)] = list(goal)[:3]
    if len(goal) < 3 and result.plan.shape[0]:
        goal_pose[2] = result.plan[-1, 2]
    meta = {"planner": planner, "profiles": [str(p) for p in profiles], "set": list(sets),
            "start": list(start), "goal": list(goal)}  # fmt: skip
    write_run(folder, result, world, np.asarray(body.vertices, dtype=np.float64),
              np.asarray(start, dtype=np.float64), goal_pose, meta)  # fmt: skip
