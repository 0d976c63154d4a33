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
from dwatune.planners.shared.raster import _block_max_kernel
from dwatune.planners.trajectory.footprint import BLOCK_SHIFT
from dwatune.planners.trajectory.rollout import (
    KEPT,
    NO_PATH,
    _tp_bound_kernel,
    _tp_rollout_kernel,
    _tp_steps_all_kernel,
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
def _revisited_search_kernel(
    m: RolloutMap,
    cfg: RolloutConfig,
    start: F64,
    vel: F64,
    samples: F64,
    moving: NDArray[np.bool_],
    out: SearchBuffers,
    prune: bool,
) -> tuple[int, float]:
    """Roll out the samples; return (best index or -1, its cost).

    Sample i's rollout is written to ``out.buf`` from row ``out.offsets[i]`` (all offsets 0 keep
    only the best, copied to ``out.best_traj``); ``out.terms`` rows get the raw cost terms of
    legal samples.

    Without ``prune`` every moving sample is rolled out in order. With it, each one's least
    possible cost is found first (its poses and the distances its cost takes, occ_cost 0:
    ``_tp_bound_kernel``), and the samples are rolled out from the lowest bound up, each with
    the best cost so far as its bound (see ``_tp_rollout_kernel``), until no sample left can
    beat the best (a lower cost, or the same cost at a lower index, as the loop in order
    keeps the first least cost): those are SKIPPED. The best is the in-order loop's.
    """
    offsets, buf, status, total = out.offsets, out.buf, out.status, out.total
    terms, npts, best_traj = out.terms, out.npts, out.best_traj
    nsamp = samples.shape[0]
    row = np.empty(4, dtype=np.float64)
    low = np.full(nsamp, math.inf)
    for i in range(nsamp):
        status[i] = NO_MOTION if not moving[i] else SKIPPED
        total[i] = math.nan
        terms[i, :] = math.nan
        npts[i] = 0
    first = 0
    while first < nsamp and not moving[first]:
        first += 1
    if first < nsamp:
        # Every rollout starts at the start pose: when the first one fails there, every one
        # does, the same way (with heading_scoring a missing path is looked up only at some
        # poses, so that case is not shared).
        cost, st, n = _tp_rollout_kernel(
            m, cfg, start, vel, samples[first], buf[offsets[first] :], row, math.inf
        )
        if n == 0 and st != KEPT and (st != NO_PATH or not cfg.heading_scoring):
            for i in range(nsamp):
                if moving[i]:
                    status[i] = st
            return -1, -1.0
    if prune:
        longest = buf.shape[0]
        trig = np.empty((longest, 2))
        update = np.empty(longest, dtype=np.bool_)
        for i in range(nsamp):
            if moving[i]:
                low[i] = _tp_bound_kernel(m, cfg, start, vel, samples[i], buf, trig, update)
        order = np.argsort(low, kind="mergesort")  # ties keep the loop's order
    else:
        order = np.arange(nsamp)
    best = -1
    best_cost = -1.0
    for j in range(nsamp):
        i = order[j]
        if not moving[i]:
            continue
        bound = math.inf
        if prune:
            if low[i] == math.inf:
                # no rollout left can be legal: they fail wherever they fail, unseen
                break
            if best >= 0:
                if low[i] > best_cost or (low[i] == best_cost and i > best):
                    break  # every later bound is at least this one
                # an earlier sample wins a tie
                bound = best_cost if i > best else np.nextafter(best_cost, math.inf)
        traj = buf[offsets[i] :]
        cost, st, n = _tp_rollout_kernel(m, cfg, start, vel, samples[i], traj, row, bound)
        npts[i] = n
        status[i] = st
        if st != KEPT:
            continue
        total[i] = cost
        terms[i, :] = row
        if cost >= 0.0 and (best < 0 or cost < best_cost or (cost == best_cost and i < best)):
            best = i
            best_cost = cost
            best_traj[:n] = traj[:n]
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
    not depend on it. Without ``keep_rollouts`` the samples whose least possible cost cannot
    beat the best are SKIPPED, and a legal sample found unable to win on the way is not costed
    (status KEPT, total and occ_cost NaN); with it every sample is rolled out and costed.
    """
    smp = np.ascontiguousarray(samples, dtype=np.float64)
    mov = np.ascontiguousarray(moving, dtype=np.bool_)
    if smp.ndim != 2 or smp.shape[1] != 3 or mov.shape != (smp.shape[0],):
        msg = f"samples must be (N, 3) with N moving flags, got {smp.shape} {mov.shape}"
        raise ValueError(msg)
    n = smp.shape[0]
    steps = _tp_steps_all_kernel(smp, cfg) if n else np.zeros(0, dtype=np.int64)
    steps = np.where(mov, steps, 0)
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
    start_v = np.ascontiguousarray(start, dtype=np.float64)
    vel_v = np.ascontiguousarray(velocity, dtype=np.float64)

    def run(lo: int, hi: int) -> tuple[int, float, F64]:
        own = buf if keep_rollouts else np.empty((longest, 3))
        traj = np.empty((longest, 3))
        out = SearchBuffers(
            offsets[lo:hi], own, status[lo:hi], total[lo:hi], terms[lo:hi], npts[lo:hi], traj
        )
        b, c = _revisited_search_kernel(
            m, cfg, start_v, vel_v, smp[lo:hi], mov[lo:hi], out, not keep_rollouts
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
