"""Revisited DWA's search: every sample of the 3-D loop rolled out and scored (planners.md 6).

Each moving sample is simulated and scored by TrajectoryPlanner's generateTrajectory
(:func:`dwatune.planners.trajectory.rollout._tp_rollout_kernel`); dead-band samples are skipped. The
best is the first sample of least cost among the legal ones (cost >= 0), as the original's
``cost < best`` comparison in loop order keeps it. There are no other candidate blocks.
"""

from __future__ import annotations

import math
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dwatune._jit import kernel
from dwatune.planners.revisited_dwa.rollout import (
    FootprintCache,
    _outline_cost_kernel,
    _stable_argsort_kernel,
    footprint_cache,
)
from dwatune.planners.revisited_dwa.tables import HeadingTables, heading_tables
from dwatune.planners.shared.footprint_cost import _footprint_cost_kernel
from dwatune.planners.shared.raster import _block_max_kernel, _world_to_cell_kernel
from dwatune.planners.trajectory.footprint import BLOCK_SHIFT
from dwatune.planners.trajectory.rollout import (
    COLLISION,
    KEPT,
    NO_PATH,
    OFF_MAP,
    _block_shift_kernel,
    _ramp_kernel,
    _tp_cost_kernel,
    _tp_heading_diff_kernel,
)
from dwatune.planners.trajectory.scene import (
    RolloutConfig,
    RolloutMap,
    SearchBuffers,
    rollout_map,
)
from dwatune.types import F64, Costmap, SampleStatus

NO_MOTION = int(SampleStatus.NO_MOTION)
SKIPPED = int(SampleStatus.SKIPPED)


@kernel
def _start_status_kernel(
    m: RolloutMap, cfg: RolloutConfig, tab: HeadingTables, start: F64, first: int
) -> int:
    """What generateTrajectory of sample ``first`` finds at its pose 0, the start pose: a
    failure status, or KEPT when the pose is legal (with heading_scoring, whether pose 0 looks
    the distances up depends on the sample's step count)."""
    data, path_grid, goal_grid = m.data, m.path_grid, m.goal_grid
    size_y, size_x = data.shape
    x, y, th = start[0], start[1], start[2]
    cx, cy = _world_to_cell_kernel(x, y, m.origin_x, m.origin_y, m.resolution, size_x, size_y)
    if cx < 0:
        return OFF_MAP
    f = _footprint_cost_kernel(data, m.resolution, m.origin_x, m.origin_y, m.fx, m.fy, x, y, th)
    if f < 0.0:
        return OFF_MAP if f == -3.0 else COLLISION
    if cfg.simple_attractor or not tab.update[tab.offset[tab.pair[first]]]:
        return KEPT
    impossible = cfg.impossible_cost
    if impossible <= goal_grid[cy, cx] or impossible <= path_grid[cy, cx]:
        return NO_PATH
    return KEPT


@kernel
def _step_kernel(
    x: float, y: float, vx: float, vy: float, vx_s: float, vy_s: float, acc_x: float,
    acc_y: float, dt: float, c: float, s: float, lc: float, ls: float,
) -> tuple[float, float, float, float]:  # fmt: skip
    """One rollout step of ``_tp_poses_kernel``: the velocities ramped toward the sample's, then
    the position moved along heading (``c``, ``s``) and its lateral (``lc``, ``ls``). Scalars
    only, so a call in the pose loop counts no array references."""
    vx = _ramp_kernel(vx_s, vx, acc_x, dt)
    vy = _ramp_kernel(vy_s, vy, acc_y, dt)
    if vy == 0.0:
        # as _tp_poses_kernel: the lateral term is a zero
        return x + (vx * c) * dt, y + (vx * s) * dt, vx, vy
    return x + (vx * c + vy * lc) * dt, y + (vx * s + vy * ls) * dt, vx, vy


