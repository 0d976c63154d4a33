"""The velocity panel of ``plot-window``: Vs, Vd, Va, Vr, the ellipse and every sample.

Every drawn element carries a ``gid`` (``vs``, ``vd``, ``vr``, ``va-excluded``, ``ellipse``,
``samples-<status>``, ``chosen``, ``chosen-sample``, ``recorded``, ``measured``) so that tests
and users can find it in the figure. Each status is one scatter whose offsets are its samples;
samples of the collapsed axis share a plane point and are drawn worst first, so each point shows
its best sample on top.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import PatchCollection
from matplotlib.colors import Colormap, Normalize
from matplotlib.patches import Circle, Polygon, Rectangle
from numpy.typing import NDArray

from dwatune.plots._window_ticks import WindowTick
from dwatune.plots.admissible import Admissibility, admissibility, excluded_points
from dwatune.types import F64, SampleSet, SampleStatus
from dwatune.velocity_sets import (
    STATUS_RANK,
    Collapsed,
    Plane,
    PlaneWindow,
    SearchSpace,
    collapse,
    dynamic_window,
    ellipse_outline,
    reachable,
    search_space,
)

Limits = tuple[tuple[float, float], tuple[float, float]]

#: label, marker, colour (None: by cost), size relative to a kept marker
STATUS_STYLE: dict[SampleStatus, tuple[str, str, str | None, float]] = {
    SampleStatus.KEPT: ("kept (colour: cost)", "o", None, 1.0),
    SampleStatus.TOO_SLOW: ("removed: too slow", "o", "#f03e3e", 0.6),
    SampleStatus.TOO_FAST: ("removed: too fast", "o", "#c92a2a", 0.6),
    SampleStatus.NO_MOTION: ("removed: no motion", "o", "#adb5bd", 0.6),
    SampleStatus.COLLISION: ("in collision", "X", "#212529", 0.7),
    SampleStatus.OFF_MAP: ("off the map", "X", "#8d6e63", 0.7),
    SampleStatus.NO_PATH: ("no path", "s", "#f76707", 0.6),
    SampleStatus.OSCILLATION: ("oscillation", "P", "#9c36b5", 0.7),
    SampleStatus.RULE: ("refused by a rule", "v", "#868e96", 0.7),
    SampleStatus.SKIPPED: ("skipped: could not win", ".", "#ced4da", 0.4),
}
CHOSEN = "#e64980"
RECORDED = "#1971c2"
WINDOW = "#1c7ed6"
ELLIPSE = "#0c8599"
SAMPLED = "#f08c00"


@dataclass(frozen=True, slots=True)
class VelocityData:
    """What the velocity panel shows for one tick, in the plane's coordinates."""

    plane: Plane
    space: SearchSpace | None
    window: PlaneWindow | None
    vr: F64
    samples: SampleSet | None
    collapsed: Collapsed | None
    admissible: Admissibility | None
    excluded: NDArray[np.bool_] | None
    command: F64
    chosen_sample: F64 | None
    recorded: F64 | None
    measured: F64


def velocity_data(tick: WindowTick, pl: Plane) -> VelocityData:
    """Compute Vs, Vd, Va and Vr for ``tick`` in plane ``pl``."""
    desc, dec, inp = tick.description, tick.decision, tick.input
    space = search_space(desc, pl)
    window = dynamic_window(desc, pl)
    samples = dec.samples if dec.samples is not None and len(dec.samples) else None
    col = adm = excl = chosen = None
    acc = None if desc is None else desc.braking
    if samples is not None:
        col = collapse(samples, pl)
        if acc is not None and samples.rollouts is not None:
            adm = admissibility(samples, inp.costmap, tick.profile.footprint, acc, tick.sim_period)
            excl = excluded_points(col, adm)
        if samples.chosen >= 0:
            chosen = col.xy[samples.chosen]
    recorded = None if tick.recorded is None else pl.project(tick.recorded)
    return VelocityData(
        pl,
        space,
        window,
        reachable(space, window),
        samples,
        col,
        adm,
        excl,
        pl.project(dec.command),
        chosen,
        recorded,
        pl.project(inp.velocity),
    )


