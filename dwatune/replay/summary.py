"""The replay summary: what a tuner reads first, computed from the per-tick table alone."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pandas as pd

AXES = ("vx", "vy", "omega")
ACTUAL_COLLISION_SHARE = 0.05
"""Share of ticks with the recorded pose in collision above which the summary says the footprint
or the costmap settings are likely wrong for the robot: a robot that really drove is not inside
an obstacle, so beyond a few ticks of sensor noise or a person brushing past, the model is."""


def _f(value: Any) -> float | None:
    """A JSON-safe float: NaN and infinities become None."""
    v = float(value)
    return v if math.isfinite(v) else None


def agreement(commanded: np.ndarray, recorded: np.ndarray) -> dict[str, Any]:
    """RMSE and Pearson correlation of two series, over the ticks where both are finite.

    The correlation is None when fewer than two ticks pair up or either series is constant.
    """
    both = np.isfinite(commanded) & np.isfinite(recorded)
    a, b = commanded[both], recorded[both]
    n = int(a.shape[0])
    if n == 0:
        return {"ticks": 0, "rmse": None, "pearson": None}
    rmse = math.sqrt(float(np.mean((a - b) ** 2)))
    pearson = None
    if n >= 2 and np.ptp(a) > 0.0 and np.ptp(b) > 0.0:
        pearson = _f(np.corrcoef(a, b)[0, 1])
    return {"ticks": n, "rmse": rmse, "pearson": pearson}


def summarize(ticks: pd.DataFrame, stale_odometry_s: float = 0.2) -> dict[str, Any]:
    """Return the summary of a replay's per-tick table (see product.md section 5).

    Ticks whose odometry is older than ``stale_odometry_s`` are counted: their pose is the last
    one received, as move_base would keep it, but a gap that long is worth knowing about.
    """
    n = len(ticks)
    out: dict[str, Any] = {"ticks": n}
    if n == 0:
        return out
    status = ticks["status"]
    out["no_valid_trajectory"] = int((status == "no_valid_trajectory").sum())
    out["no_valid_share"] = out["no_valid_trajectory"] / n
    out["goal_reached"] = int((status == "goal_reached").sum())
    if "costmap_reset" in ticks:
        out["costmap_resets"] = int(ticks["costmap_reset"].sum())
    out["predicted_collisions"] = int(ticks["predicted_collision"].sum())
    overlaps = ticks.get("footprint_overlap", None)
    out["footprint_overlaps"] = 0 if overlaps is None else int(overlaps.sum())
    out["actual_collisions"] = int(ticks["actual_collision"].sum())
    out["actual_collision_share"] = out["actual_collisions"] / n
    out["recorded_command_ticks"] = int(ticks["rec_vx"].notna().sum())
    out["notes"] = _notes(out)
    clear = ticks["clearance_m"].to_numpy(dtype=float)
    finite = clear[np.isfinite(clear)]
    out["min_clearance_m"] = _f(finite.min()) if finite.size else None
    out["span_s"] = [_f(ticks["time_s"].iloc[0]), _f(ticks["time_s"].iloc[-1])]
    if "odom_age_s" in ticks:
        age = ticks["odom_age_s"].to_numpy(dtype=float)
        out["stale_odometry_ticks"] = int((age > stale_odometry_s).sum())
        out["max_odometry_age_s"] = _f(np.nanmax(age)) if np.isfinite(age).any() else None
    commands: dict[str, Any] = {}
    agree: dict[str, Any] = {}
    for axis in AXES:
        c = ticks[f"cmd_{axis}"].to_numpy(dtype=float)
        commands[axis] = {
            "mean": _f(c.mean()),
            "std": _f(c.std()),
            "min": _f(c.min()),
            "max": _f(c.max()),
            "mean_abs": _f(np.abs(c).mean()),
        }
        agree[axis] = agreement(c, ticks[f"rec_{axis}"].to_numpy(dtype=float))
    # Why samples were rejected, over every tick (the engine's rejected_<reason> columns).
    rejected = [c for c in ticks.columns if c.startswith("rejected_")]
    out["rejected_samples"] = {c.removeprefix("rejected_"): int(ticks[c].sum()) for c in rejected}
    out["command"] = commands
    out["agreement"] = agree
    plan_ms = ticks["plan_ms"].to_numpy(dtype=float)
    out["plan_ms"] = {"mean": _f(plan_ms.mean()), "p99": _f(np.percentile(plan_ms, 99))}
    cost_ms = ticks["costmap_ms"].to_numpy(dtype=float)
    out["costmap_ms"] = {"mean": _f(cost_ms.mean()), "p99": _f(np.percentile(cost_ms, 99))}
    return out


def _notes(out: dict[str, Any]) -> list[str]:
    """One line per figure of the summary that needs explaining."""
    notes = []
    n, actual = out["ticks"], out["actual_collisions"]
    if actual and out["actual_collision_share"] >= ACTUAL_COLLISION_SHARE:
        notes.append(
            f"the recorded pose is in collision on {actual} of {n} ticks "
            f"({100.0 * actual / n:.1f} %): the footprint or the costmap settings (inflation, "
            "obstacle range, sensor frames) are likely wrong for this robot"
        )
    if out["footprint_overlaps"]:
        notes.append(
            f"footprint overlaps {out['footprint_overlaps']}: the chosen trajectory's true "
            "outline touches a lethal cell that the planner's footprint check (the originals' "
            "Bresenham raster of the outline) steps over, so the planner judged it legal"
        )
    return notes
