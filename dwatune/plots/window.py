"""``plot-window``: one tick's velocity sets and samples, as the chapter's figures 5.4, 5.7, 5.11.

Each row of the figure is one planner (and profile) at one tick: the velocity panel (Vs, Vd,
Va, Vr, revisited-dwa's ellipse, every sample by status and the kept ones by cost, the chosen,
recorded and measured velocities), the costmap panel (footprint, rollouts, plan, local goal or
eband's band), the cost colour bar, an overview of Vs when the velocity panel is zoomed, and
the legend. Two rows compare two planners or profiles. Library code: nothing is shown, the
backend is Agg.

From Python::

    from dwatune.plots.window import Side, save_window_figure, tick_at
    tick = tick_at([Path("run.bag")], Side("dwa", (Path("dwa.yaml"),)), at_s=7.0)
    save_window_figure([tick], Path("window.png"), view="vx-vy")
"""

from __future__ import annotations

import textwrap
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
from matplotlib.animation import PillowWriter
from matplotlib.axes import Axes
from matplotlib.colors import Colormap, Normalize
from matplotlib.figure import Figure
from matplotlib.text import Text

from dwatune.errors import UsageError
from dwatune.planners.description import WindowDescription
from dwatune.plots._window_costmap import draw_costmap, fit_half_size, view_half_size
from dwatune.plots._window_legend import (
    collapse_note,
    draw_overview,
    legend_handles,
    note_handle,
)
from dwatune.plots._window_ticks import (
    Side,
    WindowTick,
    paired,
    synthetic_tick,
    tick_at,
    ticks_between,
)
from dwatune.plots._window_velocity import (
    VelocityData,
    draw_velocity,
    panel_limits,
    union_limits,
    velocity_data,
)
from dwatune.types import SampleStatus
from dwatune.velocity_sets import Plane, default_view, plane, view_problem

ZOOMS = ("window", "limits")
COUNT_NAMES = {
    SampleStatus.KEPT: "kept",
    SampleStatus.TOO_SLOW: "too slow",
    SampleStatus.TOO_FAST: "too fast",
    SampleStatus.NO_MOTION: "no motion",
    SampleStatus.COLLISION: "in collision",
    SampleStatus.OFF_MAP: "off the map",
    SampleStatus.NO_PATH: "no path",
    SampleStatus.OSCILLATION: "oscillation",
    SampleStatus.RULE: "refused by a rule",
    SampleStatus.SKIPPED: "skipped (could not win)",
}
CMAP = "viridis_r"

# Layout, in inches: one row per tick (titles, the two panels, then the overview and legend).
WIDTH, ROW, TITLE, PANEL, LEFT, RIGHT = 11.4, 7.75, 1.2, 4.1, 0.85, 0.15
VEL_W, COST_X, COST_W, BAR_W = 4.3, 6.0, 4.1, 0.15
Limits = tuple[tuple[float, float], tuple[float, float]]


def check_view(sides: Sequence[tuple[Side, WindowDescription | None]], view: str | None) -> Plane:
    """The plane to draw for ``sides`` (each with its planner's description): ``view``, or the
    first side's default; UsageError, naming the parameter that makes it so, when a planner
    cannot be shown in it."""
    chosen = view or default_view(sides[0][1])
    pl = plane(chosen)
    for side, desc in sides:
        why = view_problem(desc, chosen)
        if why is not None:
            msg = (
                f"--view {chosen}: {side.planner} with {side.label} cannot be shown in the "
                f"vx-vy plane: {why}; use --view vx-omega"
            )
            raise UsageError(msg)
    return pl


def resolve_view(ticks: Sequence[WindowTick], view: str | None) -> Plane:
    """:func:`check_view` for the ticks' sides."""
    return check_view([(t.side, t.description) for t in ticks], view)


#: The colour range of the kept samples' costs: these percentiles when the whole range is more
#: than OUTLIERS times theirs (a few outliers would leave one colour for all the rest).
ROBUST = (2.0, 98.0)
OUTLIERS = 2.0


