"""TrajectoryPlanner's forward simulation and candidate search, as numba kernels.

:func:`_tp_rollout_kernel` is generateTrajectory (planners.md section 2, "Forward simulation"
and "Cost"); :func:`_tp_search_kernel` runs the candidate blocks (A)-(E) of createTrajectories in
order over a candidate list built by the caller, with the acceptance rules of each block, and
stops where the original returns. Statuses are :class:`dwatune.types.SampleStatus` values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from dwatune._jit import kernel
from dwatune.planners.shared.bfs import MARKED, _read_kernel
from dwatune.planners.shared.raster import _line_clear_kernel, _world_to_cell_kernel
from dwatune.planners.trajectory.footprint import _footprint_cost_scratch_kernel
from dwatune.planners.trajectory.scene import RolloutConfig, RolloutMap, SearchMap, search_map
from dwatune.types import F64

KEPT = 0
COLLISION = 4
OFF_MAP = 5
NO_PATH = 6
OSCILLATION = 7
RULE = 8

# Which block the search returned from.
RETURNED_SAMPLING = 0
RETURNED_LATERAL = 1
RETURNED_ESCAPE = 2

DBL_MAX = 1.7976931348623157e308
TWO_PI = 2.0 * math.pi


@kernel
def _normalize_angle_kernel(a: float) -> float:
    """angles::normalize_angle: into (-pi, pi] through fmod, as the original computes it."""
    a = np.fmod(np.fmod(a, TWO_PI) + TWO_PI, TWO_PI)
    if a > math.pi:
        a -= TWO_PI
    return a


@kernel
def _tp_steps_kernel(vx_s: float, vy_s: float, w_s: float, cfg: RolloutConfig) -> int:
    """The step count of one sample (the angular term is not multiplied by sim_time)."""
    sim_time, heading_scoring = cfg.sim_time, cfg.heading_scoring
    sim_granularity, angular_sim_granularity = cfg.sim_granularity, cfg.angular_sim_granularity
    if heading_scoring:
        n = int(sim_time / sim_granularity + 0.5)
    else:
        vmag = math.hypot(vx_s, vy_s)
        n = int(max((vmag * sim_time) / sim_granularity, abs(w_s) / angular_sim_granularity) + 0.5)
    return 1 if n == 0 else n


@kernel
def _tp_heading_diff_kernel(
    m: RolloutMap | SearchMap, cell_x: int, cell_y: int, x: float, y: float, heading: float
) -> float:
    """|angle| from ``heading`` to the farthest plan cell in clear line of sight, else DBL_MAX."""
    data, res, ox, oy, plan_xy = m.data, m.resolution, m.origin_x, m.origin_y, m.plan_xy
    size_y, size_x = data.shape
    for i in range(plan_xy.shape[0] - 1, -1, -1):
        gx_c, gy_c = _world_to_cell_kernel(
            plan_xy[i, 0], plan_xy[i, 1], ox, oy, res, size_x, size_y
        )
        if gx_c >= 0 and _line_clear_kernel(data, cell_x, cell_y, gx_c, gy_c):
            gx = ox + (gx_c + 0.5) * res
            gy = oy + (gy_c + 0.5) * res
            return abs(_normalize_angle_kernel(math.atan2(gy - y, gx - x) - heading))
    return DBL_MAX


@kernel
def _grid_kernel(m: SearchMap, g: int, mx: int, my: int) -> float:
    """Cell ``(mx, my)`` of the path (``g`` 0) or goal (1) grid, its search run as far as it
    needs: the value the complete grid holds."""
    size_y, size_x = m.data.shape
    c = (my + 1) * (size_x + 2) + mx + 1
    if m.flags[g, c] & MARKED:
        return float(m.dist[g, c])
    obstacle = float(size_x * size_y)
    return _read_kernel(m.dist, m.flags, m.queue, m.state, g, size_x + 2, obstacle, mx, my)


@kernel
def _block_shift_kernel(size_x: int, size_y: int, block_max: NDArray[np.uint8]) -> int:
    """The smallest shift whose block counts give ``block_max``'s shape.

    A smaller shift with the same counts maps every cell to the same block, so it is as good.
    """
    for shift in range(63):
        rows = (size_y + (1 << shift) - 1) >> shift
        cols = (size_x + (1 << shift) - 1) >> shift
        if rows == block_max.shape[0] and cols == block_max.shape[1]:
            return shift
    return -1


@kernel
def _ramp_kernel(vg: float, vi: float, a_max: float, dt: float) -> float:
    if vg - vi >= 0:
        return min(vg, vi + a_max * dt)
    return max(vg, vi - a_max * dt)


@kernel
def _tp_cost_kernel(
    cfg: RolloutConfig, occ: float, path_dist: float, goal_dist: float, heading_diff: float
) -> float:
    """generateTrajectory's cost expression (non-decreasing in ``occ`` when occdist_scale >= 0)."""
    heading_scoring = cfg.heading_scoring
    c_o, b_p, b_g = cfg.occdist_scale, cfg.path_distance_bias, cfg.goal_distance_bias
    if heading_scoring:
        return c_o * occ + b_p * path_dist + 0.3 * heading_diff + goal_dist * b_g
    return b_p * path_dist + goal_dist * b_g + c_o * occ