def bounds(points: list[F64]) -> F64:
    """``[x0, x1, y0, y1]`` of the finite points among ``points`` (each (K, 2) or (2,))."""
    pts = np.concatenate([np.asarray(p, dtype=np.float64).reshape(-1, 2) for p in points])
    pts = pts[np.all(np.isfinite(pts), axis=1)]
    return np.array([pts[:, 0].min(), pts[:, 0].max(), pts[:, 1].min(), pts[:, 1].max()])


def panel_limits(data: VelocityData, zoom: str) -> Limits:
    """Axis limits: around the samples (``window``) or the whole of Vs (``limits``)."""
    pts: list[F64] = [data.command, data.measured]
    if data.recorded is not None:
        pts.append(data.recorded)
    col = data.collapsed
    if zoom == "window" and col is not None:
        pts += [col.points - col.half, col.points + col.half]
        if data.window is not None and data.window.horizon_name == "h":
            x0, x1, y0, y1 = data.window.box
            pts.append(np.array([[x0, y0], [x1, y1]]))
        if data.window is not None and data.window.sampled is not None:
            x0, x1, y0, y1 = data.window.sampled
            pts.append(np.array([[x0, y0], [x1, y1]]))
    else:
        if data.space is not None:
            pts.append(data.space.polygon)
        if col is not None:
            pts.append(col.points)
    b = bounds(pts)
    pad_x = max(0.06 * (b[1] - b[0]), 0.02)
    pad_y = max(0.06 * (b[3] - b[2]), 0.02)
    return (b[0] - pad_x, b[1] + pad_x), (b[2] - pad_y, b[3] + pad_y)


def union_limits(limits: list[Limits]) -> Limits:
    """The smallest limits holding all of ``limits`` (for side-by-side panels)."""
    xs = [v for lim in limits for v in lim[0]]
    ys = [v for lim in limits for v in lim[1]]
    return (min(xs), max(xs)), (min(ys), max(ys))


def _points_per_unit(ax: Axes) -> tuple[float, float]:
    """Typographic points per data unit along x and y for the axes' current limits."""
    box = ax.get_position()
    fig = ax.get_figure(root=True)
    assert fig is not None
    w_in, h_in = fig.get_size_inches()
    x0, x1 = ax.get_xlim()
    y0, y1 = ax.get_ylim()
    return box.width * w_in * 72.0 / (x1 - x0), box.height * h_in * 72.0 / (y1 - y0)


def _marker_sizes(ax: Axes, col: Collapsed) -> F64:
    """Scatter sizes (points^2) so that a kept marker fills 80% of its sample's cell."""
    px, py = _points_per_unit(ax)
    cell = np.minimum(2.0 * col.half[:, 0] * px, 2.0 * col.half[:, 1] * py)
    diameter = np.clip(0.8 * cell, 2.5, 16.0)
    return np.asarray(diameter[col.point] ** 2, dtype=np.float64)


