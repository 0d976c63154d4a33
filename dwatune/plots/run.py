"""``plot-run``: a simulated run on its map: the path, the footprint at intervals, the plan, and
where the run collided, got stuck or ran a recovery.

Everything comes from a run folder (:mod:`dwatune.simulate.runfolder`); nothing is simulated.
"""

from __future__ import annotations

import textwrap
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from dwatune.geometry import compose
from dwatune.simulate.runfolder import RunData
from dwatune.simulate.world import OccupancyMap

STATUS_COLOURS = {
    "succeeded": "tab:green",
    "collided": "tab:red",
    "stuck": "tab:orange",
    "timed_out": "tab:purple",
}


def _footprint_at(footprint: np.ndarray, pose: np.ndarray) -> np.ndarray:
    """The footprint's vertices (N, 2) placed at ``pose`` (map frame)."""
    local = np.column_stack([footprint[:, :2], np.zeros(footprint.shape[0])])
    return np.asarray([compose(pose, v)[:2] for v in local])


def draw_map(ax: Axes, world: OccupancyMap) -> None:
    """The occupancy grid in the map frame: obstacles black, unknown grey, free white."""
    shade = np.full(world.data.shape, 1.0)
    shade[world.data < 0] = 0.75
    shade[world.occupied] = 0.0
    x0, y0 = float(world.origin[0]), float(world.origin[1])
    # The grid frame's yaw is drawn as zero: every map dwatune writes has none.
    extent = (x0, x0 + world.width * world.resolution, y0, y0 + world.height * world.resolution)
    ax.imshow(shade, cmap="gray", vmin=0.0, vmax=1.0, origin="lower", extent=extent,
              interpolation="nearest")  # fmt: skip
    ax.set_aspect("equal")


def draw_run(ax: Axes, run: RunData, every_s: float = 1.0, title: str | None = None) -> None:
    """Draw ``run`` on ``ax``: map, plan, path, footprints every ``every_s`` simulated seconds
    (and at the end), start and goal, and marks where it collided, got stuck, timed out or
    ran a recovery."""
    draw_map(ax, run.world)
    tr = run.trace
    xy = tr[["x", "y"]].to_numpy(dtype=float)
    poses = tr[["x", "y", "yaw"]].to_numpy(dtype=float)
    status = str(run.outcome.get("outcome", {}).get("status", ""))
    colour = STATUS_COLOURS.get(status, "tab:blue")
    if run.plan.shape[0]:
        ax.plot(run.plan[:, 0], run.plan[:, 1], color="tab:cyan", lw=1.2, ls="--", label="plan")
    if xy.shape[0]:
        ax.plot(xy[:, 0], xy[:, 1], color=colour, lw=1.6, label="path")
        t = tr["time_s"].to_numpy(dtype=float)
        marks = np.flatnonzero(np.diff(np.floor(t / every_s), prepend=-1.0) > 0)
        marks = np.unique(np.append(marks, len(t) - 1))
        for i in marks:
            outline = _footprint_at(run.footprint, poses[i])
            ax.add_patch(Polygon(outline, closed=True, fill=False, ec=colour, lw=0.7, alpha=0.6))
        rec = (tr["status"] == "recovery").to_numpy()
        if rec.any():
            ax.scatter(xy[rec, 0], xy[rec, 1], s=10, color="tab:orange", label="recovery")
        end = xy[-1]
        if status == "collided":
            ax.scatter(
                end[0], end[1], s=90, marker="X", color="tab:red", zorder=5, label="collision"
            )
        elif status in ("stuck", "timed_out"):
            ax.scatter(
                end[0],
                end[1],
                s=80,
                marker="s",
                color=colour,
                zorder=5,
                label=status.replace("_", " "),
            )
    ax.scatter(run.start[0], run.start[1], s=40, marker="o", color="k", zorder=4, label="start")
    ax.scatter(
        run.goal[0], run.goal[1], s=90, marker="*", color="gold", ec="k", zorder=4, label="goal"
    )
    o = run.outcome.get("outcome", {})
    head = title or str(run.outcome.get("planner", "run"))
    ax.set_title(f"{head}: {status} at {float(o.get('time_s', 0.0)):.1f} s", fontsize=9)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")


def _limits(runs: Sequence[RunData], margin: float = 0.6) -> tuple[float, float, float, float]:
    """The box around every run's path, start, goal and plan, ``margin`` metres wider, cut to
    the map."""
    pts = [np.atleast_2d(r.start[:2]) for r in runs] + [np.atleast_2d(r.goal[:2]) for r in runs]
    pts += [r.trace[["x", "y"]].to_numpy(dtype=float) for r in runs if len(r.trace)]
    pts += [r.plan[:, :2] for r in runs if r.plan.shape[0]]
    allp = np.concatenate(pts)
    w = runs[0].world
    x0, y0 = float(w.origin[0]), float(w.origin[1])
    x1, y1 = x0 + w.width * w.resolution, y0 + w.height * w.resolution
    lo, hi = allp.min(axis=0) - margin, allp.max(axis=0) + margin
    return max(x0, lo[0]), min(x1, hi[0]), max(y0, lo[1]), min(y1, hi[1])


def plot_runs(
    runs: Sequence[RunData], titles: Sequence[str], suptitle: str = "", every_s: float = 1.0
) -> Figure:
    """One panel per run, side by side, each cut to the region every run used."""
    n = len(runs)
    box = _limits(runs)
    # Panels as tall as the region's shape asks, within reason; room below for the legend.
    aspect = (box[3] - box[2]) / max(box[1] - box[0], 1e-9)
    width = 4.2 if n > 1 else 6.0
    height = min(max(width * aspect, 1.6), 6.0) + 1.4 + (0.5 if suptitle else 0.0)
    # A Figure outside pyplot: nothing global holds it.
    fig = Figure(figsize=(width * n + 0.6, height), layout="constrained")
    axes = fig.subplots(1, n, squeeze=False)[0]
    for ax, run, title in zip(axes, runs, titles, strict=True):
        draw_run(ax, run, every_s, title)
        ax.set_xlim(box[0], box[1])
        ax.set_ylim(box[2], box[3])
    handles: dict[str, Any] = {}
    for ax in axes:
        for h, label in zip(*ax.get_legend_handles_labels(), strict=True):
            handles.setdefault(label, h)
    fig.legend(list(handles.values()), list(handles), loc="outside lower center", ncols=8,
               fontsize=8, frameon=False)  # fmt: skip
    if suptitle:
        fig.suptitle(textwrap.fill(suptitle, 40 * n + 30), fontsize=10)
    return fig


def plot_run(run: RunData, every_s: float = 1.0) -> Figure:
    """The figure ``plot-run`` saves: one run on its map."""
    return plot_runs([run], [str(run.outcome.get("planner", "run"))], every_s=every_s)


def save(fig: Figure, target: Path) -> None:
    """Write ``fig`` as a PNG (the folder is created)."""
    target.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(target, dpi=100)