def _norm(tick: WindowTick) -> tuple[Normalize, str | None] | None:
    """The colour scale of the kept samples' totals, and the colour bar's ``extend`` where it
    clips outliers (None: it clips nothing)."""
    s = tick.decision.samples
    if s is None:
        return None
    kept = s.total[(s.status == SampleStatus.KEPT) & np.isfinite(s.total)]
    if kept.size == 0:
        return None
    lo, hi = float(kept.min()), float(kept.max())
    p_lo, p_hi = (float(v) for v in np.percentile(kept, ROBUST))
    extend = None
    if p_hi > p_lo and hi - lo > OUTLIERS * (p_hi - p_lo):
        extend = {(True, True): "both", (True, False): "min", (False, True): "max"}.get(
            (lo < p_lo, hi > p_hi), "neither"
        )
        lo, hi = p_lo, p_hi
    return Normalize(lo, hi if hi > lo else lo + 1.0), extend


def _fmt(v: Any) -> str:
    return f"vx {v[0]:+.3f}  vy {v[1]:+.3f}  ω {v[2]:+.3f}"


def row_title(tick: WindowTick) -> tuple[str, str, str]:
    """The row's title lines: who and when; the sample counts; the chosen (and recorded)
    command."""
    where = tick.source
    if tick.time_s is not None:
        where += f" at t = {tick.time_s:.2f} s (tick {tick.index})"
    else:
        where += f", measured velocity {_fmt(tick.input.velocity)}"
    first = f"{tick.side.planner}  ·  {tick.side.label}  ·  {where}"
    dec, s = tick.decision, tick.decision.samples
    if s is None or not len(s):
        second = "eband samples no velocities" if "bubbles" in dec.extras else "no samples"
    else:
        parts = [f"{s.count(st)} {COUNT_NAMES[st]}" for st in SampleStatus if s.count(st)]
        second = f"{len(s)} samples: " + ", ".join(parts)
    third = f"command {_fmt(dec.command)} ({dec.status.value}, {dec.mode})"
    if tick.recorded is not None:
        third += f"   ·   recorded {_fmt(tick.recorded)}"
    return first, second, third


def _rect(fig: Figure, x: float, y: float, w: float, h: float) -> tuple[float, float, float, float]:
    fw, fh = fig.get_size_inches()
    return (x / fw, y / fh, w / fw, h / fh)


def _fit(fig: Figure, text: Text, smallest: float) -> None:
    """Shrink ``text`` until it ends within the figure (down to ``smallest`` points), then wrap
    it: a title is never clipped."""
    renderer = fig.canvas.get_renderer()  # type: ignore[attr-defined]
    limit = (WIDTH - RIGHT) * fig.dpi

    def width() -> float:
        return float(text.get_window_extent(renderer).x1)

    size = float(text.get_fontsize())
    while width() > limit and size > smallest:
        size = max(smallest, size - 0.5)
        text.set_fontsize(size)
    if width() > limit:
        left = float(text.get_window_extent(renderer).x0)
        chars = len(text.get_text())
        per_line = max(20, int(chars * (limit - left) / (width() - left)) - 1)
        text.set_text(textwrap.fill(text.get_text(), per_line, break_on_hyphens=False))


def _titles(fig: Figure, top: float, tick: WindowTick) -> None:
    first, second, third = row_title(tick)
    fh = fig.get_size_inches()[1]
    head = fig.text(LEFT / WIDTH, (top - 0.12) / fh, first, fontsize=12.5, fontweight="bold",
                    va="top")  # fmt: skip
    _fit(fig, head, 9.0)
    for k, line in enumerate((second, third)):
        text = fig.text(LEFT / WIDTH, (top - 0.45 - 0.24 * k) / fh, line, fontsize=10, va="top",
                        color="#343a40")  # fmt: skip
        _fit(fig, text, 7.0)


