"""The elastic band of eband_local_planner: bubbles, refinement and force optimisation.

A bubble is ``(x, y, th, r)``: a robot pose and the free radius around it read from the costmap
(planners.md section 5). The robot is taken as a circle, so a bubble's radius ignores ``th``.
Bands are plain lists of bubbles; every operation that can fail works on a copy and returns
None (or False), leaving its input as the original leaves its member band.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from dwatune.planners.eband.params import EBandParams
from dwatune.types import Cost, Costmap

Bubble = tuple[float, float, float, float]
Force = tuple[float, float, float]

_TWO_PI = 2.0 * math.pi


def normalize_angle(angle: float) -> float:
    """Return ``angle`` in (-pi, pi], as ROS ``angles::normalize_angle`` does."""
    a = math.fmod(math.fmod(angle, _TWO_PI) + _TWO_PI, _TWO_PI)
    return a - _TWO_PI if a > math.pi else a


def radius_from_cost(cost: int, weight: float) -> float:
    """Return the bubble radius at a cell of ``cost``: 0 for 253/254, else ``-ln(c / 252) / w``.

    Free (0) and unknown (255) cells count as cost 1; a 252 cell gives 0 as well (ln 1).
    """
    if cost in (Cost.LETHAL, Cost.INSCRIBED):
        return 0.0
    c = 1 if cost in (Cost.FREE, Cost.UNKNOWN) else cost
    return -math.log(c / 252.0) / weight


class CostField:
    """Cost and bubble-radius look-ups on one costmap (off the map: cost 1)."""

    __slots__ = ("_data", "_ox", "_oy", "_res", "_sx", "_sy", "_weight")

    def __init__(self, costmap: Costmap, weight: float) -> None:
        self._data = np.ascontiguousarray(costmap.data).tobytes()
        self._ox = costmap.origin_x
        self._oy = costmap.origin_y
        self._res = costmap.resolution
        self._sx = costmap.size_x
        self._sy = costmap.size_y
        self._weight = weight

    def cost(self, x: float, y: float) -> int:
        """Return the cost of the cell holding ``(x, y)`` (costmap_2d worldToMap), 1 off the map.

        A non-finite coordinate counts as off the map (the original's cast is undefined there).
        """
        if not (x >= self._ox and y >= self._oy) or math.isinf(x) or math.isinf(y):
            return 1
        mx = int((x - self._ox) / self._res)
        my = int((y - self._oy) / self._res)
        if mx >= self._sx or my >= self._sy:
            return 1
        return self._data[my * self._sx + mx]

    def radius(self, x: float, y: float) -> float:
        """Return the bubble radius at ``(x, y)``."""
        return radius_from_cost(self.cost(x, y), self._weight)


@dataclass(frozen=True, slots=True)
class BandSettings:
    """The band's parameters, with ``robot_radius`` the circumscribed radius R_c."""

    overlap: float
    tiny_distance: float
    tiny_expansion: float
    internal_gain: float
    external_gain: float
    iterations: int
    max_depth: int
    overshoot: float
    significant_force: float
    robot_radius: float
    exact_force_norm: bool = False

    @classmethod
    def from_params(cls, p: EBandParams, robot_radius: float) -> BandSettings:
        """Return the settings named by ``p`` for a robot of circumscribed ``robot_radius``."""
        return cls(
            overlap=p.eband_min_relative_overlap,
            tiny_distance=p.eband_tiny_bubble_distance,
            tiny_expansion=p.eband_tiny_bubble_expansion,
            internal_gain=p.eband_internal_force_gain,
            external_gain=p.eband_external_force_gain,
            iterations=p.num_iterations_eband_optimization,
            max_depth=p.eband_equilibrium_approx_max_recursion_depth,
            overshoot=p.eband_equilibrium_relative_overshoot,
            significant_force=p.eband_significant_force_lower_bound,
            robot_radius=robot_radius,
            exact_force_norm=p.fix_force_norm,
        )


def distance(a: Bubble, b: Bubble) -> float:
    """Return the distance between two bubble centres (orientation ignored, as the original)."""
    dx = b[0] - a[0]
    dy = b[1] - a[1]
    return math.sqrt(dx * dx + dy * dy)


class ElasticBand:
    """Band operations on one costmap: building, refining, connecting and optimising."""

    def __init__(self, field: CostField, settings: BandSettings) -> None:
        self.field = field
        self.s = settings

    # --- bubbles -------------------------------------------------------------------------

    def bubble(self, x: float, y: float, th: float) -> Bubble:
        """Return the bubble at pose ``(x, y, th)``."""
        return (x, y, th, self.field.radius(x, y))

    def overlap(self, a: Bubble, b: Bubble) -> bool:
        """Return whether ``a`` and ``b`` overlap: ``|p_a - p_b| < rho (r_a + r_b)``."""
        return distance(a, b) < self.s.overlap * (a[3] + b[3])

    def from_frames(self, frames: Sequence[Sequence[float]]) -> list[Bubble] | None:
        """Return one bubble per frame ``(x, y, th)``, or None if any radius is <= 0."""
        band = []
        for f in frames:
            b = self.bubble(float(f[0]), float(f[1]), normalize_angle(float(f[2])))
            if b[3] <= 0.0:
                return None
            band.append(b)
        return band

    # --- refinement ----------------------------------------------------------------------

    def refine(self, band: Sequence[Bubble]) -> list[Bubble] | None:
        """Return ``band`` with gaps filled and redundant bubbles removed; None if it breaks."""
        if len(band) < 2:
            return None
        out = list(band)
        return out if self._remove_and_fill(out, 0, len(out) - 1) is not None else None

    def _remove_and_fill(self, band: list[Bubble], s: int, e: int) -> int | None:
        """Refine ``band[s..e]`` in place; return the end bubble's new index, None if broken."""
        if self.overlap(band[s], band[e]):
            if s + 1 < e:
                del band[s + 1 : e]
                return s + 1
            return e
        if s + 1 < e:
            mid = s + (e - s) // 2
            right = e - mid
            new_mid = self._remove_and_fill(band, s, mid)
            if new_mid is None:
                return None
            end = self._remove_and_fill(band, new_mid, new_mid + right)
            if end is None:
                return None
            if self.overlap(band[new_mid - 1], band[new_mid + 1]):
                del band[new_mid]
                end -= 1
            return end
        return self.fill_gap(band, s, e)

    def interpolate(self, a: Bubble, b: Bubble) -> tuple[float, float, float]:
        """Return the pose halfway between two bubbles (heading halfway along the short arc)."""
        th = normalize_angle(a[2] + normalize_angle(b[2] - a[2]) / 2.0)
        return (b[0] + a[0]) / 2.0, (b[1] + a[1]) / 2.0, th

    def fill_gap(self, band: list[Bubble], s: int, e: int) -> int | None:
        """Insert midpoint bubbles between ``band[s]`` and ``band[e]`` until all overlap.

        Returns the end bubble's new index, or None when a new bubble's radius is at or below
        the tiny expansion (the band is broken).
        """
        mid = self.bubble(*self.interpolate(band[s], band[e]))
        if mid[3] <= self.s.tiny_expansion:
            return None
        band.insert(e, mid)
        t = e
        end = t + 1
        if not self.overlap(band[s], band[t]):
            new_t = self.fill_gap(band, s, t)
            if new_t is None:
                return None
            t = new_t
            end = t + 1
        if not self.overlap(band[t], band[end]):
            new_end = self.fill_gap(band, t, end)
            if new_end is None:
                return None
            end = new_end
        return end

    # --- connecting ----------------------------------------------------------------------

    def set_plan(self, frames: Sequence[Sequence[float]]) -> list[Bubble] | None:
        """Return the refined band of a plan (at least 2 frames), or None."""
        if len(frames) < 2:
            return None
        band = self.from_frames(frames)
        return None if band is None else self.refine(band)

    def connect_front(self, band: Sequence[Bubble], pose: Sequence[float]) -> list[Bubble] | None:
        """Return ``band`` with the robot ``pose`` as its first bubble, or None.

        The robot bubble joins the last bubble it overlaps (dropping those before), else the gap
        to the old first bubble is filled.
        """
        new = self.from_frames([pose])
        if new is None or not band:
            return None
        robot = new[0]
        for i in range(len(band) - 1, -1, -1):
            if self.overlap(robot, band[i]):
                return [robot, *band[i:]]
        out = [robot, *band]
        return out if self.fill_gap(out, 0, 1) is not None else None

    def append_back(
        self, band: Sequence[Bubble], frames: Sequence[Sequence[float]]
    ) -> list[Bubble] | None:
        """Return ``band`` extended by ``frames``, or None.

        The first new bubble joins the first bubble (but the last) it overlaps, dropping those
        after; else the gap from the old last bubble is filled.
        """
        new = self.from_frames(frames)
        if new is None or not new or not band:
            return None
        for i in range(len(band) - 1):
            if self.overlap(new[0], band[i]):
                return [*band[: i + 1], *new]
        out = [*band, *new]
        return out if self.fill_gap(out, len(band) - 1, len(band)) is not None else None

    # --- optimisation --------------------------------------------------------------------

    def optimize(self, band: list[Bubble]) -> bool:
        """Optimise ``band`` in place; False when it is broken.

        Radii are recomputed first, in place (a radius of 0 stops there, as in the original,
        keeping the radii updated so far); then the band is refined and ``iterations`` rounds of
        (forces, refine) run on a copy that replaces ``band`` only if every round succeeds.
        """
        for k, b in enumerate(band):
            r = self.field.radius(b[0], b[1])
            if r == 0.0:
                return False
            band[k] = (b[0], b[1], b[2], r)
        refined = self.refine(band)
        if refined is None:
            return False
        band[:] = refined
        work = list(refined)
        for _ in range(self.s.iterations):
            self.modify(work)
            nxt = self.refine(work)
            if nxt is None:
                return False
            work = nxt
        band[:] = work
        return True

    def modify(self, band: list[Bubble]) -> None:
        """Move every inner bubble once by its force: 1 .. n-2, then n-2 back down to 1."""
        i = 1
        forward = True
        while 0 < i < len(band) - 1:
            self.apply_force(i, band, self.force_at(i, band, band[i]))
            if forward:
                i += 1
                if i == len(band) - 1:
                    forward = False
                    i -= 1
            else:
                i -= 1

    def internal_force(self, i: int, band: Sequence[Bubble], cur: Bubble) -> Force:
        """Return k_int (u- + u+): unit vectors from ``cur`` to its neighbours ``i -+ 1``.

        The angular part is the heading difference times R_c over the planar distance; a
        distance at or below the tiny distance counts as 1e6.
        """
        k = self.s.internal_gain
        rc = self.s.robot_radius
        a = band[i - 1]
        b = band[i + 1]
        d1 = distance(cur, a)
        d2 = distance(cur, b)
        if d1 <= self.s.tiny_distance:
            d1 = 1000000.0
        if d2 <= self.s.tiny_distance:
            d2 = 1000000.0
        t1 = normalize_angle(a[2] - cur[2]) * rc
        t2 = normalize_angle(b[2] - cur[2]) * rc
        return (
            k * ((a[0] - cur[0]) / d1 + (b[0] - cur[0]) / d2),
            k * ((a[1] - cur[1]) / d1 + (b[1] - cur[1]) / d2),
            k * (t1 / d1 + t2 / d2),
        )

    def external_force(self, cur: Bubble) -> Force:
        """Return k_ext times the central difference of the radius at ``+-r`` in x and y.

        The torque is always 0: the original samples one and the same point twice for it.
        """
        x, y, _, r = cur
        k = self.s.external_gain
        denom = 2.0 * self.s.tiny_expansion if r <= self.s.tiny_expansion else 2.0 * r
        ex = x + r
        d1 = self.field.radius(ex, y)
        d2 = self.field.radius(ex - 2.0 * r, y)
        fx = -k * (d2 - d1) / denom
        ey = y + r
        d1 = self.field.radius(x, ey)
        d2 = self.field.radius(x, ey - 2.0 * r)
        fy = -k * (d2 - d1) / denom
        return fx, fy, 0.0

    def suppress_tangential(self, i: int, band: Sequence[Bubble], f: Force) -> Force:
        """Return ``f`` minus its part along D = p(i-1) - p(i+1) (angle scaled by R_c).

        Coinciding neighbours (|D| = 0, a division by zero in the original) leave ``f`` as is.
        """
        a = band[i + 1]
        b = band[i - 1]
        dx = b[0] - a[0]
        dy = b[1] - a[1]
        dt = normalize_angle(b[2] - a[2]) * self.s.robot_radius
        fd = f[0] * dx + f[1] * dy + f[2] * dt
        dd = dx * dx + dy * dy + dt * dt
        if dd == 0.0:
            return f
        return f[0] - fd / dd * dx, f[1] - fd / dd * dy, f[2] - fd / dd * dt

    def force_at(self, i: int, band: Sequence[Bubble], cur: Bubble) -> Force:
        """Return the total force on ``cur`` standing in for bubble ``i``, tangent removed."""
        fi = self.internal_force(i, band, cur)
        fe = self.external_force(cur)
        return self.suppress_tangential(i, band, (fi[0] + fe[0], fi[1] + fe[1], fi[2] + fe[2]))

    def old_force_norm(self, f: Force) -> float:
        """|F| of the force before a step: sqrt(Fx^2 + Fx^2 + tau^2) in the original (its bug)."""
        second = f[1] if self.s.exact_force_norm else f[0]
        return math.sqrt(f[0] * f[0] + second * second + f[2] * f[2])

    def _overshoots(self, new: Force, old: Force) -> bool | None:
        """None without a zero crossing, else whether the new force is still significant."""
        if new[0] * old[0] + new[1] * old[1] + new[2] * old[2] >= 0.0:
            return None
        abs_new = math.sqrt(new[0] * new[0] + new[1] * new[1] + new[2] * new[2])
        return abs_new > self.s.overshoot * self.old_force_norm(old) and (
            abs_new > self.s.significant_force
        )

    def apply_force(self, i: int, band: list[Bubble], f: Force) -> None:
        """Move bubble ``i`` by r_i F when the moved bubble is valid and still connected.

        A moved radius at or below the tiny expansion keeps the old bubble; on an overshoot
        (force reversing, still significant) the step is bisected (:meth:`_equilibrium`).
        """
        cur = band[i]
        r = cur[3]
        jump = (r * f[0], r * f[1], normalize_angle(r / self.s.robot_radius * f[2]))
        x = cur[0] + jump[0]
        y = cur[1] + jump[1]
        new = self.bubble(x, y, normalize_angle(cur[2] + jump[2]))
        if new[3] <= self.s.tiny_expansion:
            return
        new_force = self.force_at(i, band, new)
        if self._overshoots(new_force, f):
            half = (0.5 * jump[0], 0.5 * jump[1], 0.5 * jump[2])
            better = self._equilibrium(i, band, cur, f, half, 0)
            if better is not None:
                new = better
        for left in (i - 1, i):
            trial = list(band)
            trial[i] = new
            if not self.overlap(trial[left], trial[left + 1]) and (
                self.fill_gap(trial, left, left + 1) is None
            ):
                return
        band[i] = new

    def _equilibrium(
        self, i: int, band: Sequence[Bubble], cur: Bubble, cur_force: Force, step: Force, depth: int
    ) -> Bubble | None:
        """Bisect toward the force's zero: step from ``cur``, halving (reversing on a crossing).

        Returns the deepest valid bubble reached, or None when the first step is invalid (its
        radius is 0). Stops below ``max_depth`` levels.
        """
        x = cur[0] + step[0]
        y = cur[1] + step[1]
        new = self.bubble(x, y, normalize_angle(cur[2] + step[2]))
        if new[3] == 0.0:
            return None
        new_force = self.force_at(i, band, new)
        if depth >= self.s.max_depth:
            return new
        crossing = self._overshoots(new_force, cur_force)
        if crossing is None:
            nxt = (0.5 * step[0], 0.5 * step[1], 0.5 * step[2])
        elif crossing:
            nxt = (-0.5 * step[0], -0.5 * step[1], -0.5 * step[2])
        else:
            return new
        deeper = self._equilibrium(i, band, new, new_force, nxt, depth + 1)
        return new if deeper is None else deeper
