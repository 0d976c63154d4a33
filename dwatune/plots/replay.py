"""``plot-replay``: commanded against recorded twists over time, and the path on the obstacles.

Everything is drawn from a run folder (``ticks.parquet``, ``obstacles.npz``); nothing re-plans.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from dwatune.replay.mosaic import FILE as OBSTACLES
from dwatune.replay.results import RunFiles
from dwatune.types import Cost

LETHAL, INSCRIBED = int(Cost.LETHAL), int(Cost.INSCRIBED)

AXES = (("vx", "vx [m/s]"), ("vy", "vy [m/s]"), ("omega", "omega [rad/s]"))
NO_VALID: dict[str, Any] = {"color": "tab:orange", "marker": "x", "label": "no valid trajectory"}
COLLISION: dict[str, Any] = {"color": "tab:red", "marker": "o", "label": "predicted collision"}


def _marks(ticks: pd.DataFrame) -> tuple[np.ndarray, np.ndarray]:
    no_valid = (ticks["status"] == "no_valid_trajectory").to_numpy()
    collision = ticks["predicted_collision"].to_numpy(dtype=bool)
    return no_valid, collision


def draw_twist(ax: Axes, ticks: pd.DataFrame, axis: str, label: str) -> list[Any]:
    """Draw one velocity axis: commanded (step), recorded, and the marked ticks."""
    t = ticks["time_s"].to_numpy()
    cmd = ticks[f"cmd_{axis}"].to_numpy(dtype=float)
    rec = ticks[f"rec_{axis}"].to_numpy(dtype=float)
    artists: list[Any] = []
    artists += ax.step(t, cmd, where="post", color="tab:blue", lw=1.2, label="commanded")
    artists += ax.plot(t, rec, color="0.4", lw=1.0, ls="--", label="recorded")
    no_valid, collision = _marks(ticks)
    for mask, style in ((no_valid, NO_VALID), (collision, COLLISION)):
        if mask.any():
            artists.append(ax.scatter(t[mask], cmd[mask], s=18, zorder=3, **style))
    ax.set_ylabel(label)
    ax.grid(alpha=0.3)
    return artists


def draw_path(ax: Axes, ticks: pd.DataFrame, obstacles: dict[str, Any] | None) -> list[Any]:
    """Draw the robot's recorded path over the obstacles the costmaps held, with the marks."""
    artists: list[Any] = []
    if obstacles is not None:
        data, res = obstacles["data"], float(obstacles["resolution"])
        ox, oy = (float(v) for v in obstacles["origin"])
        extent = (ox, ox + data.shape[1] * res, oy, oy + data.shape[0] * res)
        shade = np.where(data == LETHAL, 1.0, np.where(data == INSCRIBED, 0.3, 0.0))
        artists.append(
            ax.imshow(shade, origin="lower", extent=extent, cmap="Greys", vmin=0.0, vmax=1.0)
        )
    x, y = ticks["x"].to_numpy(), ticks["y"].to_numpy()
    artists += ax.plot(x, y, color="tab:blue", lw=1.5, label="path (recorded)")
    artists += ax.plot(x[:1], y[:1], "o", color="tab:green", label="start")
    artists += ax.plot(x[-1:], y[-1:], "s", color="tab:blue", label="end")
    no_valid, collision = _marks(ticks)
    for mask, style in ((no_valid, NO_VALID), (collision, COLLISION)):
        if mask.any():
            artists.append(ax.scatter(x[mask], y[mask], s=20, zorder=3, **style))
    ax.set_aspect("equal")
    ax.set_title("path on the costmaps' lethal (black) and inscribed (grey) cells", fontsize=9)
    ax.set_xlabel("x [m] (odom)")
    ax.set_ylabel("y [m] (odom)")
    return artists


def replay_figure(run: RunFiles) -> Figure:
    """The whole plot-replay figure for a run folder."""
    ticks = run.ticks
    fig = plt.figure(figsize=(13, 7), layout="constrained")
    grid = fig.add_gridspec(3, 2, width_ratios=(1.6, 1.0))
    axes = [fig.add_subplot(grid[i, 0]) for i in range(3)]
    for ax, (axis, label) in zip(axes, AXES, strict=True):
        draw_twist(ax, ticks, axis, label)
    axes[-1].set_xlabel("time since the recording's start [s]")
    axes[0].legend(loc="upper right", fontsize=8)
    path_ax = fig.add_subplot(grid[:, 1])
    obstacle_file = run.path / OBSTACLES
    obstacles = dict(np.load(obstacle_file)) if obstacle_file.exists() else None
    draw_path(path_ax, ticks, obstacles)
    path_ax.legend(loc="best", fontsize=8)
    s, m = run.summary, run.manifest
    fig.suptitle(
        f"{s.get('recording')} through {m.get('planner')}: {s['ticks']} ticks, "
        f"{s.get('no_valid_trajectory', 0)} without a valid trajectory, "
        f"{s.get('predicted_collisions', 0)} predicted collisions"
    )
    return fig


def save_replay_figure(run: RunFiles, out: Path) -> Path:
    """Draw the run's figure into ``out`` (PNG, SVG or PDF by its suffix) and return it."""
    fig = replay_figure(run)
    try:
        fig.savefig(out, dpi=110)
    finally:
        plt.close(fig)
    return out
