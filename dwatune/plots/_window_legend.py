"""The legend and the overview of ``plot-window``'s velocity panel.

The overview is a small map of the whole of Vs with the zoomed panel's extent on it; legend
entries of scatters are drawn at one fixed size, whatever a marker's size in the panel.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.lines import Line2D
from matplotlib.patches import Polygon, Rectangle

from dwatune.plots._window_velocity import (
    CHOSEN,
    ELLIPSE,
    RECORDED,
    STATUS_STYLE,
    WINDOW,
    Limits,
    VelocityData,
    bounds,
)
from dwatune.velocity_sets import ellipse_outline


def collapse_note(data: VelocityData) -> str | None:
    """The legend's sentence on the collapsed axis (None when nothing was collapsed)."""
    s, col = data.samples, data.collapsed
    if s is None or col is None or col.points.shape[0] == len(s):
        return None
    per = len(s) / col.points.shape[0]
    return (
        f"{data.plane.third_name} collapsed: each point shows\nthe best of its {per:.0f} samples"
        if math.isclose(per, round(per))
        else f"{data.plane.third_name} collapsed: each point shows\nthe best of its samples"
    )


def draw_overview(ax: Axes, data: VelocityData, shown: Limits) -> dict[str, Any]:
    """A small map of Vs with the zoomed panel's extent (gids ``overview-*``)."""
    out: dict[str, Any] = {}
    if data.space is None:
        return out
    sp = data.space
    ax.add_patch(Polygon(sp.polygon, closed=True, fc="#f1f3f5", ec="black", lw=1.0))
    if sp.ellipse is not None and data.plane.view == "vx-vy":
        e = ellipse_outline(*sp.ellipse)
        (out["overview-ellipse"],) = ax.plot(
            np.append(e[:, 0], e[0, 0]),
            np.append(e[:, 1], e[0, 1]),
            color=ELLIPSE,
            lw=1.2,
            gid="overview-ellipse",
            label="the two half-ellipses (fig. 5.11)",
        )
    if data.window is not None:
        x0, x1, y0, y1 = data.window.box
        ax.add_patch(Rectangle((x0, y0), x1 - x0, y1 - y0, fill=False, ls="--", lw=1.0, ec=WINDOW))
    (x0, x1), (y0, y1) = shown
    out["overview-zoom"] = ax.add_patch(
        Rectangle(
            (x0, y0),
            x1 - x0,
            y1 - y0,
            fill=False,
            lw=1.2,
            ec=CHOSEN,
            gid="overview-zoom",
        )
    )
    c = data.command
    ax.plot([c[0]], [c[1]], marker="*", color=CHOSEN, ms=8, mec="black", mew=0.5)
    b = bounds([sp.polygon, np.array([[x0, y0], [x1, y1]])])
    pad = 0.06 * max(b[1] - b[0], b[3] - b[2])
    ax.set_xlim(b[0] - pad, b[1] + pad)
    ax.set_ylim(b[2] - pad, b[3] + pad)
    ax.tick_params(labelsize=8)
    ax.set_title("the panel within Vs", fontsize=9)
    return out


# Legend entries of single-point scatters and per-status scatters, at a fixed size.
_MARKS: dict[str, dict[str, Any]] = {
    "chosen": {"marker": "*", "color": CHOSEN, "mec": "black", "mew": 0.8, "ms": 13},
    "chosen-sample": {"marker": "o", "mfc": "none", "mec": CHOSEN, "mew": 1.8, "ms": 10},
    "recorded": {"marker": "D", "mfc": "none", "mec": RECORDED, "mew": 2.0, "ms": 8},
    "measured": {"marker": "+", "color": "black", "mew": 1.8, "ms": 11},
    "local-goal": {"marker": "X", "color": RECORDED, "mec": "white", "ms": 10},
}
for _st, (_, _m, _c, _k) in STATUS_STYLE.items():
    _MARKS[f"samples-{_st.name.lower()}"] = {
        "marker": _m,
        "color": _c or "#21918c",
        "mec": "#343a40" if _c is None else _c,
        "mew": 0.4,
        "ms": 9 * _k,
    }


# Legend entries of line collections drawn too faint or thin to read at legend size.
_LINES: dict[str, dict[str, Any]] = {
    "rollouts-collision": {"color": "#fa5252", "lw": 1.5, "alpha": 0.6},
    "rollouts-kept": {"color": "#21918c", "lw": 1.5},
}


def legend_handles(drawn: dict[str, Any]) -> list[Any]:
    """The labelled artists of a panel, in drawing order, for the legend (markers at a fixed
    size, whatever their size in the panel)."""
    out: list[Any] = []
    for artist in drawn.values():
        label = str(artist.get_label())
        if not label or label.startswith("_"):
            continue
        gid = str(artist.get_gid())
        style = _MARKS.get(gid)
        if style is not None:
            out.append(Line2D([], [], ls="none", label=label, **style))
        elif gid in _LINES:
            out.append(Line2D([], [], label=label, **_LINES[gid]))
        else:
            out.append(artist)
    return out


def note_handle(text: str) -> Line2D:
    """An empty legend entry carrying ``text``."""
    return Line2D([], [], ls="none", label=text)
