"""The velocity sets of one tick, as the design chapter draws them (section 5.1.2).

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
  outside ``Va``.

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
from dwatune.planners._tp_candidates import parse_y_vels
from dwatune.planners.params import DWAParams, EBandParams, RevisitedParams, TrajectoryParams
from dwatune.types import F64, SampleSet, SampleStatus

VIEWS = ("vx-vy", "vx-omega")

#: Which sample went furthest through a planner, worst first: the best of a plane point is the
#: one with the highest rank (the cheapest among the kept).
STATUS_RANK: dict[SampleStatus, int] = {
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


def view_problem(params: Any, view: str) -> str | None:
    """Return why ``params``' planner cannot be shown in ``view`` (None: it can)."""
    if view != "vx-vy":
        return None
    ns = getattr(type(params), "NAMESPACE", "")
    if isinstance(params, TrajectoryParams) and not params.holonomic_robot:
        return f"{ns}.holonomic_robot is false, so TrajectoryPlanner samples no vy"
    if isinstance(params, DWAParams) and params.max_vel_y == 0.0 and params.min_vel_y == 0.0:
        return f"{ns}.max_vel_y = min_vel_y = 0 (a differential robot), so every sample has vy 0"
    if isinstance(params, RevisitedParams) and params.max_vel_y == 0.0 and not params.min_vel_y:
        return f"{ns}.max_vel_y is 0 (a differential robot), so every sample has vy 0"
    if isinstance(params, EBandParams) and params.differential_drive:
        return f"{ns}.differential_drive is true, so eband commands no vy"
    return None


def default_view(params: Any) -> str:
    """``vx-vy`` where the planner searches vy (dwa and revisited-dwa with lateral limits, eband
    holonomic), else ``vx-omega`` (TrajectoryPlanner, even holonomic, samples a (vx, ω) grid
    and tries vy only at a few fixed values)."""
    lateral = (DWAParams, RevisitedParams, EBandParams)
    if not isinstance(params, lateral) or view_problem(params, "vx-vy") is not None:
        return "vx-omega"
    if isinstance(params, (DWAParams, RevisitedParams)) and params.vy_samples <= 1:
        return "vx-omega"
    return "vx-vy"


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


@dataclass(frozen=True, slots=True)
class SearchSpace:
    """``Vs`` in a plane.

    ``polygon`` is its convex outline; ``box`` the configured rectangle ``(x0, x1, y0, y1)``;
    ``ellipse`` revisited-dwa's semi-axes (forward, backward, lateral), drawn in ``vx-vy`` only;
    ``max_speed`` the translational speed limit (a circle in ``vx-vy``); ``min_speed`` and
    ``slow_box`` what dwa_local_planner removes as too slow: inside the ``min_speed`` circle
    when also ``|ω| < min_vel_theta``; in ``vx-omega`` the box ``|vx| < a and |ω| < b``.
    """

    polygon: F64
    box: tuple[float, float, float, float]
    ellipse: tuple[float, float, float] | None = None
    max_speed: float | None = None
    min_speed: float | None = None
    slow_box: tuple[float, float] | None = None
    note: str = ""
    min_label: str = "min_vel_trans (too slow inside\nif |ω| < min_vel_theta too)"


def _space(
    box: tuple[float, float, float, float],
    cut: F64 | None = None,
    **extra: Any,
) -> SearchSpace:
    poly = rectangle(*box)
    if cut is not None:
        poly = clip_convex(poly, cut)
    return SearchSpace(polygon=poly, box=box, **extra)