@kernel
def _least_costs_kernel(
    m: RolloutMap, cfg: RolloutConfig, tab: HeadingTables, start: F64, vel: F64, samples: F64,
    moving: NDArray[np.bool_], lo: int, low: F64, path_end: F64, goal_end: F64,
) -> None:  # fmt: skip
    """For the moving samples from ``lo`` on: the path and goal distances their cost takes, at
    the pose ``_tp_end_terms_kernel`` takes them from (made as the rollout makes it), into
    ``path_end`` and ``goal_end``, and the least cost a legal rollout can have (those with
    occ_cost and heading_diff 0) into ``low``; ``low`` stays inf where that pose is off the map
    or has no path (no rollout can be legal)."""
    data, path_grid, goal_grid = m.data, m.path_grid, m.goal_grid
    res, ox, oy = m.resolution, m.origin_x, m.origin_y
    pair, steps, offset, scored = tab.pair, tab.steps, tab.offset, tab.scored
    trig, lateral = tab.trig, tab.lateral
    size_y, size_x = data.shape
    impossible = cfg.impossible_cost
    simple_attractor = cfg.simple_attractor
    acc_x, acc_y = cfg.acc_x, cfg.acc_y
    x0, y0, vx0, vy0 = start[0], start[1], vel[0], vel[1]
    for i in range(lo, samples.shape[0]):
        if not moving[i]:
            continue
        row = offset[pair[i]]
        n = steps[i]
        upto = n - 1 if simple_attractor else scored[pair[i]]
        if upto < 0:
            low[i] = _tp_cost_kernel(cfg, 0.0, 0.0, 0.0, 0.0)
            continue
        dt = cfg.sim_time / n
        vx_s, vy_s = samples[i, 0], samples[i, 1]
        x, y, vx, vy = x0, y0, vx0, vy0
        for k in range(upto):
            r = row + k
            x, y, vx, vy = _step_kernel(
                x, y, vx, vy, vx_s, vy_s, acc_x, acc_y, dt, trig[r, 0], trig[r, 1],
                lateral[r, 0], lateral[r, 1],
            )  # fmt: skip
        cx, cy = _world_to_cell_kernel(x, y, ox, oy, res, size_x, size_y)
        if cx < 0:
            continue
        if simple_attractor:
            gdx = x - cfg.goal_x
            gdy = y - cfg.goal_y
            pe, ge = 0.0, gdx * gdx + gdy * gdy
        else:
            pe, ge = path_grid[cy, cx], goal_grid[cy, cx]
            if impossible <= ge or impossible <= pe:
                continue
        path_end[i] = pe
        goal_end[i] = ge
        low[i] = _tp_cost_kernel(cfg, 0.0, pe, ge, 0.0)