@kernel
def _tp_poses_kernel(
    start: F64, vel: F64, sample: F64, cfg: RolloutConfig, n: int, traj: F64, trig: F64,
    update: NDArray[np.bool_], known: bool,
) -> int:  # fmt: skip
    """generateTrajectory's ``n`` poses from ``start`` (x, y, th) at odometry ``vel`` toward
    ``sample``, into ``traj`` (with each pose's cos and sin of th in ``trig``), as the original
    integrates them. ``update[k]``: pose k sets the path and goal distances (every pose, or with
    heading_scoring those whose time lies in [hst, hst + dt)). Returns the last such pose, or -1.

    With ``known``, ``traj[:, 2]`` and ``trig`` already hold the headings and their cos and sin
    (an earlier sample's with the same w and step count: the heading does not depend on vx or
    vy), and only x and y are integrated.
    """
    acc_x, acc_y, acc_th = cfg.acc_x, cfg.acc_y, cfg.acc_theta
    sim_time = cfg.sim_time
    hst = cfg.heading_scoring_timestep
    heading_scoring = cfg.heading_scoring
    vx_s, vy_s, w_s = sample[0], sample[1], sample[2]
    dt = sim_time / n
    t = 0.0
    x, y, th = start[0], start[1], start[2]
    vx, vy, w = vel[0], vel[1], vel[2]
    cos_th = math.cos(th)
    sin_th = math.sin(th)
    trig_th = th
    scored = -1
    for k in range(n):
        if known:
            th = traj[k, 2]
            cos_th = trig[k, 0]
            sin_th = trig[k, 1]
        elif th != trig_th:
            cos_th = math.cos(th)
            sin_th = math.sin(th)
            trig_th = th
        traj[k, 0] = x
        traj[k, 1] = y
        traj[k, 2] = th
        trig[k, 0] = cos_th
        trig[k, 1] = sin_th
        update[k] = not heading_scoring or (t >= hst and t < hst + dt)
        if update[k]:
            scored = k
        vx = _ramp_kernel(vx_s, vx, acc_x, dt)
        vy = _ramp_kernel(vy_s, vy, acc_y, dt)
        w = _ramp_kernel(w_s, w, acc_th, dt)
        if vy == 0.0:
            # vy * cos(pi/2 + th) is a zero: skipping it changes at most the sign of a zero.
            nx = x + (vx * cos_th) * dt
            ny = y + (vx * sin_th) * dt
        else:
            nx = x + (vx * cos_th + vy * math.cos(math.pi / 2 + th)) * dt
            ny = y + (vx * sin_th + vy * math.sin(math.pi / 2 + th)) * dt
        th = th + w * dt
        x = nx
        y = ny
        t += dt
    return scored


@kernel
def _tp_end_terms_kernel(
    m: SearchMap, cfg: RolloutConfig, traj: F64, scored: int
) -> tuple[float, float, bool]:
    """(path_dist, goal_dist) a legal rollout of the poses ``traj`` ends with, and False when
    it cannot be legal (the pose they come from is off the map or has no path)."""
    res, ox, oy = m.resolution, m.origin_x, m.origin_y
    simple_attractor = cfg.simple_attractor
    size_y, size_x = m.data.shape
    k = traj.shape[0] - 1 if simple_attractor else scored
    if k < 0:
        return 0.0, 0.0, True
    cx, cy = _world_to_cell_kernel(traj[k, 0], traj[k, 1], ox, oy, res, size_x, size_y)
    if cx < 0:
        return 0.0, 0.0, False
    if simple_attractor:
        gdx = traj[k, 0] - cfg.goal_x
        gdy = traj[k, 1] - cfg.goal_y
        return 0.0, gdx * gdx + gdy * gdy, True
    path_end = _grid_kernel(m, 0, cx, cy)
    goal_end = _grid_kernel(m, 1, cx, cy)
    impossible = cfg.impossible_cost
    return path_end, goal_end, not (impossible <= goal_end or impossible <= path_end)


