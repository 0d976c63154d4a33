"""The velocity sets of one tick, as the design chapter draws them (section 5.1.2), from the
planner's own :class:`~dwatune.planners.description.WindowDescription`.

In a plane of velocity space (``vx-vy`` or ``vx-omega``):

- ``Vs``, the search space: the configured limits (a rectangle, cut by the translational speed
  circle of dwa_local_planner and eband, and by revisited-dwa's two half-ellipses);
- ``Vd``, the dynamic window (equation 5.1.8): the measured velocity plus or minus the
  acceleration limits times the planner's horizon (one control period ``h`` for the DWA modes,
  ``sim_time`` for TrajectoryPlanner and DWAPlanner without them);
- ``Va``, the admissible velocities (equation 5.1.7), per sample in
  :mod:`dwatune.plots.admissible`: the robot can brake to a stop before the nearest obstacle
  along the sample's own rollout;
- ``Vr = Vs ∩ Vd ∩ Va`` (equation 5.1.9): the convex polygon ``Vs ∩ Vd`` less the samples
  outside ``Va``. Where the planner sampled another box this tick (revisited-dwa and
  TrajectoryPlanner limit vx near the goal; an escape halves the limits), ``Vs`` cut to that
  box stands for ``Vs ∩ Vd``: the figure shows what was searched.

Samples of the third axis are collapsed onto plane points: each point's best sample (the one
that went furthest through the planner, the cheapest among the kept) is the one it shows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from dwatune.errors import UsageError
from dwatune.planners.description import VIEWS, WindowDescription
from dwatune.types import F64, SampleSet, SampleStatus

#: Which sample went furthest through a planner, worst first: the best of a plane point is the
#: one with the highest rank (the cheapest among the kept).
STATUS_RANK: dict[SampleStatus, int] = {
    SampleStatus.SKIPPED: -1,
    SampleStatus.TOO_SLOW: 0,
    SampleStatus.TOO_FAST: 1,
    SampleStatus.NO_MOTION: 2,
    SampleStatus.COLLISION: 3,
    SampleStatus.OFF_MAP: 4,
    SampleStatus.NO_PATH: 5,
    SampleStatus.OSCILLATION: 6,
    SampleStatus.RULE: 7,
    SampleStatus.KEPT: 8,
}

_CURVE_VERTICES = 180


@dataclass(frozen=True, slots=True)
class Plane:
    """A plane of velocity space: which components of (vx, vy, omega) it shows."""

    view: str
    axes: tuple[int, int]
    third: int

    @property
    def labels(self) -> tuple[str, str]:
        """Axis labels with units."""
        names = ("vx [m/s]", "vy [m/s]", "ω [rad/s]")
        return names[self.axes[0]], names[self.axes[1]]

    @property
    def third_name(self) -> str:
        """The collapsed axis' name."""
        return ("vx", "vy", "ω")[self.third]

    def project(self, v: F64) -> F64:
        """Return the plane coordinates of velocities ``v`` ((3,) or (N, 3))."""
        return np.asarray(v, dtype=np.float64)[..., list(self.axes)]


def plane(view: str) -> Plane:
    """Return the plane of ``view`` (``vx-vy`` or ``vx-omega``); UsageError otherwise."""
    if view == "vx-vy":
        return Plane(view, (0, 1), 2)
    if view == "vx-omega":
        return Plane(view, (0, 2), 1)
    msg = f"--view {view!r}: expected one of {', '.join(VIEWS)}"
    raise UsageError(msg)


def view_problem(desc: WindowDescription | None, view: str) -> str | None:
    """Return why the described planner cannot be shown in ``view`` (None: it can)."""
    if view != "vx-vy" or desc is None:
        return None
    return desc.no_vy


def default_view(desc: WindowDescription | None) -> str:
    """The plane the planner samples in (its description's ``view``); ``vx-omega`` for a
    planner that does not describe itself."""
    return "vx-omega" if desc is None else desc.view


# -- geometry ---------------------------------------------------------------------------------


def rectangle(x0: float, x1: float, y0: float, y1: float) -> F64:
    """The rectangle's corners (4, 2), counter-clockwise."""
    return np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1]], dtype=np.float64)


