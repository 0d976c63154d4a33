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
from dwatune.planners.trajectory.footprint import _reach_box_kernel
from dwatune.planners.trajectory.grids import _tp_scene_kernel
from dwatune.planners.trajectory.rollout import (
    DBL_MAX,
    KEPT,
    NO_PATH,
    OSCILLATION,
    RETURNED_ESCAPE,
    RETURNED_LATERAL,
    RETURNED_SAMPLING,
    RULE,
    _grid_kernel,
    _tp_check_kernel,
    _tp_poses_kernel,
    _tp_steps_kernel,
)
from dwatune.planners.trajectory.scene import RolloutConfig, SearchBuffers, SearchMap
from dwatune.types import F64

GROUP_FORWARD = 0
GROUP_HOLONOMIC = 1
GROUP_IN_PLACE = 2
GROUP_LATERAL = 3
GROUP_ESCAPE = 4
GROUP_NAMES = ("forward", "holonomic", "in_place", "lateral", "escape")


@kernel
def _lookahead_kernel(m: SearchMap, traj: F64, last: int, lookahead: float) -> float:
    """Goal-grid value at the end pose moved ``lookahead`` along its heading; NaN off the map."""
    res, ox, oy = m.resolution, m.origin_x, m.origin_y
    size_y, size_x = m.data.shape
    th = traj[last, 2]
    xr = traj[last, 0] + lookahead * math.cos(th)
    yr = traj[last, 1] + lookahead * math.sin(th)
    cx, cy = _world_to_cell_kernel(xr, yr, ox, oy, res, size_x, size_y)
    if cx < 0:
        return math.nan
    return _grid_kernel(m, 1, cx, cy)


@kernel
def _reach_box_kernel_for(
    m: SearchMap, cfg: RolloutConfig, start: F64, vel: F64, samples: F64
) -> tuple[NDArray[np.uint8], int, int]:
    """The footprint's reach over the cells any rollout of ``samples`` can visit, with the
    box's first cell: a pose moves at most hypot(max |vx|, max |vy|) dt a step (each axis
    ramps between the odometry and the sample), so less than that times sim_time in all."""
    size_y, size_x = m.data.shape
    speed = 0.0
    for i in range(samples.shape[0]):
        vx = max(abs(vel[0]), abs(samples[i, 0]))
        vy = max(abs(vel[1]), abs(samples[i, 1]))
        speed = max(speed, math.hypot(vx, vy))
    d = speed * cfg.sim_time
    res, ox, oy = m.resolution, m.origin_x, m.origin_y
    x0, y0, x1, y1 = 0, 0, size_x - 1, size_y - 1
    if d < 1e9:
        # a cell of margin each side for rounding
        x0 = max(x0, math.floor((start[0] - d - ox) / res) - 1)
        y0 = max(y0, math.floor((start[1] - d - oy) / res) - 1)
        x1 = min(x1, math.floor((start[0] + d - ox) / res) + 1)
        y1 = min(y1, math.floor((start[1] + d - oy) / res) + 1)
    return _reach_box_kernel(m.data, m.fx, m.fy, res, x0, y0, x1, y1), x0, y0


@kernel
def _tp_make_poses_kernel(
    i: int, start: F64, vel: F64, samples: F64, cfg: RolloutConfig, steps: NDArray[np.int64],
    rows: NDArray[np.int64], poses: F64, trig: F64, update: NDArray[np.bool_],
    headings: NDArray[np.int64],
) -> int:  # fmt: skip
    """Candidate i's poses into its rows (``_tp_poses_kernel``), the headings and their trig
    copied from the last candidate made with the same w and step count: ``headings`` (-1 where
    free, a power of two long, more than the candidates) is an open-addressing table of the
    last candidate made for each (w, steps)."""
    w, n = samples[i, 2], steps[i]
    mask = headings.shape[0] - 1
    slot = ((hash(w) & mask) * 31 + n) & mask
    while True:
        j = headings[slot]
        # the same bits: a w of -0.0 is not taken for 0.0
        if j < 0 or (
            steps[j] == n
            and samples[j, 2] == w
            and math.copysign(1.0, samples[j, 2]) == math.copysign(1.0, w)
        ):
            break
        slot = (slot + 1) & mask
    headings[slot] = i
    a, b = rows[i], rows[i + 1]
    known = j >= 0
    if known:
        poses[a:b, 2] = poses[rows[j] : rows[j + 1], 2]
        trig[a:b] = trig[rows[j] : rows[j + 1]]
    return _tp_poses_kernel(
        start, vel, samples[i], cfg, steps[i], poses[a:b], trig[a:b], update[a:b], known
    )