@kernel
def _revisited_search_kernel(
    m: RolloutMap,
    cfg: RolloutConfig,
    tab: HeadingTables,
    cache: FootprintCache,
    start: F64,
    vel: F64,
    samples: F64,
    moving: NDArray[np.bool_],
    out: SearchBuffers,
    prune: bool,
) -> tuple[int, float]:
    """Roll out the samples; return (best index or -1, its cost).

    Each rollout is ``_tp_rollout_kernel``'s (the same cost, status, poses and terms), its
    poses from the heading tables ``tab`` (:func:`.tables.heading_tables`) made one at a time
    up to the first illegal one, its footprint costs through ``cache``
    (:func:`.rollout.footprint_cache`). Sample i's rollout is written to ``out.buf`` from row
    ``out.offsets[i]`` (all offsets 0 keep only the best, copied to ``out.best_traj``);
    ``out.terms`` rows get the raw cost terms of legal samples.

    Without ``prune`` every moving sample is rolled out in order. With it, the samples are
    rolled out in order up to the first legal one; then each later one's least possible cost
    is found (:func:`_least_costs_kernel`) and they are rolled out from the lowest bound up
    until no sample left can beat the best (a lower cost, or the same cost at a lower index,
    as the loop in order keeps the first least cost): those are SKIPPED. A rollout stops,
    SKIPPED too, at the first pose where its least possible cost so far (with the occ_cost of
    its poses so far) cannot beat the best so far by that rule: it cannot change the decision.
    The best is the in-order loop's.

    The loops are written out in this one function: numba counts a reference to every array
    passed to a call, which per pose would cost more than the pose.
    """
    offsets, buf, status, total = out.offsets, out.buf, out.status, out.total
    terms, npts, best_traj = out.terms, out.npts, out.best_traj
    data, block_max, fx, fy = m.data, m.block_max, m.fx, m.fy
    path_grid, goal_grid = m.path_grid, m.goal_grid
    res, ox, oy = m.resolution, m.origin_x, m.origin_y
    keys, costs, used, count, cells = cache.keys, cache.costs, cache.used, cache.held, cache.cells
    pair, steps, offset = tab.pair, tab.steps, tab.offset
    th_t, trig, lateral, update = tab.th, tab.trig, tab.lateral, tab.update
    size_y, size_x = data.shape
    shift = _block_shift_kernel(size_x, size_y, block_max)
    nfoot = fx.shape[0]
    point = nfoot < 3
    mask = keys.shape[0] - 1
    c_o = cfg.occdist_scale
    impossible = cfg.impossible_cost
    heading_scoring = cfg.heading_scoring
    simple_attractor = cfg.simple_attractor
    acc_x, acc_y = cfg.acc_x, cfg.acc_y
    x0, y0, vx0, vy0 = start[0], start[1], vel[0], vel[1]
    nsamp = samples.shape[0]
    low = np.full(nsamp, math.inf)
    path_end = np.zeros(nsamp)
    goal_end = np.zeros(nsamp)
    for i in range(nsamp):
        status[i] = NO_MOTION if not moving[i] else SKIPPED
        total[i] = math.nan
        for c in range(4):
            terms[i, c] = math.nan
        npts[i] = 0
    first = 0
    while first < nsamp and not moving[first]:
        first += 1
    if first < nsamp:
        # Every rollout starts at the start pose: when the first one fails there, every one
        # does, the same way (with heading_scoring a missing path is looked up only at some
        # poses, so that case is not shared).
        st = _start_status_kernel(m, cfg, tab, start, first)
        if st != KEPT and (st != NO_PATH or not heading_scoring):
            for i in range(nsamp):
                if moving[i]:
                    status[i] = st
            return -1, -1.0
    # Until a legal sample is found the order does not matter, nor can anything be pruned: the
    # samples are rolled out in loop order (so a tick where none is legal, an escape's worst
    # case, finds no least costs). The samples left are then ranked by least possible cost.
    order = np.arange(nsamp)
    ranked = False
    best = -1
    best_cost = -1.0
    j = 0
    while j < nsamp:
        if prune and best >= 0 and not ranked:
            _least_costs_kernel(m, cfg, tab, start, vel, samples, moving, j, low, path_end,
                                goal_end)  # fmt: skip
            order[j:] = j + _stable_argsort_kernel(low[j:])  # ties keep the loop's order
            ranked = True
        i = order[j]
        j += 1
        if not moving[i]:
            continue
        bound = math.inf
        if ranked:
            if low[i] == math.inf:
                # no rollout left can be legal: they fail wherever they fail, unseen
                break
            if low[i] > best_cost or (low[i] == best_cost and i > best):
                break  # every later bound is at least this one
            # an earlier sample wins a tie
            bound = best_cost if i > best else np.nextafter(best_cost, math.inf)
        # -- generateTrajectory of sample i (``_tp_check_kernel``), pose by pose --
        row = offset[pair[i]]
        n = steps[i]
        at = offsets[i]
        dt = cfg.sim_time / n
        vx_s, vy_s = samples[i, 0], samples[i, 1]
        # a rolled-out sample's end pose is legal here (its bound is finite), so its least
        # possible cost so far is below the bound until the poses' costs raise it
        pruning = c_o >= 0.0 and bound < math.inf
        x, y, vx, vy = x0, y0, vx0, vy0
        path_dist = 0.0
        goal_dist = 0.0
        occ = 0.0
        heading_diff = 0.0
        st = KEPT
        stored = n
        for k in range(n):
            if k > 0:
                r = row + k - 1
                x, y, vx, vy = _step_kernel(
                    x, y, vx, vy, vx_s, vy_s, acc_x, acc_y, dt, trig[r, 0], trig[r, 1],
                    lateral[r, 0], lateral[r, 1],
                )  # fmt: skip
            th = th_t[row + k]
            buf[at + k, 0] = x
            buf[at + k, 1] = y
            buf[at + k, 2] = th
            cx, cy = _world_to_cell_kernel(x, y, ox, oy, res, size_x, size_y)
            if cx < 0:
                st, stored = OFF_MAP, k
                break
            centre = float(data[cy, cx])
            if point:
                cell = data[cy, cx]
                f = -2.0 if cell == 255 else (-1.0 if cell >= 253 else centre)
            else:
                # the vertex cells, as the original's WorldModel places the vertices
                cos_th, sin_th = trig[row + k, 0], trig[row + k, 1]
                h = 0
                for v in range(nfoot):
                    vx_c, vy_c = _world_to_cell_kernel(
                        x + (fx[v] * cos_th - fy[v] * sin_th),
                        y + (fx[v] * sin_th + fy[v] * cos_th),
                        ox, oy, res, size_x, size_y,
                    )  # fmt: skip
                    cells[v, 0] = vx_c
                    cells[v, 1] = vy_c
                    h = (h * 31 + (-1 if vx_c < 0 else vy_c * size_x + vx_c)) & mask
                found = False
                while used[h]:
                    found = True
                    for v in range(nfoot):
                        key = -1 if cells[v, 0] < 0 else cells[v, 1] * size_x + cells[v, 0]
                        if keys[h, v] != key:
                            found = False
                            break
                    if found:
                        break
                    h = (h + 1) & mask
                if found:
                    f = costs[h]
                else:
                    f = _outline_cost_kernel(data, block_max, shift, cells)
                    if 2 * count[0] < keys.shape[0]:
                        for v in range(nfoot):
                            cx_v, cy_v = cells[v, 0], cells[v, 1]
                            keys[h, v] = -1 if cx_v < 0 else cy_v * size_x + cx_v
                        costs[h] = f
                        used[h] = True
                        count[0] += 1
            if f < 0.0:
                st, stored = (OFF_MAP if f == -3.0 else COLLISION), k
                break
            occ = max(max(occ, f), centre)
            if simple_attractor:
                gdx = x - cfg.goal_x
                gdy = y - cfg.goal_y
                goal_dist = gdx * gdx + gdy * gdy
            elif update[row + k]:
                if heading_scoring:
                    heading_diff = _tp_heading_diff_kernel(m, cx, cy, x, y, th)
                path_dist = path_grid[cy, cx]
                goal_dist = goal_grid[cy, cx]
                if impossible <= goal_dist or impossible <= path_dist:
                    st, stored = NO_PATH, k
                    break
            if pruning:
                least = _tp_cost_kernel(cfg, occ, path_end[i], goal_end[i], heading_diff)
                if least >= bound:
                    # whatever the rest of the rollout finds, it cannot win: not rolled further
                    st, stored = SKIPPED, 0
                    break
        npts[i] = stored
        status[i] = st
        if st != KEPT:
            continue
        terms[i, 0] = path_dist
        terms[i, 1] = goal_dist
        terms[i, 2] = occ
        terms[i, 3] = heading_diff
        cost = _tp_cost_kernel(cfg, occ, path_dist, goal_dist, heading_diff)
        total[i] = cost
        if cost >= 0.0 and (best < 0 or cost < best_cost or (cost == best_cost and i < best)):
            best = i
            best_cost = cost
            for k in range(n):
                for c in range(3):
                    best_traj[k, c] = buf[at + k, c]
    return best, best_cost