def _zoomed(data: VelocityData, limits: Limits, zoom: str) -> bool:
    """Whether the velocity panel shows less than half of Vs (it then gets an overview)."""
    space = data.space
    if zoom != "window" or space is None or space.polygon.shape[0] < 3:
        return False
    b = space.polygon
    shown = (limits[0][1] - limits[0][0]) * (limits[1][1] - limits[1][0])
    return shown < 0.5 * float(np.ptp(b[:, 0]) * np.ptp(b[:, 1]))


def _draw_row(
    fig: Figure, top: float, tick: WindowTick, data: VelocityData, limits: Limits, zoom: str
) -> dict[str, Any]:
    """Draw one tick's row whose top edge is ``top`` inches above the figure's bottom."""
    bottom = top - TITLE - PANEL
    cmap: Colormap = plt.get_cmap(CMAP)
    scale = _norm(tick)
    norm = None if scale is None else scale[0]
    _titles(fig, top, tick)
    vel: Axes = fig.add_axes(_rect(fig, LEFT, bottom, VEL_W, PANEL))
    vel.set_gid("velocity-panel")
    bubbles = tick.decision.samples is None and "bubbles" in tick.decision.extras
    note = (
        "eband samples no velocities:\nits command, and its band on the costmap"
        if bubbles
        else f"no samples this tick ({tick.decision.mode})"
    )
    drawn = draw_velocity(vel, data, limits, cmap, norm, tick.decision.status.value, note)
    cost: Axes = fig.add_axes(_rect(fig, COST_X, bottom, COST_W, PANEL))
    cost.set_gid("costmap-panel")
    half = fit_half_size(tick) if zoom == "window" else view_half_size(tick)
    drawn_map = draw_costmap(cost, tick, cmap, norm, half)
    if scale is not None:
        norm, extend = scale
        bar_ax = fig.add_axes(_rect(fig, COST_X + COST_W + 0.12, bottom, BAR_W, PANEL))
        mappable = plt.cm.ScalarMappable(norm=norm, cmap=cmap)
        if extend is not None:
            bar = fig.colorbar(mappable, cax=bar_ax, extend=extend)
            label = (
                "total cost of a kept sample (lower is better)\n"
                f"{ROBUST[0]:g}-{ROBUST[1]:g}th percentile: costs beyond it are clipped"
            )
        else:
            bar = fig.colorbar(mappable, cax=bar_ax)
            label = "total cost of a kept sample (lower is better)"
        bar.set_label(label, fontsize=10)
        bar.ax.tick_params(labelsize=9)
    band = bottom - 0.62
    legend_x = LEFT - 0.1
    if _zoomed(data, limits, zoom):
        over = fig.add_axes(_rect(fig, LEFT, band - 1.5, 1.75, 1.3))
        shown = draw_overview(over, data, limits)
        # The ellipse, out of the zoomed panel, is seen in the overview: list it after Vs.
        ellipse = shown.pop("overview-ellipse", None)
        if ellipse is not None:
            drawn = {k: v for k, v in drawn.items() if k != "ellipse"}
            drawn = {"vs": drawn.pop("vs"), "overview-ellipse": ellipse, **drawn}
        drawn.update(shown)
        legend_x = LEFT + 2.2
    handles = legend_handles(drawn) + legend_handles(drawn_map)
    collapsed = collapse_note(data)
    if collapsed is not None:
        handles.append(note_handle(collapsed))
    fh = fig.get_size_inches()[1]
    fig.legend(
        handles=handles,
        loc="upper left",
        bbox_to_anchor=(legend_x / WIDTH, band / fh),
        ncols=3,
        fontsize=9,
        frameon=False,
        borderaxespad=0.0,
        handlelength=1.6,
        columnspacing=1.2,
        labelspacing=0.4,
    )
    return {**drawn, **drawn_map, "velocity-axes": vel, "costmap-axes": cost}