def ellipse_outline(forward: float, backward: float, lateral: float) -> F64:
    """Two half-ellipses joined on the vy axis: semi-axes ``forward`` for vx >= 0,
    ``backward`` for vx < 0, ``lateral`` along vy (counter-clockwise, (K, 2))."""
    t = np.linspace(-0.5 * math.pi, 1.5 * math.pi, _CURVE_VERTICES, endpoint=False)
    c, s = np.cos(t), np.sin(t)
    return np.stack([np.where(c >= 0.0, forward, backward) * c, lateral * s], axis=1)


def circle_outline(radius: float) -> F64:
    """A circle of ``radius`` about the origin (counter-clockwise, (K, 2))."""
    t = np.linspace(0.0, 2.0 * math.pi, _CURVE_VERTICES, endpoint=False)
    return radius * np.stack([np.cos(t), np.sin(t)], axis=1)


def clip_convex(subject: F64, clip: F64) -> F64:
    """Return ``subject`` (a polygon (K, 2)) cut to the convex counter-clockwise ``clip``
    polygon (Sutherland-Hodgman); (0, 2) when they do not overlap."""
    out: list[tuple[float, float]] = [(float(x), float(y)) for x, y in subject]
    for i in range(clip.shape[0]):
        ax_, ay_ = float(clip[i, 0]), float(clip[i, 1])
        ex = float(clip[(i + 1) % clip.shape[0], 0]) - ax_
        ey = float(clip[(i + 1) % clip.shape[0], 1]) - ay_
        pts, out = out, []
        for j, (cx, cy) in enumerate(pts):
            px, py = pts[j - 1]
            # > 0 left of the edge (inside a counter-clockwise polygon)
            sc = ex * (cy - ay_) - ey * (cx - ax_)
            sp = ex * (py - ay_) - ey * (px - ax_)
            if (sc >= 0.0) != (sp >= 0.0):
                t = sp / (sp - sc)
                out.append((px + t * (cx - px), py + t * (cy - py)))
            if sc >= 0.0:
                out.append((cx, cy))
        if not out:
            return np.zeros((0, 2))
    return np.asarray(out, dtype=np.float64).reshape(-1, 2)


# -- Vs and Vd --------------------------------------------------------------------------------


Box = tuple[float, float, float, float]

#: How far (m/s, rad/s) a planner's sampled bounds may sit from ``Vs ∩ Vd`` and still be the
#: same set: the planners round the measured velocity to float32.
SAME = 1e-6


@dataclass(frozen=True, slots=True)
class SearchSpace:
    """``Vs`` in a plane.

    ``polygon`` is its convex outline; ``box`` the configured rectangle ``(x0, x1, y0, y1)``;
    ``ellipse`` revisited-dwa's semi-axes (forward, backward, lateral), drawn in ``vx-vy`` only;
    ``min_speed`` and ``slow_box`` what is too slow: inside the ``min_speed`` circle (vx-vy,
    legend ``min_label``); the box ``|vx| < a and |ω| < b`` (vx-omega, legend ``slow_label``).
    """

    polygon: F64
    box: Box
    ellipse: tuple[float, float, float] | None = None
    min_speed: float | None = None
    slow_box: tuple[float, float] | None = None
    min_label: str = ""
    slow_label: str = ""


def _space(box: Box, cut: F64 | None = None, **extra: Any) -> SearchSpace:
    poly = rectangle(*box)
    if cut is not None:
        poly = clip_convex(poly, cut)
    return SearchSpace(polygon=poly, box=box, **extra)


def search_space(desc: WindowDescription | None, pl: Plane) -> SearchSpace | None:
    """Return ``Vs`` of the described planner in plane ``pl`` (None: not described)."""
    if desc is None:
        return None
    sp, slow = desc.space, desc.space.slow
    if pl.view == "vx-vy":
        box = (sp.lo[0], sp.hi[0], sp.lo[1], sp.hi[1])
        cut = None
        if sp.ellipse is not None:
            cut = ellipse_outline(*sp.ellipse)
        elif sp.max_speed is not None:
            cut = circle_outline(sp.max_speed)
        if slow is None:
            return _space(box, cut, ellipse=sp.ellipse)
        return _space(box, cut, ellipse=sp.ellipse, min_speed=slow.speed, min_label=slow.label)
    x0, x1 = sp.lo[0], sp.hi[0]
    if sp.max_speed is not None:
        x0, x1 = max(x0, -sp.max_speed), min(x1, sp.max_speed)
    box = (x0, x1, sp.lo[2], sp.hi[2])
    if slow is None or slow.omega is None:
        return _space(box)
    return _space(box, slow_box=(slow.speed, slow.omega), slow_label=slow.box_label)


