"""findBestPath for the built-in critic list in one kernel call (the planner's fast path).

The general path (:mod:`.scoring`) runs each critic of any list in turn, a few numpy passes and
a kernel call each. For :data:`~dwatune.planners.dwa.critics.DWA_CRITICS` as they are, the same
work is one kernel call: prepare the map-grid searches (densify, seed, reset: Grids.prepare),
generate the samples, filter them by speed, roll them out, and score them with the seven
critics in their order (the obstacle, rollout and map-grid kernels, called from inside), with
score_samples' rules: a scale of 0 skips a critic, a negative cost rejects with the critic's
status, ``J += scale * cost`` only for non-zero costs, in critic order. So every sample, status,
total and rollout is the general path's bit for bit (tests/test_dwa_fused.py compares them).
The kernel hands back two arrays (each array a kernel returns costs a few microseconds).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dwatune._jit import kernel
from dwatune.footprint import Footprint
from dwatune.planners.dwa import generator as gen
from dwatune.planners.dwa.critics._outline import MAX_CELLS
from dwatune.planners.dwa.critics.base import Tick
from dwatune.planners.dwa.critics.map_grid import _dwa_map_grids_kernel
from dwatune.planners.dwa.critics.map_grid_critics import Grids
from dwatune.planners.dwa.critics.obstacle import (
    BLOCK_SHIFT,
    SPARSE_LEVELS,
    _obstacle_kernel,
    _obstacle_tables_kernel,
)
from dwatune.planners.dwa.critics.oscillation import ONLY_FLAGS
from dwatune.planners.dwa.generator import _rollout_kernel
from dwatune.planners.dwa.params import DWAParams
from dwatune.planners.dwa.scoring import Scored
from dwatune.planners.shared.bfs import LazyGrids, _start_kernel, _template_kernel
from dwatune.planners.shared.grids import _densify_plan_kernel, _path_seeds_kernel
from dwatune.planners.shared.velocity import _velocity_samples_kernel
from dwatune.types import F64

F32 = gen.F32
I64 = gen.I64

# SampleStatus values, as plain ints for the kernels
KEPT, TOO_SLOW, TOO_FAST, NO_MOTION, COLLISION, OFF_MAP, NO_PATH, OSCILLATION = range(8)

N_CRITICS = 7
"""oscillation, obstacle, goal_front, alignment, path, goal, twirling (DWA_CRITICS' order)."""

EPS = gen.EPS


# Rows of the table the cycle kernel returns, one column per sample
TERMS = 0
TOTAL = N_CRITICS
STATUS = TOTAL + 1
SAMPLE = STATUS + 1
COMMAND = SAMPLE + 3
FIRST_POSE = COMMAND + 3
ROWS = FIRST_POSE + 2


@kernel
def _seed_kernel(
    data: NDArray[np.uint8],
    resolution: float,
    origin_x: float,
    origin_y: float,
    local: F64,
    front: F64,
    aligned: F64,
    separate: bool,
    dist: F64,
    flags: NDArray[np.uint8],
    queue: I64,
    state: I64,
    lone: I64,
    template: NDArray[np.uint8],
) -> int:
    """Grids.prepare into the buffers: 3 searches (path, goal, goal_front), 4 with alignment's
    own (``separate``), on ``template`` (bfs._template_kernel of ``data >= 253``); returns how
    many, and ``lone`` the single seed of each search that has one (padded cell; -1: several or
    none)."""
    path = _path_seeds_kernel(
        data, resolution, origin_x, origin_y, _densify_plan_kernel(local, resolution)
    )
    ahead = _path_seeds_kernel(
        data, resolution, origin_x, origin_y, _densify_plan_kernel(front, resolution)
    )
    g = 4 if separate else 3
    other = path[:0]
    if separate:
        other = _path_seeds_kernel(
            data, resolution, origin_x, origin_y, _densify_plan_kernel(aligned, resolution)
        )
    counts = np.zeros(4, dtype=np.int64)
    counts[0] = path.shape[0]
    counts[1] = min(path.shape[0], 1)
    counts[2] = min(ahead.shape[0], 1)
    counts[3] = other.shape[0]
    offsets = np.zeros(g + 1, dtype=np.int64)
    for k in range(g):
        offsets[k + 1] = offsets[k] + counts[k]
    seeds_mx = np.empty(offsets[g], dtype=np.int64)
    seeds_my = np.empty(offsets[g], dtype=np.int64)
    for k in range(g):
        src = path if k <= 1 else ahead if k == 2 else other
        first = src.shape[0] - counts[k]  # the last seed for goal and goal_front
        for j in range(counts[k]):
            seeds_mx[offsets[k] + j] = src[first + j, 0]
            seeds_my[offsets[k] + j] = src[first + j, 1]
    width = data.shape[1] + 2
    _start_kernel(
        template, width, seeds_mx, seeds_my, offsets, dist[:g], flags[:g], queue[:g], state[:g]
    )
    # goal and goal_front have one seed each (or none)
    lone[:] = -1
    for k in (1, 2):
        if counts[k]:
            lone[k] = (seeds_my[offsets[k]] + 1) * width + seeds_mx[offsets[k]] + 1
    return g


@kernel
def _generate_kernel(
    lo: F32, hi: F32, counts: I64, limits: F64
) -> tuple[F32, NDArray[np.int8], I64]:
    """sample_velocities, speed_status and step_counts (generator.py) of the window."""
    min_trans, max_trans, min_theta = limits[0], limits[1], limits[2]
    sim_time, granularity, angular = limits[3], limits[4], limits[5]
    axis_x = _velocity_samples_kernel(np.float64(lo[0]), np.float64(hi[0]), counts[0])
    axis_y = _velocity_samples_kernel(np.float64(lo[1]), np.float64(hi[1]), counts[1])
    axis_th = _velocity_samples_kernel(np.float64(lo[2]), np.float64(hi[2]), counts[2])
    n = axis_x.shape[0] * axis_y.shape[0] * axis_th.shape[0]
    samples = np.empty((n, 3), dtype=np.float32)
    status = np.empty(n, dtype=np.int8)
    steps = np.empty(n, dtype=np.int64)
    i = 0
    for x in axis_x.astype(np.float32):
        for y in axis_y.astype(np.float32):
            for w in axis_th.astype(np.float32):
                samples[i, 0], samples[i, 1], samples[i, 2] = x, y, w
                vx, vy, vw = np.float64(x), np.float64(y), np.float64(w)
                vmag = np.hypot(vx, vy)
                s = KEPT
                if vmag - EPS > max_trans and max_trans >= 0.0:
                    s = TOO_FAST
                slow_v = vmag + EPS < min_trans and min_trans >= 0.0
                if slow_v and abs(vw) + EPS < min_theta and min_theta >= 0.0:
                    s = TOO_SLOW
                a = vmag * sim_time / granularity
                b = abs(vw) * sim_time / angular
                k = np.int64(np.ceil(a if a >= b or a != a else b))  # np.maximum: NaN wins
                if s == KEPT and k == 0:
                    s = NO_MOTION
                status[i] = s
                steps[i] = k
                i += 1
    return samples, status, steps


@kernel
def _cycle_kernel(
    data: NDArray[np.uint8],
    geometry: F64,
    local: F64,
    front: F64,
    aligned: F64,
    separate: bool,
    lo: F32,
    hi: F32,
    pos: F32,
    vel: F32,
    scales: F64,
    only: NDArray[np.bool_],
    config: F64,
    counts: I64,
    acc: F32,
    vx: F64,
    vy: F64,
    dist: F64,
    flags: NDArray[np.uint8],
    queue: I64,
    state: I64,
    info: I64,
    template: NDArray[np.uint8],
    block_max: NDArray[np.uint8],
    sparse: NDArray[np.uint8],
    cache: NDArray[np.uint8],
    cached: NDArray[np.bool_],
) -> tuple[F64, F64]:
    limits = config[:6]
    ramp, sum_scores = config[6] != 0.0, config[7] != 0.0
    obstacle = config[8:11]
    forward_point_distance = config[11]
    resolution, origin_x, origin_y = geometry[0], geometry[1], geometry[2]
    size_y, size_x = data.shape
    lone = np.empty(dist.shape[0], dtype=np.int64)
    info[0] = _seed_kernel(
        data, resolution, origin_x, origin_y, local, front, aligned, separate, dist, flags,
        queue, state, lone, template,
    )  # fmt: skip
    info[1] = 0
    samples, status, steps = _generate_kernel(lo, hi, counts, limits)
    n = samples.shape[0]
    # rollouts() of the kept samples
    kept = np.zeros(n, dtype=np.int64)
    for i in range(n):
        if status[i] == KEPT:
            kept[i] = steps[i]
    offsets = np.zeros(n + 1, dtype=np.int64)
    for i in range(n):
        offsets[i + 1] = offsets[i] + kept[i]
    poses = np.empty((offsets[n], 3))
    trig = np.empty((offsets[n], 2))
    lateral = np.empty((offsets[n], 2))
    commands = np.empty((n, 3), dtype=np.float32)
    w_bits = samples[:, 2].copy().view(np.uint32)
    _rollout_kernel(
        pos, vel, samples, w_bits, kept, limits[3], acc, ramp, poses, trig, lateral, offsets,
        commands,
    )  # fmt: skip
    # score_samples over the seven critics
    table = np.full((ROWS, n), np.nan)
    alive = status == KEPT
    for i in range(n):
        if alive[i]:
            table[TOTAL, i] = 0.0
    walk = np.full((n, 4), np.nan)
    walked = False
    raw = np.empty(n)
    for c in range(N_CRITICS):
        scale = scales[c]
        if scale == 0.0 or not alive.any():
            continue
        raw[:] = np.nan
        if c == 0:
            for i in range(n):
                if alive[i]:
                    cx, cy, cw = commands[i, 0], commands[i, 1], commands[i, 2]
                    bad = (
                        (only[0] and cx < 0.0)
                        or (only[1] and cx > 0.0)
                        or (only[2] and cy < 0.0)
                        or (only[3] and cy > 0.0)
                        or (only[4] and cw < 0.0)
                        or (only[5] and cw > 0.0)
                    )
                    raw[i] = -5.0 if bad else 0.0
        elif c == 1:
            _obstacle_kernel(
                data, resolution, origin_x, origin_y, vx, vy, poses, trig, offsets, alive,
                commands, obstacle[0], obstacle[1], obstacle[2], sum_scores, BLOCK_SHIFT,
                MAX_CELLS, block_max, sparse, cache, cached, raw,
            )  # fmt: skip
        elif c <= 5:
            if not walked:
                rows = np.array([2, 3 if separate else 0, 0, 1], dtype=np.int64)
                _dwa_map_grids_kernel(
                    dist, flags, queue, state, rows, size_x + 2, resolution, origin_x,
                    origin_y, size_x, size_y, poses, trig, offsets, alive,
                    forward_point_distance, lone, walk,
                )  # fmt: skip
                walked = True
            for i in range(n):
                if alive[i]:
                    raw[i] = walk[i, c - 2]
        else:
            for i in range(n):
                if alive[i]:
                    raw[i] = abs(np.float64(commands[i, 2]))
        for i in range(n):
            if not alive[i]:
                continue
            r = raw[i]
            table[TERMS + c, i] = r
            if r < 0.0:
                s = -1
                if c == 0 and r == -5.0:
                    s = OSCILLATION
                elif c == 1 and (r == -6.0 or r == -7.0):
                    s = COLLISION
                elif 2 <= c <= 5 and r == -4.0:
                    s = OFF_MAP
                elif 4 <= c <= 5 and (r == -3.0 or r == -2.0):
                    s = NO_PATH
                if s < 0:
                    info[1] = c + 1  # a cost the critic does not list
                    s = KEPT
                status[i] = s
                table[TOTAL, i] = r
                alive[i] = False
            else:
                table[TOTAL, i] += r * scale if r != 0.0 else r
    best = -1
    for i in range(n):
        table[STATUS, i] = status[i]
        for k in range(3):
            table[SAMPLE + k, i] = samples[i, k]
            table[COMMAND + k, i] = commands[i, k]
        table[FIRST_POSE, i] = offsets[i]
        table[FIRST_POSE + 1, i] = offsets[i + 1]
        # Scored.best: the first of the lowest kept total (np.argmin's: the first NaN wins)
        t = table[TOTAL, i]
        if status[i] == KEPT and (
            best < 0
            or t < table[TOTAL, best]
            or (t != t and table[TOTAL, best] == table[TOTAL, best])
        ):
            best = i
    info[2] = best
    return table, poses


@dataclass(frozen=True, slots=True)
class Cycle:
    """One findBestPath's outcome: the samples (float64 of their float32 values), their scores,
    the chosen sample's command (float32; None without one), every rollout, the choice (-1:
    none) and the prepared grids."""

    vx: F64
    vy: F64
    omega: F64
    scored: Scored
    command: F32 | None
    poses: F64
    offsets: I64
    best: int
    grids: Grids

    def rollout(self, i: int) -> F64:
        """Sample ``i``'s poses (T, 3)."""
        return self.poses[self.offsets[i] : self.offsets[i + 1]]


@kernel
def _tables_kernel(
    data: NDArray[np.uint8], vertices: int
) -> tuple[NDArray[np.uint8], NDArray[np.uint8], NDArray[np.uint8]]:
    """:meth:`Buffers.tables`' template, block maxima and sparse table of ``data``."""
    size_y, size_x = data.shape
    template = np.empty((size_y + 2) * (size_x + 2), dtype=np.uint8)
    _template_kernel(data >= 253, template)
    block_max, sparse = _obstacle_tables_kernel(data, BLOCK_SHIFT, SPARSE_LEVELS, vertices)
    return template, block_max, sparse


Tables = tuple[
    NDArray[np.uint8], NDArray[np.uint8], NDArray[np.uint8], NDArray[np.uint8], NDArray[np.bool_]
]
NEIGHBOURHOODS = 64
"""Neighbourhood maxima kept per costmap: half-widths 0 .. 63 blocks (wider ones are rebuilt
each cycle)."""


class Buffers:
    """A planner's map-grid search buffers, reused while the costmap keeps its shape, and what
    the cycle kernel reads of the last costmap alone (:meth:`tables`).

    The grids of the last cycle live in them until the next one (the stop-rotate checks read
    them), so each planner has its own.
    """

    def __init__(self) -> None:
        self.shape: tuple[int, int] = (-1, -1)
        self.arrays: tuple[F64, NDArray[np.uint8], I64, I64] | None = None
        self._data: NDArray[np.uint8] | None = None
        self._vertices = -1
        self._tables: Tables | None = None

    def get(self, shape: tuple[int, int]) -> tuple[F64, NDArray[np.uint8], I64, I64]:
        """Return the four buffers (dist, flags, queue, state) of 4 searches over ``shape``."""
        if self.arrays is None or shape != self.shape:
            size_y, size_x = shape
            padded = (size_y + 2) * (size_x + 2)
            self.arrays = (
                np.empty((4, padded)),
                np.empty((4, padded), dtype=np.uint8),
                np.empty((4, size_x * size_y), dtype=np.int64),
                np.zeros((4, 2), dtype=np.int64),
            )
            self.shape = shape
        return self.arrays

    def tables(self, data: NDArray[np.uint8], vertices: int) -> Tables:
        """The searches' starting flags (bfs._template_kernel of ``data >= 253``), the obstacle
        critic's block maxima and sparse table of ``data`` for a footprint of ``vertices``, and
        its cache of neighbourhood maxima; kept while ``data`` holds the same cells (compared
        cell by cell: a costmap changed in place is never read through stale tables)."""
        last = self._data
        same = last is not None and last.shape == data.shape and np.array_equal(last, data)
        if self._tables is None or not same or vertices != self._vertices:
            template, block_max, sparse = _tables_kernel(data, vertices)
            cache = np.empty((NEIGHBOURHOODS, *block_max.shape), dtype=np.uint8)
            self._tables = (template, block_max, sparse, cache, np.zeros(len(cache), np.bool_))
            self._data, self._vertices = data.copy(), vertices
        return self._tables


class Static:
    """What the cycle kernel reads of the profile and the footprint, built with the planner."""

    def __init__(self, params: DWAParams, footprint: Footprint) -> None:
        p = params
        self.config = np.array(
            [
                p.min_vel_trans,
                p.max_vel_trans,
                p.min_vel_theta,
                p.sim_time,
                p.sim_granularity,
                p.angular_sim_granularity,
                float(not p.use_dwa),
                float(p.sum_scores),
                p.scaling_speed,
                p.max_vel_trans,
                p.max_scaling_factor,
                p.forward_point_distance,
            ]
        )
        self.counts = np.array(gen.sample_counts(p), dtype=np.int64)
        self.acc = gen.acc_limits(p)
        v = footprint.vertices
        self.vx = np.ascontiguousarray(v[:, 0], dtype=np.float64)
        self.vy = np.ascontiguousarray(v[:, 1], dtype=np.float64)


_NAMES = ("oscillation", "obstacle", "goal_front", "alignment", "path", "goal", "twirling")
_NO_AXIS = np.zeros((0, 3))


def find_best_path(
    params: DWAParams,
    static: Static,
    tick: Tick,
    sim_period: float,
    scales: tuple[float, ...],
    only: tuple[bool, ...],
    buffers: Buffers,
) -> Cycle:
    """Return the general path's findBestPath for DWA_CRITICS with these ``scales``.

    ``static`` is :class:`Static` of ``params`` and the tick's footprint; ``only`` are the
    oscillation critic's six "only" flags (:data:`ONLY_FLAGS`' order); the map-grid searches
    are prepared from ``tick`` into ``buffers``.
    """
    if len(scales) != N_CRITICS or len(only) != len(ONLY_FLAGS):
        msg = f"{N_CRITICS} scales and 6 flags needed, got {len(scales)} and {len(only)}"
        raise ValueError(msg)
    gen.check_granularity(params)
    costmap = tick.costmap
    local = tick.local_plan
    lo, hi = gen.velocity_window(
        params, tick.pose, tick.velocity, gen.as_f32(local[-1]), sim_period
    )
    targets = tick.alignment_targets
    separate = targets is not local
    aligned = targets if separate and targets is not None else _NO_AXIS
    dist, flags, queue, state = buffers.get(costmap.data.shape)
    tables = buffers.tables(costmap.data, static.vx.shape[0])
    info = np.zeros(3, dtype=np.int64)
    table, poses = _cycle_kernel(
        costmap.data,
        np.array([costmap.resolution, costmap.origin_x, costmap.origin_y]),
        local,
        tick.front_plan,
        aligned,
        separate,
        lo,
        hi,
        tick.pose,
        tick.velocity,
        np.array(scales),
        np.array(only),
        static.config,
        static.counts,
        static.acc,
        static.vx,
        static.vy,
        dist,
        flags,
        queue,
        state,
        info,
        *tables,
    )
    if info[1]:
        msg = f"critic {_NAMES[int(info[1]) - 1]!r} rejected with costs it does not list"
        raise ValueError(msg)
    g, best = int(info[0]), int(info[2])
    searches = LazyGrids(dist[:g], flags[:g], queue[:g], state[:g], costmap.size_x, costmap.size_y)
    grids = Grids(searches, (2, 3 if separate else 0, 0, 1))
    status = table[STATUS].astype(np.int8)
    scored = Scored(np.ascontiguousarray(table[TERMS:TOTAL].T), table[TOTAL], status, status.copy())
    command = table[COMMAND : COMMAND + 3, best].astype(np.float32) if best >= 0 else None
    offsets = np.concatenate(([0.0], table[FIRST_POSE + 1])).astype(np.int64)
    return Cycle(table[SAMPLE], table[SAMPLE + 1], table[SAMPLE + 2], scored, command, poses,
                 offsets, best, grids)  # fmt: skip