def draw_window(
    fig: Figure, ticks: Sequence[WindowTick], view: str | None = None, zoom: str = "window"
) -> list[dict[str, Any]]:
    """Draw one row per tick into ``fig`` (sized by :func:`figure_size`); return each row's
    artists by gid. Rows of a comparison share the velocity panel's limits."""
    if zoom not in ZOOMS:
        msg = f"--zoom {zoom!r}: expected one of {', '.join(ZOOMS)}"
        raise UsageError(msg)
    pl = resolve_view(ticks, view)
    datas = [velocity_data(t, pl) for t in ticks]
    # eband has no samples: its panel always shows the whole of Vs.
    zooms = [zoom if d.samples is not None else "limits" for d in datas]
    limits = union_limits([panel_limits(d, z) for d, z in zip(datas, zooms, strict=True)])
    height = fig.get_size_inches()[1]
    return [
        _draw_row(fig, height - i * ROW, t, d, limits, z)
        for i, (t, d, z) in enumerate(zip(ticks, datas, zooms, strict=True))
    ]


def figure_size(rows: int) -> tuple[float, float]:
    """The figure's size (inches) for ``rows`` ticks."""
    return WIDTH, ROW * rows


def window_figure(
    ticks: Sequence[WindowTick], view: str | None = None, zoom: str = "window"
) -> Figure:
    """The plot-window figure of one tick, or of two compared side by side (two rows)."""
    if not 1 <= len(ticks) <= 2:
        msg = f"plot-window draws one tick or compares two, got {len(ticks)}"
        raise UsageError(msg)
    fig = plt.figure(figsize=figure_size(len(ticks)))
    try:
        draw_window(fig, ticks, view, zoom)
    except BaseException:
        plt.close(fig)
        raise
    return fig


def _save(fig: Figure, out: Path, dpi: float) -> None:
    try:
        fig.savefig(out, dpi=dpi)
    except OSError as err:
        msg = f"cannot write {out}: {err.strerror or err}"
        raise UsageError(msg) from err


def save_window_figure(
    ticks: Sequence[WindowTick],
    out: Path,
    view: str | None = None,
    zoom: str = "window",
    dpi: float = 100.0,
) -> Path:
    """Draw the figure into ``out`` (PNG, SVG or PDF by its suffix) and return it."""
    fig = window_figure(ticks, view, zoom)
    try:
        _save(fig, out, dpi)
    finally:
        plt.close(fig)
    return out


def animate_window(
    frames: Iterable[Sequence[WindowTick]],
    out: Path,
    view: str | None = None,
    zoom: str = "limits",
    fps: int = 10,
    dpi: float = 72.0,
) -> int:
    """Write one GIF frame per item of ``frames`` (one or two ticks each) into ``out``; return
    how many frames were written. The figure is redrawn from scratch for every frame."""
    if fps < 1:
        msg = f"--fps {fps}: expected a whole number >= 1"
        raise UsageError(msg)
    fig: Figure | None = None
    writer = PillowWriter(fps=fps)
    count = 0
    try:
        for ticks in frames:
            if fig is None:
                fig = plt.figure(figsize=figure_size(len(ticks)))
                try:
                    writer.setup(fig, str(out), dpi=dpi)
                except OSError as err:
                    msg = f"cannot write {out}: {err.strerror or err}"
                    raise UsageError(msg) from err
            fig.clear()
            draw_window(fig, ticks, view, zoom)
            writer.grab_frame()
            count += 1
        if fig is not None:
            try:
                writer.finish()
            except OSError as err:
                msg = f"cannot write {out}: {err.strerror or err}"
                raise UsageError(msg) from err
    finally:
        if fig is not None:
            plt.close(fig)
    return count


__all__ = [
    "ZOOMS",
    "Side",
    "WindowTick",
    "animate_window",
    "check_view",
    "draw_window",
    "figure_size",
    "paired",
    "resolve_view",
    "save_window_figure",
    "synthetic_tick",
    "tick_at",
    "ticks_between",
    "window_figure",
]