def search_space(
    params: Any, pl: Plane, extras: dict[str, Any] | None = None
) -> SearchSpace | None:
    """Return ``Vs`` of a built-in planner's ``params`` in plane ``pl`` (None: unknown planner).

    ``extras`` is the decision's: revisited-dwa's ``limits`` give the ellipse's semi-axes of the
    tick (the backward one widens while escaping).
    """
    vy_plane = pl.view == "vx-vy"
    p = params
    if isinstance(p, RevisitedParams):
        lo_y = -p.max_vel_y if p.min_vel_y is None else p.min_vel_y
        if not vy_plane:
            return _space((p.min_vel_x, p.max_vel_x, p.min_vel_theta, p.max_vel_theta))
        box = (p.min_vel_x, p.max_vel_x, lo_y, p.max_vel_y)
        if p.admissible_set != "ellipse":
            return _space(box, note="admissible_set rectangle")
        axes = (p.max_vel_x, abs(p.min_vel_x), p.max_vel_y)
        limits = (extras or {}).get("limits")
        if isinstance(limits, dict) and len(limits.get("axes", ())) == 3:
            axes = tuple(float(a) for a in limits["axes"])  # type: ignore[assignment]
        return _space(box, ellipse_outline(*axes), ellipse=axes)
    if isinstance(p, TrajectoryParams):
        if not vy_plane:
            return _space((p.min_vel_x, p.max_vel_x, p.min_vel_theta, p.max_vel_theta))
        ys = [*parse_y_vels(p.y_vels), -0.1, 0.1]
        note = "vy only at y_vels (strafing) and ±0.1 (holonomic samples)"
        return _space((p.min_vel_x, p.max_vel_x, min(ys), max(ys)), note=note)
    if isinstance(p, DWAParams):
        top = p.max_vel_trans if p.max_vel_trans >= 0.0 else None
        slow = p.min_vel_trans >= 0.0 and p.min_vel_theta >= 0.0
        if vy_plane:
            box = (p.min_vel_x, p.max_vel_x, p.min_vel_y, p.max_vel_y)
            cut = None if top is None else circle_outline(top)
            return _space(box, cut, max_speed=top, min_speed=p.min_vel_trans if slow else None)
        x0, x1 = p.min_vel_x, p.max_vel_x
        if top is not None:
            x0, x1 = max(x0, -top), min(x1, top)
        box = (x0, x1, -p.max_vel_theta, p.max_vel_theta)
        slow_box = (p.min_vel_trans, p.min_vel_theta) if slow else None
        return _space(box, max_speed=top, slow_box=slow_box, note="the slice vy = 0")
    if isinstance(p, EBandParams):
        v = p.max_vel_lin
        if vy_plane:
            low = "min_vel_lin (slower commands\nare scaled up to it)"
            return _space(
                (-v, v, -v, v),
                circle_outline(v),
                max_speed=v,
                min_speed=p.min_vel_lin,
                min_label=low,
            )
        return _space((-v, v, -p.max_vel_th, p.max_vel_th), max_speed=v)
    return None


@dataclass(frozen=True, slots=True)
class DynamicWindow:
    """``Vd`` in a plane: ``(x0, x1, y0, y1)`` around the measured velocity over ``horizon`` s."""

    box: tuple[float, float, float, float]
    horizon: float
    horizon_name: str


def accelerations(params: Any) -> tuple[float, float, float] | None:
    """The planner's acceleration limits (x, y, θ), used as its braking accelerations."""
    if isinstance(params, (TrajectoryParams, DWAParams, RevisitedParams)):
        return (params.acc_lim_x, params.acc_lim_y, params.acc_lim_theta)
    return None


def _horizon(params: Any, sim_period: float) -> tuple[float, str] | None:
    if isinstance(params, RevisitedParams):
        return sim_period, "h"
    if isinstance(params, TrajectoryParams):
        return (sim_period, "h") if params.dwa else (params.sim_time, "sim_time")
    if isinstance(params, DWAParams):
        return (sim_period, "h") if params.use_dwa else (params.sim_time, "sim_time")
    return None


def dynamic_window(
    params: Any, sim_period: float, velocity: F64, pl: Plane
) -> DynamicWindow | None:
    """Return ``Vd`` of a sampling planner (None for eband and unknown planners)."""
    acc, horizon = accelerations(params), _horizon(params, sim_period)
    if acc is None or horizon is None:
        return None
    t, name = horizon
    (i, j), v = pl.axes, velocity
    reach = (acc[i] * t, acc[j] * t)
    box = (v[i] - reach[0], v[i] + reach[0], v[j] - reach[1], v[j] + reach[1])
    return DynamicWindow(tuple(float(b) for b in box), t, name)  # type: ignore[arg-type]


def reachable(space: SearchSpace | None, window: DynamicWindow | None) -> F64:
    """The convex polygon ``Vs ∩ Vd`` ((0, 2) when either is unknown or they do not meet)."""
    if space is None or window is None or space.polygon.shape[0] < 3:
        return np.zeros((0, 2))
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