@kernel
def _tp_check_kernel(
    m: SearchMap, cfg: RolloutConfig, reach: NDArray[np.uint8], reach_x: int, reach_y: int,
    traj: F64, trig: F64, update: NDArray[np.bool_], n: int, scored: int, terms: F64,
    bound: float,
) -> tuple[float, int, int]:  # fmt: skip
    """generateTrajectory's checks and cost of the ``n`` poses ``traj`` made by
    ``_tp_poses_kernel`` (with its ``trig``, ``update`` and ``scored``): see
    ``_tp_rollout_kernel``. ``reach[j, i]`` is the footprint's reach (``_reach_max_kernel``)
    from cell ``(reach_x + i, reach_y + j)``: a pose whose cell holds less than 254 and at
    most the floor needs no outline; a pose outside ``reach`` (an empty one: every pose) looks
    at its outline."""
    data, res, ox, oy = m.data, m.resolution, m.origin_x, m.origin_y
    fx, fy, block_max = m.fx, m.fy, m.block_max
    size_y, size_x = data.shape
    block_shift = _block_shift_kernel(size_x, size_y, block_max)
    reach_h, reach_w = reach.shape
    dist, flags, width = m.dist, m.flags, size_x + 2
    vertex_cells = np.empty((fx.shape[0], 2), dtype=np.int64)
    c_o = cfg.occdist_scale
    impossible = cfg.impossible_cost
    heading_scoring = cfg.heading_scoring
    simple_attractor = cfg.simple_attractor
    path_end, goal_end, possible = _tp_end_terms_kernel(m, cfg, traj[:n], scored)
    prune = c_o >= 0.0 and bound < math.inf
    low = _tp_cost_kernel(cfg, 0.0, path_end, goal_end, 0.0)
    # a rollout that cannot be legal only needs its first illegal pose found
    exact = not (prune and (not possible or low >= bound))
    path_dist = 0.0
    goal_dist = 0.0
    occ = 0.0
    heading_diff = 0.0
    for k in range(n):
        x, y, th = traj[k, 0], traj[k, 1], traj[k, 2]
        cx, cy = _world_to_cell_kernel(x, y, ox, oy, res, size_x, size_y)
        if cx < 0:
            return -1.0, OFF_MAP, k
        centre = float(data[cy, cx])
        # Legality alone: nothing below the lethal cost is looked for.
        floor = max(occ, centre) if exact else 253.0
        rx, ry = cx - reach_x, cy - reach_y
        near = float(reach[ry, rx]) if 0 <= rx < reach_w and 0 <= ry < reach_h else 255.0
        if near < 254.0 and near <= floor:
            # no cell the outline can touch is lethal, unknown or above the floor
            f = floor
        else:
            f = _footprint_cost_scratch_kernel(
                data, block_max, block_shift, res, ox, oy, fx, fy, x, y, th, trig[k, 0],
                trig[k, 1], floor, vertex_cells,
            )  # fmt: skip
            if f < 0.0:
                return -1.0, (OFF_MAP if f == -3.0 else COLLISION), k
        if exact:
            occ = max(max(occ, f), centre)
        if simple_attractor:
            gdx = x - cfg.goal_x
            gdy = y - cfg.goal_y
            goal_dist = gdx * gdx + gdy * gdy
        elif update[k]:
            if heading_scoring:
                heading_diff = _tp_heading_diff_kernel(m, cx, cy, x, y, th)
            # the grids' values inline: a call per pose would pass (and count references to)
            # every array of ``m``
            c = (cy + 1) * width + cx + 1
            if flags[0, c] & MARKED:
                path_dist = dist[0, c]
            else:
                path_dist = _read_kernel(dist, flags, m.queue, m.state, 0, width, impossible,
                                         cx, cy)  # fmt: skip
            if flags[1, c] & MARKED:
                goal_dist = dist[1, c]
            else:
                goal_dist = _read_kernel(dist, flags, m.queue, m.state, 1, width, impossible,
                                         cx, cy)  # fmt: skip
            if impossible <= goal_dist or impossible <= path_dist:
                return -2.0, NO_PATH, k
        if exact and prune:
            low = _tp_cost_kernel(cfg, occ, path_end, goal_end, heading_diff)
            exact = low < bound
    terms[0] = path_dist
    terms[1] = goal_dist
    terms[3] = heading_diff
    if not exact:
        terms[2] = math.nan
        return math.nan, KEPT, n
    terms[2] = occ
    return (
        _tp_cost_kernel(cfg, occ, path_dist, goal_dist, heading_diff),
        KEPT,
        n,
    )