@kernel
def _tp_search_kernel(
    m: SearchMap,
    cfg: RolloutConfig,
    start: F64,
    vel: F64,
    samples: F64,
    raw_w: F64,
    group: NDArray[np.int8],
    dvtheta: float,
    lookahead: float,
    stuck: NDArray[np.bool_],
    prune: bool,
) -> tuple[int, int, int, float, SearchBuffers]:
    """Run the search; return (candidates tried, best index or -1, which return was taken,
    best cost, the candidates' outcomes).

    Every candidate tried gets its exact status. With ``prune``, a candidate is rolled out
    with the cost it must beat to be accepted as its bound (see ``_tp_rollout_kernel``): once
    it cannot win, its footprint cost is no longer computed, and a legal one is KEPT with NaN
    cost (in the loop's order, each against the best before it: tests/test_trajectory.py
    checks that).

    ``stuck`` = (stuck_left, stuck_right, stuck_left_strafe, stuck_right_strafe). In the
    :class:`~dwatune.planners.trajectory.scene.SearchBuffers`, candidate i's poses are rows
    ``offsets[i]`` to ``offsets[i] + npts[i]`` of ``buf`` and the best's are also in
    ``best_traj``.
    """
    ncand = samples.shape[0]
    row = np.empty(4, dtype=np.float64)
    steps = np.empty(ncand, dtype=np.int64)
    rows = np.zeros(ncand + 1, dtype=np.int64)
    longest = 1
    for i in range(ncand):
        steps[i] = _tp_steps_kernel(samples[i, 0], samples[i, 1], samples[i, 2], cfg)
        longest = max(longest, steps[i])
        rows[i + 1] = rows[i] + steps[i]
    status = np.zeros(ncand, dtype=np.int8)
    total = np.full(ncand, math.nan)
    terms = np.full((ncand, 4), math.nan)
    npts = np.zeros(ncand, dtype=np.int64)
    poses = np.empty((rows[ncand], 3))
    out = SearchBuffers(rows, poses, status, total, terms, npts, np.empty((longest, 3)))
    best_traj = out.best_traj
    # Every rollout starts at the start pose: when it is illegal there, every candidate fails
    # the same way at its first pose (a missing path is looked up at the first pose only
    # without heading_scoring).
    first = np.empty((1, 3))
    first[0, 0], first[0, 1], first[0, 2] = start[0], start[1], start[2]
    first_trig = np.empty((1, 2))
    first_trig[0, 0], first_trig[0, 1] = math.cos(start[2]), math.sin(start[2])
    first_update = np.full(1, not cfg.heading_scoring)
    no_reach = np.zeros((0, 0), dtype=np.uint8)
    _, st0, _ = _tp_check_kernel(
        m, cfg, no_reach, 0, 0, first, first_trig, first_update, 1,
        0 if first_update[0] else -1, row, math.inf,
    )  # fmt: skip
    if st0 != KEPT:
        status[:] = st0
        if group[ncand - 1] == GROUP_ESCAPE:
            cost = -1.0 if st0 != NO_PATH else -2.0
            return ncand, ncand - 1, RETURNED_ESCAPE, cost, out
        return ncand, -1, RETURNED_ESCAPE, -1.0, out
    reach, reach_x, reach_y = _reach_box_kernel_for(m, cfg, start, vel, samples)

    # The candidates' poses (those of the forward and holonomic blocks made first; the others
    # when their turn comes).
    trig = np.empty((rows[ncand], 2))
    update = np.empty(rows[ncand], dtype=np.bool_)
    scored = np.full(ncand, -2, dtype=np.int64)
    nsort = 0
    while nsort < ncand and group[nsort] <= GROUP_HOLONOMIC:
        nsort += 1
    size = 1
    while size <= 2 * ncand:
        size *= 2
    headings = np.full(size, -1, dtype=np.int64)
    for i in range(nsort):
        scored[i] = _tp_make_poses_kernel(
            i, start, vel, samples, cfg, steps, rows, poses, trig, update, headings
        )

    best = -1
    best_cost = -1.0
    best_vy = 0.0
    heading_dist = DBL_MAX
    sorted_best = -1.0
    for i in range(ncand):
        g = group[i]
        prev = group[i - 1] if i > 0 else -1
        if i == nsort:
            sorted_best = best_cost
        if i >= nsort:
            if best_cost >= 0.0 and g >= GROUP_LATERAL and prev <= GROUP_IN_PLACE:
                if prune and best_cost > sorted_best:
                    # An in-place sample replaced a lateral best at a higher cost: cost the
                    # forward and holonomic samples left uncosted below it.
                    for k in range(nsort):
                        if status[k] == KEPT and math.isnan(total[k]):
                            lo, hi = rows[k], rows[k + 1]
                            c, _, _ = _tp_check_kernel(
                                m, cfg, reach, reach_x, reach_y, poses[lo:hi], trig[lo:hi],
                                update[lo:hi], steps[k], scored[k], row, best_cost,
                            )  # fmt: skip
                            total[k] = c
                            terms[k, :] = row
                return i, best, RETURNED_SAMPLING, best_cost, out
            if best_cost >= 0.0 and g == GROUP_ESCAPE and prev == GROUP_LATERAL:
                return i, best, RETURNED_LATERAL, best_cost, out
        a, b = rows[i], rows[i + 1]
        if scored[i] == -2:
            scored[i] = _tp_make_poses_kernel(
                i, start, vel, samples, cfg, steps, rows, poses, trig, update, headings
            )
        bound = math.inf
        if prune and best_cost >= 0.0 and g <= GROUP_HOLONOMIC:
            # an earlier candidate wins a tie
            bound = best_cost if i > best else np.nextafter(best_cost, math.inf)
        cost, st, n = _tp_check_kernel(
            m, cfg, reach, reach_x, reach_y, poses[a:b], trig[a:b], update[a:b], steps[i],
            scored[i], row, bound,
        )  # fmt: skip
        traj = poses[a:b]
        npts[i] = n
        if st != KEPT:
            status[i] = st
        else:
            status[i] = KEPT
            total[i] = cost
            terms[i, :] = row
        accept = False
        if g == GROUP_ESCAPE:
            accept = True
        elif g <= GROUP_HOLONOMIC:
            accept = cost >= 0.0 and (
                best_cost < 0.0 or cost < best_cost or (cost == best_cost and i < best)
            )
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
    return ncand, best, RETURNED_ESCAPE, best_cost, out


@kernel
def _tp_find_best_path_kernel(
    data: NDArray[np.uint8], res: float, ox: float, oy: float, fx: F64, fy: F64, plan: F64,
    start: F64, vel: F64, samples: F64, raw_w: F64, group: NDArray[np.int8], dvtheta: float,
    lookahead: float, stuck: NDArray[np.bool_], cfg: RolloutConfig, prune: bool,
) -> tuple[SearchMap, tuple[int, int, int, float, SearchBuffers]]:  # fmt: skip
    """findBestPath in one call: the tick's map (:func:`.grids._tp_scene_kernel`, the robot
    at ``start``) and ``_tp_search_kernel`` on it."""
    m = _tp_scene_kernel(data, res, ox, oy, fx, fy, plan, start[0], start[1], start[2])
    found = _tp_search_kernel(
        m, cfg, start, vel, samples, raw_w, group, dvtheta, lookahead, stuck, prune
    )
    return m, found
