"""``Va``, the chapter's admissible velocities (equation 5.1.7), for every sample of a tick.

``Va = {(v, ω) | v <= sqrt(2 dist(v, ω) v_b) and ω <= sqrt(2 dist(v, ω) ω_b)}``: a velocity is
admissible when the robot can brake to a stop before the nearest obstacle on its trajectory.
dwatune measures ``dist`` along each sample's own rollout, per axis: the arc length for the
translation (m) and the heading change for the rotation (rad), up to the first pose whose
footprint outline covers a lethal cell (the same contact test as the replay's clearance). The
braking accelerations ``v_b``, ``ω_b`` are the planner's acceleration limits; the translation
brakes along its own direction at the largest deceleration the per-axis limits allow. A
collision-free rollout that ends before the braking distance is continued at the sample's
velocity, until it can meet nothing new (a zero limit never brakes: what it meets by then
decides); a sample without a rollout (removed by a limit) is unknown.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dwatune.costmap.clearance import ObstacleDistance, constant_velocity_rollout, outline_points
from dwatune.footprint import Footprint
from dwatune.types import F64, Cost, Costmap, SampleSet
from dwatune.velocity_sets import Collapsed

#: At most this many poses continue a rollout.
MAX_STEPS = 5000


@dataclass(frozen=True, slots=True)
class Admissibility:
    """Equation 5.1.7 per sample.

    ``dist`` (N, 2) is the distance travelled before the footprint first touches a lethal cell:
    metres along the path and radians of heading change (+inf: no obstacle within the braking
    distance; NaN: the sample has no rollout). ``brake`` (N, 2) is each axis' braking distance
    ``v^2 / (2 a)``. ``admissible`` is 1 (in Va), 0 (outside) or -1 (unknown: no rollout).
    """

    dist: F64
    brake: F64
    admissible: NDArray[np.int8]


def braking(vel: F64, acc: tuple[float, float, float]) -> F64:
    """Braking distances (N, 2) of velocities (N, 3): translation (m) and rotation (rad).

    The translation brakes along its own direction at the largest deceleration the per-axis
    limits allow; an axis that must brake with a zero limit never stops (+inf).
    """
    ax, ay, aw = acc
    speed = np.hypot(vel[:, 0], vel[:, 1])
    with np.errstate(divide="ignore", invalid="ignore"):
        ux, uy = np.abs(vel[:, 0]) / speed, np.abs(vel[:, 1]) / speed
        lim_x = np.where(ux > 0.0, ax / ux, np.inf)
        lim_y = np.where(uy > 0.0, ay / uy, np.inf)
        a_lin = np.where(speed > 0.0, np.minimum(lim_x, lim_y), np.inf)
        lin = np.where(speed > 0.0, speed * speed / (2.0 * a_lin), 0.0)
        w = np.abs(vel[:, 2])
        ang = np.where(w > 0.0, w * w / (2.0 * aw) if aw > 0.0 else np.inf, 0.0)
    return np.stack([lin, ang], axis=1)


class _Contact:
    """Which poses of one costmap put the footprint outline on a lethal cell."""

    def __init__(self, costmap: Costmap, footprint: Footprint) -> None:
        self.costmap = costmap
        self.lethal = costmap.data == Cost.LETHAL
        self.near = ObstacleDistance(costmap).metres
        self.outline = outline_points(footprint, costmap.resolution / 2.0)
        # cell centre to cell centre: the robot's and an outline point's cells add res/√2 each
        self.reach = footprint.circumscribed_radius + 1.5 * costmap.resolution

    def touches(self, poses: F64) -> NDArray[np.bool_]:
        """(T,) True where the outline at ``poses`` (T, 3) covers a lethal cell."""
        cm = self.costmap
        out = np.zeros(poses.shape[0], dtype=np.bool_)
        if not self.lethal.any() or poses.shape[0] == 0:
            return out
        cx = np.floor((poses[:, 0] - cm.origin_x) / cm.resolution).astype(np.intp)
        cy = np.floor((poses[:, 1] - cm.origin_y) / cm.resolution).astype(np.intp)
        on = (cx >= 0) & (cy >= 0) & (cx < cm.size_x) & (cy < cm.size_y)
        # Only poses within the circumscribed radius of an obstacle (or off the map) can touch.
        check = ~on
        check[on] = self.near[cy[on], cx[on]] <= self.reach
        idx = np.flatnonzero(check)
        if idx.size == 0:
            return out
        p, pts = poses[idx], self.outline
        c, s = np.cos(p[:, 2])[:, None], np.sin(p[:, 2])[:, None]
        x = p[:, 0:1] + c * pts[:, 0] - s * pts[:, 1]
        y = p[:, 1:2] + s * pts[:, 0] + c * pts[:, 1]
        mx = np.floor((x - cm.origin_x) / cm.resolution).astype(np.intp)
        my = np.floor((y - cm.origin_y) / cm.resolution).astype(np.intp)
        inside = (mx >= 0) & (my >= 0) & (mx < cm.size_x) & (my < cm.size_y)
        hit = np.zeros(mx.shape, dtype=np.bool_)
        hit[inside] = self.lethal[my[inside], mx[inside]]
        out[idx] = hit.any(axis=1)
        return out


def _travel(poses: F64) -> tuple[F64, F64]:
    """Cumulative path length and heading change at each pose (both 0 at the first)."""
    step = np.hypot(np.diff(poses[:, 0]), np.diff(poses[:, 1]))
    turn = np.abs(np.diff(poses[:, 2]))
    return np.concatenate([[0.0], np.cumsum(step)]), np.concatenate([[0.0], np.cumsum(turn)])


def _first_contact(poses: F64, contact: _Contact) -> tuple[float, float] | None:
    hit = contact.touches(poses)
    if not hit.any():
        return None
    k = int(np.argmax(hit))
    lin, ang = _travel(poses[: k + 1])
    return float(lin[-1]), float(ang[-1])


def _extended(
    poses: F64, vel: F64, need: F64, contact: _Contact, sim_period: float
) -> tuple[float, float]:
    """The rollout continued at ``vel`` until it covers the braking distances ``need``, or
    until it can meet nothing new (a braking distance without end, from a zero acceleration
    limit, stops there): after a full turn the poses repeat, and an arc 7 costmap diagonals
    long has left the costmap unless it circles within it (then the turn bounds it)."""
    lin, ang = _travel(poses)
    have = np.array([lin[-1], ang[-1]])
    speed, w = math.hypot(vel[0], vel[1]), abs(float(vel[2]))
    short = need - have
    extra = max(short[0] / speed if speed > 0.0 else 0.0, short[1] / w if w > 0.0 else 0.0)
    cm = contact.costmap
    across = math.hypot(cm.size_x, cm.size_y) * cm.resolution
    turn = 2.0 * math.pi / w if w > 0.0 else math.inf
    leave = 7.0 * across / speed if speed > 0.0 else math.inf
    extra = min(extra, turn, leave)
    step = sim_period
    if speed > 0.0:
        step = min(step, 0.5 * contact.costmap.resolution / speed)
    if w > 0.0:
        step = min(step, 0.05 / w)
    # A long continuation in at most MAX_STEPS steps (under 0.2% of a turn or 7 diagonals).
    step = max(step, extra / MAX_STEPS)
    more = constant_velocity_rollout(poses[-1], vel, extra + step, step)
    found = _first_contact(more, contact)
    if found is None:
        return math.inf, math.inf
    return float(have[0] + found[0]), float(have[1] + found[1])


def admissibility(
    samples: SampleSet,
    costmap: Costmap,
    footprint: Footprint,
    acc: tuple[float, float, float],
    sim_period: float,
) -> Admissibility:
    """Return equation 5.1.7 for every sample with a rollout (``samples.rollouts`` needed).

    A sample is admissible when each axis' distance to the first contact with a lethal cell
    is at least its braking distance (1e-9 of slack).
    """
    n = len(samples)
    vel = np.stack([samples.vx, samples.vy, samples.omega], axis=1)
    brake = braking(vel, acc)
    dist = np.full((n, 2), np.nan)
    verdict = np.full(n, -1, dtype=np.int8)
    if samples.rollouts is None:
        return Admissibility(dist, brake, verdict)
    contact = _Contact(costmap, footprint)
    for i, poses in enumerate(samples.rollouts):
        if poses.shape[0] == 0:
            continue
        found = _first_contact(poses, contact)
        if found is None:
            lin, ang = _travel(poses)
            if lin[-1] >= brake[i, 0] and ang[-1] >= brake[i, 1]:
                dist[i] = math.inf
            else:
                dist[i] = _extended(poses, vel[i], brake[i], contact, sim_period)
        else:
            dist[i] = found
        ok = (dist[i, 0] + 1e-9 >= brake[i, 0]) and (dist[i, 1] + 1e-9 >= brake[i, 1])
        verdict[i] = 1 if ok else 0
    return Admissibility(dist, brake, verdict)


def excluded_points(col: Collapsed, adm: Admissibility) -> NDArray[np.bool_]:
    """(M,) True for the plane points where every sample with a rollout is outside Va."""
    known = adm.admissible >= 0
    has = np.zeros(col.points.shape[0], dtype=np.bool_)
    inside = np.zeros(col.points.shape[0], dtype=np.bool_)
    np.logical_or.at(has, col.point[known], True)
    np.logical_or.at(inside, col.point[adm.admissible == 1], True)
    return has & ~inside