@dataclass(frozen=True, slots=True)
class SearchResult:
    """Per-sample outcome of one search, in sample order.

    ``terms`` (N, 4) is (path_dist, goal_dist, occ_cost, heading_diff), NaN where not scored;
    ``rollouts`` holds every rollout when kept, else None. ``scene`` is the map searched (what
    a later rollout on the same map reads).
    """

    scene: RolloutMap
    status: NDArray[np.int8]
    total: F64
    terms: F64
    best: int
    best_cost: float
    best_rollout: F64 | None
    rollouts: tuple[F64, ...] | None


def search(
    costmap: Costmap,
    footprint: F64,
    path_grid: F64,
    goal_grid: F64,
    plan: F64,
    start: F64,
    velocity: F64,
    cfg: RolloutConfig,
    samples: F64,
    moving: NDArray[np.bool_],
    keep_rollouts: bool = False,
    threads: int = 1,
) -> SearchResult:
    """Roll out and score ``samples`` (N, 3) from ``start`` (x, y, th) moving at ``velocity``.

    ``cfg`` is TrajectoryPlanner's rollout configuration (:mod:`dwatune.planners.trajectory.
    scene`); ``moving`` False marks the dead-band samples, never rolled out.
    ``threads`` > 1 splits the samples into chunks searched in parallel threads; the result does
    not depend on it. Without ``keep_rollouts`` the samples up to the first legal one are
    rolled out in order, and a later sample whose least possible cost, before its rollout or
    at any pose of it, cannot beat the best is SKIPPED (not rolled out further, no terms); every
    other sample has its exact status, cost and terms. With it every sample is rolled out and
    costed.
    """
    smp = np.ascontiguousarray(samples, dtype=np.float64)
    mov = np.ascontiguousarray(moving, dtype=np.bool_)
    if smp.ndim != 2 or smp.shape[1] != 3 or mov.shape != (smp.shape[0],):
        msg = f"samples must be (N, 3) with N moving flags, got {smp.shape} {mov.shape}"
        raise ValueError(msg)
    n = smp.shape[0]
    start_v = np.ascontiguousarray(start, dtype=np.float64)
    vel_v = np.ascontiguousarray(velocity, dtype=np.float64)
    tab = heading_tables(smp, mov, cfg, start_v, vel_v)
    steps = tab.steps
    offsets = np.zeros(n + 1, dtype=np.int64)
    longest = max(1, int(steps.max()) if n else 1)
    if keep_rollouts:
        np.cumsum(steps, out=offsets[1:])
        buf = np.empty((max(1, int(offsets[-1])), 3))
    else:
        buf = np.empty((longest, 3))
    status = np.zeros(n, dtype=np.int8)
    total = np.full(n, np.nan)
    terms = np.full((n, 4), np.nan)
    npts = np.zeros(n, dtype=np.int64)
    data = np.ascontiguousarray(costmap.data)
    block_max = _block_max_kernel(data, BLOCK_SHIFT)
    m = rollout_map(costmap, footprint, block_max, path_grid, goal_grid, plan)

    def run(lo: int, hi: int) -> tuple[int, float, F64]:
        own = buf if keep_rollouts else np.empty((longest, 3))
        traj = np.empty((longest, 3))
        out = SearchBuffers(
            offsets[lo:hi], own, status[lo:hi], total[lo:hi], terms[lo:hi], npts[lo:hi], traj
        )
        part = tab._replace(pair=tab.pair[lo:hi], steps=tab.steps[lo:hi])
        cache = footprint_cache(m.fx.shape[0])
        b, c = _revisited_search_kernel(
            m, cfg, part, cache, start_v, vel_v, smp[lo:hi], mov[lo:hi], out, not keep_rollouts
        )
        return (lo + b if b >= 0 else -1), c, traj

    chunks = max(1, min(threads, n // 256))
    bounds = np.linspace(0, n, chunks + 1).astype(np.int64).tolist()
    if chunks == 1:
        parts = [run(0, n)]
    else:
        # The kernel releases the GIL; each chunk writes only its own rows.
        with ThreadPoolExecutor(max_workers=chunks) as pool:
            parts = list(pool.map(run, bounds[:-1], bounds[1:]))
    # The first least cost over the chunks in order is the sequential loop's best.
    best, best_cost, best_traj = -1, -1.0, np.empty((0, 3))
    for b, c, traj in parts:
        if b >= 0 and (best < 0 or c < best_cost):
            best, best_cost, best_traj = b, c, traj
    rollouts = None
    if keep_rollouts:
        rollouts = tuple(buf[offsets[i] : offsets[i] + npts[i]].copy() for i in range(n))
    return SearchResult(
        scene=m,
        status=status,
        total=total,
        terms=terms,
        best=int(best),
        best_cost=float(best_cost) if best >= 0 else math.nan,
        best_rollout=best_traj[: npts[best]].copy() if best >= 0 else None,
        rollouts=rollouts,
    )
