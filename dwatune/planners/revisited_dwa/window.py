"""Revisited DWA's velocity search space: per-tick limits and the 3-D sample loop.

planners.md section 6 steps 1-5 (the design chapter's Algorithm 5.4): the configured limits,
clamped so the robot can stop at the goal within sim_time, shrunk while escaping (halved, every
sample count doubled, backward motion allowed), then intersected with the dynamic window over
one control period h. Each vx sample gets its own lateral bound from the admissible set: two
half-ellipses (semi-axes MAX_Vx forward, |MIN_Vx| backward, MAX_Vy sideways) or the rectangle.

Samples are stepped as TrajectoryPlanner steps them: ``v = min`` then ``v += step`` repeated
(``step = (max - min) / (n - 1)``, accumulated, so the last value may differ from ``max`` by
rounding), no inserted zero, one sample ``min`` when ``n == 1``, a negative step when the window
is reversed (the robot is faster than a limit; the sweep then decelerates toward it).

Where the chapter is silent or undefined, dwatune decides (and the tests pin it):
- the lateral range at a vx sample is clipped into ``[-local_MAX_Vy, local_MAX_Vy]``, so a
  window that misses the ellipse's chord gives samples on the ellipse, never outside it;
- while escaping, the backward semi-axis is ``max(|MIN_Vx|, |escape min_vx|)`` (the spec's rule
  for ``MIN_Vx == 0``, widened so a backward sample never takes a square root of a negative);
- a vx sample beyond a semi-axis (only when odometry exceeds the limits) gets no lateral room.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dwatune.planners.revisited_dwa.params import RevisitedParams
from dwatune.types import F64

ADMISSIBLE_SETS = ("ellipse", "rectangle")


@dataclass(frozen=True, slots=True)
class RevisitedLimits:
    """One tick's search space: bounds after the goal clamp, escape and dynamic window.

    ``min_vy``/``max_vy`` are the window's lateral bounds before the admissible set narrows them
    per vx sample; ``forward_axis``, ``backward_axis`` and ``lateral_axis`` are the admissible
    set's semi-axes (the rectangle's half-sides for ``ellipse=False``).
    """

    min_vx: float
    max_vx: float
    min_vy: float
    max_vy: float
    min_w: float
    max_w: float
    vx_samples: int
    vy_samples: int
    vtheta_samples: int
    forward_axis: float
    backward_axis: float
    lateral_axis: float
    ellipse: bool
    escaping: bool


def tick_limits(
    params: RevisitedParams,
    velocity: F64,
    goal_distance: float | None,
    escaping: bool,
    sim_period: float,
) -> RevisitedLimits:
    """Return the search space for the robot moving at ``velocity`` (vx, vy, w), steps 1-3.

    ``goal_distance`` is the distance to the goal (None: no goal known, the configured limits
    stand); ``sim_period`` is h. The dead-band and admissible-set tests use the configured
    limits, not these.
    """
    p = params
    top_vx, top_vy = p.max_vel_x, p.max_vel_y
    max_vx, min_vx = top_vx, p.min_vel_x
    max_vy = top_vy
    min_vy = -top_vy if p.min_vel_y is None else p.min_vel_y
    max_w, min_w = p.max_vel_theta, p.min_vel_theta
    if goal_distance is not None:
        reach = goal_distance / p.sim_time
        max_vx = min(top_vx, reach)
        min_vx = min(max(p.min_vel_x, -reach), reach)
        max_vy = min(top_vy, reach)
        min_vy = -top_vy
    nx, ny, nw = p.vx_samples, p.vy_samples, p.vtheta_samples
    backward = abs(p.min_vel_x)
    if escaping:
        max_vx /= 2.0
        min_vx = -max_vx
        max_vy = max_vx
        min_vy = -max_vy
        max_w /= 2.0
        nx, ny, nw = 2 * nx, 2 * ny, 2 * nw
        backward = max(backward, abs(min_vx))
    vx, vy, w = float(velocity[0]), float(velocity[1]), float(velocity[2])
    h = sim_period
    # Each upper bound is computed before its lower bound moves (Algorithm 5.4, lines 27-32).
    max_vx = max(min(max_vx, vx + p.acc_lim_x * h), min_vx)
    min_vx = max(min_vx, vx - p.acc_lim_x * h)
    max_vy = max(min(max_vy, vy + p.acc_lim_y * h), min_vy)
    min_vy = max(min_vy, vy - p.acc_lim_y * h)
    max_w = min(max_w, w + p.acc_lim_theta * h)
    min_w = max(min_w, w - p.acc_lim_theta * h)
    return RevisitedLimits(
        min_vx=min_vx,
        max_vx=max_vx,
        min_vy=min_vy,
        max_vy=max_vy,
        min_w=min_w,
        max_w=max_w,
        vx_samples=nx,
        vy_samples=ny,
        vtheta_samples=nw,
        forward_axis=top_vx,
        backward_axis=backward,
        lateral_axis=top_vy,
        ellipse=p.admissible_set == "ellipse",
        escaping=escaping,
    )


def stepped(vmin: float, vmax: float, n: int) -> F64:
    """Return TrajectoryPlanner's ``n`` samples of ``[vmin, vmax]``: ``vmin``, then accumulated
    steps of ``(vmax - vmin) / (n - 1)``; ``[vmin]`` alone when ``n == 1``.
    """
    if n <= 1:
        return np.array([vmin], dtype=np.float64)
    steps = np.full(n, (vmax - vmin) / (n - 1), dtype=np.float64)
    steps[0] = vmin
    # add.accumulate sums left to right, exactly as the original's repeated +=.
    return np.add.accumulate(steps)


def lateral_bound(limits: RevisitedLimits, vx: F64) -> F64:
    """Return local_MAX_Vy for each vx sample: the admissible set's half-width at ``vx``."""
    top = limits.lateral_axis
    if not limits.ellipse:
        return np.full(vx.shape, top, dtype=np.float64)
    axis = np.where(vx >= 0.0, limits.forward_axis, limits.backward_axis)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(axis > 0.0, vx / axis, np.where(vx == 0.0, 0.0, np.inf))
    # Beyond a semi-axis there is no lateral room; clipping keeps r * r from overflowing.
    ratio = np.minimum(np.abs(ratio), 1.0)
    return np.asarray(top * np.sqrt(np.maximum(0.0, 1.0 - ratio * ratio)), dtype=np.float64)