def _visible(ax: Axes, pts: F64) -> bool:
    """Whether any of ``pts`` (K, 2) lies within the axes' limits."""
    (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
    inside = (pts[:, 0] >= x0) & (pts[:, 0] <= x1) & (pts[:, 1] >= y0) & (pts[:, 1] <= y1)
    return bool(inside.any())


def _hide_label_unless_visible(ax: Axes, artist: Any, pts: F64) -> Any:
    # A bound outside the zoomed panel keeps its artist (and gid) but leaves the legend.
    if not _visible(ax, pts):
        artist.set_label("_" + str(artist.get_label()))
    return artist


def _draw_space(ax: Axes, space: SearchSpace, pl: Plane) -> dict[str, Any]:
    out: dict[str, Any] = {}
    out["vs"] = ax.add_patch(
        Polygon(
            space.polygon,
            closed=True,
            fc="#f1f3f5",
            ec="black",
            lw=1.3,
            zorder=0,
            gid="vs",
            label="Vs: the configured limits",
        )
    )
    if space.ellipse is not None and pl.view == "vx-vy":
        e = ellipse_outline(*space.ellipse)
        (line,) = ax.plot(
            np.append(e[:, 0], e[0, 0]),
            np.append(e[:, 1], e[0, 1]),
            color=ELLIPSE,
            lw=2.0,
            zorder=2,
            gid="ellipse",
            label="the two half-ellipses (fig. 5.11)",
        )
        out["ellipse"] = _hide_label_unless_visible(ax, line, e)
    if space.min_speed is not None and space.min_speed > 0.0 and pl.view == "vx-vy":
        patch = ax.add_patch(
            Circle(
                (0.0, 0.0),
                space.min_speed,
                fill=False,
                ls=":",
                lw=1.2,
                ec="#c92a2a",
                zorder=2,
                gid="vs-min-speed",
                label=space.min_label,
            )
        )
        pts = space.min_speed * ellipse_outline(1.0, 1.0, 1.0)
        out["vs-min-speed"] = _hide_label_unless_visible(ax, patch, pts)
    if space.slow_box is not None and pl.view == "vx-omega":
        a, b = space.slow_box
        patch = ax.add_patch(
            Rectangle(
                (-a, -b),
                2 * a,
                2 * b,
                fc="white",
                ec="#c92a2a",
                hatch="///",
                lw=0.8,
                zorder=1.5,
                gid="vs-too-slow",
                label=space.slow_label,
            )
        )
        corners = np.array([[-a, -b], [a, -b], [a, b], [-a, b], [0.0, 0.0]])
        out["vs-too-slow"] = _hide_label_unless_visible(ax, patch, corners)
    return out


def _draw_sets(ax: Axes, data: VelocityData) -> dict[str, Any]:
    out: dict[str, Any] = {}
    if data.space is not None:
        out.update(_draw_space(ax, data.space, data.plane))
    w = data.window
    sampled = None if w is None else w.sampled
    if data.vr.shape[0] >= 3:
        label = "Vr = Vs ∩ Vd ∩ Va (green)"
        if sampled is not None:
            label = "Vr = Vs ∩ the window sampled ∩ Va (green)"
        out["vr"] = ax.add_patch(
            Polygon(data.vr, closed=True, fc="#b2f2bb", ec="none", zorder=1, gid="vr", label=label)
        )
    if w is not None:
        x0, x1, y0, y1 = w.box
        out["vd"] = ax.add_patch(
            Rectangle(
                (x0, y0),
                x1 - x0,
                y1 - y0,
                fill=False,
                ls="--",
                lw=1.5,
                ec=WINDOW,
                zorder=2.5,
                gid="vd",
                label=f"Vd: measured ± acc · {w.horizon_name} ({w.horizon:.2f} s)",
            )
        )
    if w is not None and sampled is not None:
        x0, x1, y0, y1 = sampled
        why = f":\n{w.note}" if w.note else ""
        out["sampled"] = ax.add_patch(
            Rectangle(
                (x0, y0),
                x1 - x0,
                y1 - y0,
                fill=False,
                ls=":",
                lw=1.8,
                ec=SAMPLED,
                zorder=2.6,
                gid="sampled",
                label=f"the window sampled this tick{why}",
            )
        )
    col, excl = data.collapsed, data.excluded
    if col is not None and excl is not None and excl.any():
        cells = [
            Rectangle((x - hx, y - hy), 2 * hx, 2 * hy)
            for (x, y), (hx, hy) in zip(col.points[excl], col.half[excl], strict=True)
        ]
        coll = PatchCollection(cells, fc="#495057", ec="none", alpha=0.6, zorder=1.8)
        coll.set_gid("va-excluded")
        coll.set_label("not in Va: cannot brake in time\n(v > √(2·dist·acc), eq. 5.1.7)")
        out["va-excluded"] = ax.add_collection(coll)
    return out


def _draw_samples(
    ax: Axes, data: VelocityData, cmap: Colormap, norm: Normalize | None
) -> dict[str, Any]:
    out: dict[str, Any] = {}
    s, col = data.samples, data.collapsed
    if s is None or col is None:
        return out
    sizes = _marker_sizes(ax, col)
    for status in sorted(SampleStatus, key=lambda st: STATUS_RANK[st]):
        idx = col.order[s.status[col.order] == status]
        if idx.size == 0:
            continue
        label, marker, colour, scale = STATUS_STYLE[status]
        name = f"samples-{status.name.lower()}"
        style: dict[str, Any] = {"c": colour}
        if colour is None:
            style = {
                "c": s.total[idx],
                "cmap": cmap,
                "norm": norm,
                "edgecolors": "#343a40",
                "linewidths": 0.3,
            }
        out[name] = ax.scatter(
            col.xy[idx, 0],
            col.xy[idx, 1],
            s=sizes[idx] * scale * scale,
            marker=marker,
            zorder=3.0 + 0.05 * STATUS_RANK[status],
            gid=name,
            label=f"{label}: {idx.size}",
            **style,
        )
    return out


def _draw_commands(ax: Axes, data: VelocityData, status: str) -> dict[str, Any]:
    out: dict[str, Any] = {}
    m = data.measured
    out["measured"] = ax.scatter(
        [m[0]],
        [m[1]],
        marker="+",
        s=160,
        c="black",
        linewidths=1.8,
        zorder=6,
        gid="measured",
        label="measured (odometry)",
    )
    if data.recorded is not None:
        r = data.recorded
        out["recorded"] = ax.scatter(
            [r[0]],
            [r[1]],
            marker="D",
            s=90,
            facecolors="none",
            edgecolors=RECORDED,
            linewidths=2.0,
            zorder=7,
            gid="recorded",
            label="recorded command",
        )
    c, cs = data.command, data.chosen_sample
    if cs is not None and not np.allclose(cs, c, atol=1e-9):
        out["chosen-sample"] = ax.scatter(
            [cs[0]],
            [cs[1]],
            marker="o",
            s=170,
            facecolors="none",
            edgecolors=CHOSEN,
            linewidths=1.8,
            zorder=7.5,
            gid="chosen-sample",
            label="chosen sample (command:\nits first ramp step)",
        )
    out["chosen"] = ax.scatter(
        [c[0]],
        [c[1]],
        marker="*",
        s=300,
        c=CHOSEN,
        edgecolors="black",
        linewidths=0.8,
        zorder=8,
        gid="chosen",
        label=f"command ({status})",
    )
    return out


def draw_velocity(
    ax: Axes,
    data: VelocityData,
    limits: Limits,
    cmap: Colormap,
    norm: Normalize | None,
    status: str,
    note: str = "no samples this tick",
) -> dict[str, Any]:
    """Draw the velocity panel into ``ax`` (fixed position) and return its artists by gid;
    ``note`` is written into a panel without samples."""
    ax.set_xlim(*limits[0])
    ax.set_ylim(*limits[1])
    out = _draw_sets(ax, data)
    out.update(_draw_samples(ax, data, cmap, norm))
    out.update(_draw_commands(ax, data, status))
    xl, yl = data.plane.labels
    ax.set_xlabel(xl, fontsize=10.5)
    ax.set_ylabel(yl, fontsize=10.5)
    ax.tick_params(labelsize=9.5)
    ax.grid(alpha=0.25, lw=0.5, zorder=-1)
    ax.set_axisbelow(True)
    s = data.samples
    if s is None:
        ax.text(
            0.03,
            0.97,
            note,
            transform=ax.transAxes,
            ha="left",
            va="top",
            fontsize=9,
            color="#495057",
            bbox={"fc": "white", "ec": "#ced4da", "alpha": 0.9},
        )
    title = f"velocity space ({xl.split()[0]}, {yl.split()[0]})"
    if s is not None and data.collapsed is not None:
        pts = data.collapsed.points.shape[0]
        if pts < len(s):
            title += f": {len(s)} samples on {pts} points, {data.plane.third_name} collapsed"
    ax.set_title(title, fontsize=10.5)
    return out
