"""The tick stream as a table: what the planner would see at each tick, one row per tick."""

from __future__ import annotations

from collections.abc import Iterable

import numpy as np
import pandas as pd

from dwatune.types import Frame

COLUMNS = (
    "t_s", "time_ns", "x", "y", "yaw", "vx", "vy", "omega", "cmd_vx", "cmd_vy", "cmd_omega",
    "scan_points", "plan_points", "plan_length_m", "goal_x", "goal_y", "goal_yaw",
)  # fmt: skip


def ticks_table(frames: Iterable[Frame], origin_ns: int) -> pd.DataFrame:
    """One row per frame; ``t_s`` is seconds since ``origin_ns``; NaN where an input is absent."""
    rows = []
    nan3 = (np.nan, np.nan, np.nan)
    for f in frames:
        plan = f.plan.poses if f.plan is not None else np.zeros((0, 3))
        length = float(np.hypot(*np.diff(plan[:, :2], axis=0).T).sum()) if len(plan) > 1 else 0.0
        rows.append(
            (
                (f.time_ns - origin_ns) / 1e9,
                f.time_ns,
                *f.pose,
                *f.velocity,
                *(f.cmd if f.cmd is not None else nan3),
                sum(s.points.shape[0] for s in f.scans),
                plan.shape[0],
                length,
                *(f.goal if f.goal is not None else nan3),
            )
        )
    table = pd.DataFrame(rows, columns=list(COLUMNS))
    return table.astype({"time_ns": "int64", "scan_points": "int64", "plan_points": "int64"})
