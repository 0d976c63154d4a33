"""TrajectoryPlanner's createTrajectories search over a prepared candidate list (numba).

The caller lists the candidates of the blocks that apply, in the original's order, each with its
group: 0 forward (A), 1 holonomic (B), 2 in_place (C), 3 lateral (D), 4 escape (E). The kernel
rolls them out one by one with each block's acceptance rule and stops where the original returns:
after (C) if a legal best exists, after (D) likewise, else after the escape sample, which is
taken whatever its cost.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from dwatune._jit import kernel
from dwatune.planners.shared.raster import _world_to_cell_kernel
from dwatune.planners.trajectory.rollout import (
    DBL_MAX,
    KEPT,
    OSCILLATION,
    RETURNED_ESCAPE,
    RETURNED_LATERAL,
    RETURNED_SAMPLING,
    RULE,
    _tp_rollout_kernel,
)
from dwatune.planners.trajectory.scene import RolloutConfig, RolloutMap, SearchBuffers
from dwatune.types import F64

GROUP_FORWARD = 0
GROUP_HOLONOMIC = 1
GROUP_IN_PLACE = 2
GROUP_LATERAL = 3
GROUP_ESCAPE = 4
GROUP_NAMES = ("forward", "holonomic", "in_place", "lateral", "escape")


@kernel
def _lookahead_kernel(m: RolloutMap, traj: F64, last: int, lookahead: float) -> float:
    """Goal-grid value at the end pose moved ``lookahead`` along its heading; NaN off the map."""
    goal_grid, res, ox, oy = m.goal_grid, m.resolution, m.origin_x, m.origin_y
    size_y, size_x = goal_grid.shape
    th = traj[last, 2]
    xr = traj[last, 0] + lookahead * math.cos(th)
    yr = traj[last, 1] + lookahead * math.sin(th)
    cx, cy = _world_to_cell_kernel(xr, yr, ox, oy, res, size_x, size_y)
    if cx < 0:
        return math.nan
    return float(goal_grid[cy, cx])


@kernel
def _tp_search_kernel(
    m: RolloutMap,
    cfg: RolloutConfig,
    start: F64,
    vel: F64,
    samples: F64,
    raw_w: F64,
    group: NDArray[np.int8],
    dvtheta: float,
    lookahead: float,
    stuck: NDArray[np.bool_],
    out: SearchBuffers,
    prune: bool,
) -> tuple[int, int, int, float]:
    """Run the search; fill the per-candidate outputs of every candidate tried.

    With ``prune``, a forward or holonomic candidate (accepted only below the best cost) is
    rolled out with the best cost as its bound (see ``_tp_rollout_kernel``): once it cannot
    win, its footprint cost is no longer computed, and a legal one is KEPT with NaN cost.

    ``stuck`` = (stuck_left, stuck_right, stuck_left_strafe, stuck_right_strafe). ``out``
    (:class:`~dwatune.planners.trajectory.scene.SearchBuffers`) gets the candidates' outcomes.
    Returns (candidates tried, best index or -1, which return was taken, best cost).
    """
    offsets, buf, status, total = out.offsets, out.buf, out.status, out.total
    terms, npts, best_traj = out.terms, out.npts, out.best_traj
    best = -1
    best_cost = -1.0
    best_vy = 0.0
    heading_dist = DBL_MAX
    ncand = samples.shape[0]
    row = np.empty(4, dtype=np.float64)
    for i in range(ncand):
        g = group[i]
        prev = group[i - 1] if i > 0 else -1
        if best_cost >= 0.0 and g >= GROUP_LATERAL and prev <= GROUP_IN_PLACE:
            return i, best, RETURNED_SAMPLING, best_cost
        if best_cost >= 0.0 and g == GROUP_ESCAPE and prev == GROUP_LATERAL:
            return i, best, RETURNED_LATERAL, best_cost
        traj = buf[offsets[i] :]
        bound = math.inf
        if prune and g <= GROUP_HOLONOMIC and best_cost >= 0.0:
            bound = best_cost
        cost, st, n = _tp_rollout_kernel(m, cfg, start, vel, samples[i], traj, row, bound)
        npts[i] = n
        if st != KEPT:
            status[i] = st
            total[i] = math.nan
            terms[i, :] = math.nan
        else:
            status[i] = KEPT
            total[i] = cost
            terms[i, :] = row
        accept = False
        if g == GROUP_ESCAPE:
            accept = True
        elif g <= GROUP_HOLONOMIC:
            accept = cost >= 0.0 and (cost < best_cost or best_cost < 0.0)
        elif cost >= 0.0:
            w = raw_w[i]
            vy = samples[i, 1]
            cost_ok = cost <= best_cost or best_cost < 0.0
            if g == GROUP_IN_PLACE:
                cost_ok = cost_ok or best_vy != 0.0
            if not cost_ok:
                pass
            elif g == GROUP_IN_PLACE and not (w > dvtheta or w < -1.0 * dvtheta):
                status[i] = RULE
            else:
                ahead = _lookahead_kernel(m, traj, n - 1, lookahead)
                if not (ahead < heading_dist):
                    status[i] = RULE
                else:
                    if g == GROUP_IN_PLACE:
                        neg_ok = w < 0 and not stuck[0]
                        pos_ok = w > 0 and not stuck[1]
                        sign = w
                    else:
                        neg_ok = vy < 0 and not stuck[3]
                        pos_ok = vy > 0 and not stuck[2]
                        sign = vy
                    if neg_ok or pos_ok:
                        accept = True
                        heading_dist = ahead
                    elif sign != 0.0:
                        status[i] = OSCILLATION
                    else:
                        status[i] = RULE
        if accept:
            best = i
            best_cost = cost
            best_vy = samples[i, 1]
            best_traj[:n] = traj[:n]
    return ncand, best, RETURNED_ESCAPE, best_cost