@dataclass(frozen=True, slots=True)
class PlaneWindow:
    """``Vd`` in a plane: ``box`` ``(x0, x1, y0, y1)`` around the measured velocity over
    ``horizon`` s; ``sampled`` the box the planner really sampled when that is not
    ``Vs ∩ Vd`` (a goal clamp, an escape, a reversed window; None: it is), ``note`` why."""

    box: Box
    horizon: float
    horizon_name: str
    sampled: Box | None = None
    note: str = ""


def _meet(a: Box, b: Box) -> Box:
    return (max(a[0], b[0]), min(a[1], b[1]), max(a[2], b[2]), min(a[3], b[3]))


def _same(a: Box, b: Box) -> bool:
    return all(abs(u - v) <= SAME for u, v in zip(a, b, strict=True))


def dynamic_window(desc: WindowDescription | None, pl: Plane) -> PlaneWindow | None:
    """Return ``Vd`` of the described tick in plane ``pl`` (None without a window)."""
    win = None if desc is None else desc.window
    if desc is None or win is None:
        return None
    x0, x1, y0, y1 = win.box(pl.axes)
    box = (float(x0), float(x1), float(y0), float(y1))
    sampled = win.sampled_box(pl.axes)
    i, j = pl.axes
    lo, hi = desc.space.lo, desc.space.hi
    if sampled is not None and _same(sampled, _meet(box, (lo[i], hi[i], lo[j], hi[j]))):
        sampled = None
    return PlaneWindow(box, win.horizon, win.horizon_name, sampled, win.sampled_note)


def reachable(space: SearchSpace | None, window: PlaneWindow | None) -> F64:
    """The convex polygon the planner searched: ``Vs ∩ Vd``, or ``Vs`` cut to the box it
    really sampled where that differs ((0, 2) when unknown or empty)."""
    if space is None or window is None or space.polygon.shape[0] < 3:
        return np.zeros((0, 2))
    if window.sampled is not None:
        return clip_convex(space.polygon, rectangle(*window.sampled))
    return clip_convex(space.polygon, rectangle(*window.box))


# -- the third axis ---------------------------------------------------------------------------


@dataclass(frozen=True, slots=True)
class Collapsed:
    """Samples on plane points: sample ``i`` sits at ``points[point[i]]``; ``best[m]`` is the
    sample point ``m`` shows; ``order`` lists samples worst first (draw in it: the best of each
    point ends on top); ``half`` (M, 2) is each point's cell half-size."""

    xy: F64
    point: NDArray[np.intp]
    points: F64
    best: NDArray[np.intp]
    order: NDArray[np.intp]
    half: F64


def _step(values: F64) -> float:
    u = np.unique(np.round(values, 9))
    if u.size < 2:
        return math.nan
    return float(np.median(np.diff(u)))


def collapse(samples: SampleSet, pl: Plane) -> Collapsed:
    """Group the samples by their plane point and rank them (see :class:`Collapsed`)."""
    vel = np.stack([samples.vx, samples.vy, samples.omega], axis=1)
    xy = pl.project(vel).reshape(-1, 2)
    keys = np.round(xy, 9)
    points, point = np.unique(keys, axis=0, return_inverse=True)
    point = point.reshape(-1)
    rank = np.array([STATUS_RANK[SampleStatus(int(s))] for s in samples.status], dtype=np.int64)
    cost = np.where(np.isfinite(samples.total), samples.total, np.inf)
    # Worst first: lower rank, then higher cost; the best is last.
    order = np.lexsort((-cost, rank)).astype(np.intp)
    best = np.zeros(points.shape[0], dtype=np.intp)
    best[point[order]] = order
    span = np.ptp(points, axis=0) if points.shape[0] else np.zeros(2)
    fallback = [float(s) / 20.0 if s > 0 else 0.01 for s in span]
    hx = _step(points[:, 0]) if points.shape[0] else math.nan
    half = np.empty(points.shape)
    half[:, 0] = 0.5 * (hx if math.isfinite(hx) else fallback[0])
    global_y = _step(points[:, 1]) if points.shape[0] else math.nan
    for x in np.unique(points[:, 0]):
        col = points[:, 0] == x
        hy = _step(points[col, 1])
        if not math.isfinite(hy):
            hy = global_y if math.isfinite(global_y) else fallback[1]
        half[col, 1] = 0.5 * hy
    return Collapsed(xy, point, np.asarray(points, dtype=np.float64), best, order, half)