def lateral_range(limits: RevisitedLimits, vx: F64) -> tuple[F64, F64]:
    """Return (local_min_vy, local_max_vy) for each vx sample (step 4).

    The window's bounds meet the set's half-width ``L``, then are clipped into ``[-L, L]``.
    """
    half = lateral_bound(limits, vx)
    lo = np.minimum(np.maximum(-half, limits.min_vy), half)
    hi = np.maximum(np.minimum(half, limits.max_vy), -half)
    return lo, hi


@dataclass(frozen=True, slots=True)
class RevisitedSamples:
    """The 3-D loop's samples in loop order (vx outer, vy, w inner); ``moving`` is False for the
    dead-band samples the loop skips.
    """

    vx: F64
    vy: F64
    omega: F64
    moving: NDArray[np.bool_]


def sample_velocities(limits: RevisitedLimits, params: RevisitedParams) -> RevisitedSamples:
    """Return every sample of the 3-D loop (steps 4-5), dead-band ones flagged."""
    nx, ny, nw = limits.vx_samples, limits.vy_samples, limits.vtheta_samples
    vxs = stepped(limits.min_vx, limits.max_vx, nx)
    lo, hi = lateral_range(limits, vxs)
    if ny <= 1:
        vys = lo[:, None]
    else:
        cols = np.empty((nx, ny), dtype=np.float64)
        cols[:, 0] = lo
        cols[:, 1:] = ((hi - lo) / (ny - 1))[:, None]
        vys = np.add.accumulate(cols, axis=1)
    ws = stepped(limits.min_w, limits.max_w, nw)
    vx = np.repeat(vxs, ny * nw)
    vy = np.repeat(vys.ravel(), nw)
    omega = np.tile(ws, nx * ny)
    still = (
        (np.abs(vx) <= params.max_vel_x / 100.0)
        & (np.abs(vy) <= params.max_vel_y / 100.0)
        & (np.abs(omega) <= params.max_vel_theta / 100.0)
    )
    return RevisitedSamples(vx=vx, vy=vy, omega=omega, moving=~still)