@kernel
def _tp_rollout_kernel(
    m: SearchMap,
    cfg: RolloutConfig,
    start: F64,
    vel: F64,
    sample: F64,
    traj: F64,
    terms: F64,
    bound: float,
) -> tuple[float, int, int]:
    """generateTrajectory. Returns (cost, status, points stored in ``traj``); ``terms`` gets
    (path_dist, goal_dist, occ_cost, heading_diff) when the rollout is legal.

    ``start`` = (x, y, th), ``vel`` = odometry (vx, vy, w), ``sample`` = (vx, vy, w); ``m``
    and ``cfg``: :mod:`.scene`. The block shift of ``m.block_max`` is read back from the shapes
    (a global would be frozen into numba's on-disk cache of every caller).

    ``bound``: the cost the caller needs beaten (``inf``: every cost is needed). Once the cost
    is known to be at least ``bound`` (the terms known so far put into the cost expression,
    which never decreases as the footprint cost grows), only legality is checked from there on
    (no footprint cost below a lethal cell is looked for): a legal rollout then returns cost
    NaN, status KEPT, and NaN as its occ_cost term. Statuses and stored points do not depend
    on ``bound``.
    """
    n = _tp_steps_kernel(sample[0], sample[1], sample[2], cfg)
    trig = np.empty((n, 2))
    update = np.empty(n, dtype=np.bool_)
    # First the poses alone (they do not depend on the costmap), with each one's trig.
    scored = _tp_poses_kernel(start, vel, sample, cfg, n, traj, trig, update, False)
    no_reach = np.zeros((0, 0), dtype=np.uint8)
    return _tp_check_kernel(m, cfg, no_reach, 0, 0, traj, trig, update, n, scored, terms, bound)


@kernel
def _tp_steps_all_kernel(samples: F64, cfg: RolloutConfig) -> NDArray[np.int64]:
    """The step count of every sample (the rollout buffer's layout)."""
    out = np.empty(samples.shape[0], dtype=np.int64)
    for i in range(samples.shape[0]):
        out[i] = _tp_steps_kernel(samples[i, 0], samples[i, 1], samples[i, 2], cfg)
    return out


def _vector3(name: str, value: ArrayLike) -> F64:
    v = np.ascontiguousarray(value, dtype=np.float64)
    if v.shape != (3,):
        msg = f"{name} must be 3 values, got shape {v.shape}"
        raise ValueError(msg)
    return v


@dataclass(frozen=True, slots=True)
class Rollout:
    """One generateTrajectory: its cost (negative when illegal: -1 off the map or a collision,
    -2 no path), its :class:`~dwatune.types.SampleStatus` value, the poses simulated up to the
    first illegal one (T, 3) and the terms (path_dist, goal_dist, occ_cost, heading_diff) of a
    legal one (NaN otherwise)."""

    cost: float
    status: int
    poses: F64
    terms: F64


def rollout(
    m: RolloutMap | SearchMap,
    cfg: RolloutConfig,
    start: ArrayLike,
    velocity: ArrayLike,
    sample: ArrayLike,
    bound: float = math.inf,
) -> Rollout:
    """generateTrajectory of ``sample`` (vx, vy, w) from ``start`` (x, y, th) at the odometry
    ``velocity`` on the tick's map ``m`` (complete grids or searched ones); with a finite
    ``bound`` a legal rollout whose cost is found to reach it is returned KEPT with cost NaN
    (see ``_tp_rollout_kernel``)."""
    searched = m if isinstance(m, SearchMap) else search_map(m)
    smp = _vector3("sample", sample)
    n = int(_tp_steps_kernel(smp[0], smp[1], smp[2], cfg))
    traj = np.empty((n, 3))
    terms = np.full(4, np.nan)
    cost, status, k = _tp_rollout_kernel(
        searched, cfg, _vector3("start", start), _vector3("velocity", velocity), smp, traj, terms,
        float(bound),
    )  # fmt: skip
    return Rollout(float(cost), int(status), traj[:k].copy(), terms)
