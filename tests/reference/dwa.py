"""Plain-Python DWAPlanner::findBestPath: one sample at a time, as the C++ loops (no numba).

Float32 storage is emulated with ``f32`` wherever the original keeps an ``Eigen::Vector3f``;
the scoring loop is SimpleScoredSamplingPlanner's, early stop included, so the kernels' array
scoring can be checked against the sequential decision.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from tests.reference import grids as ref_grids
from tests.reference.footprint_cost import footprint_cost, world_to_cell


def f32(v: float) -> float:
    """Round to float32, as storing into an Eigen::Vector3f does."""
    return float(np.float32(v))


def velocity_iterator(vmin: float, vmax: float, n: int) -> list[float]:
    """base_local_planner's VelocityIterator."""
    if vmin == vmax:
        return [vmin]
    n = max(2, n)
    step = (vmax - vmin) / (n - 1)
    out = []
    nxt = vmin
    for _ in range(n - 1):
        cur = nxt
        nxt += step
        out.append(cur)
        if cur < 0 and nxt > 0:
            out.append(0.0)
    out.append(vmax)
    return out


def window(p, pos, vel, goal, sim_period) -> tuple[list[float], list[float]]:
    """SimpleTrajectoryGenerator::initialise's velocity bounds (float32)."""
    acc = [f32(p.acc_lim_x), f32(p.acc_lim_y), f32(p.acc_lim_theta)]
    max_x, max_y = p.max_vel_x, p.max_vel_y
    if p.use_dwa:
        horizon = sim_period
    else:
        horizon = p.sim_time
        dist = math.hypot(f32(goal[0] - pos[0]), f32(goal[1] - pos[1]))
        max_x = max(min(max_x, dist / p.sim_time), p.min_vel_x)
        max_y = max(min(max_y, dist / p.sim_time), p.min_vel_y)
    upper = [max_x, max_y, p.max_vel_theta]
    lower = [p.min_vel_x, p.min_vel_y, -p.max_vel_theta]
    hi = [f32(min(upper[i], vel[i] + acc[i] * horizon)) for i in range(3)]
    lo = [f32(max(lower[i], vel[i] - acc[i] * horizon)) for i in range(3)]
    return lo, hi


def samples(p, lo, hi) -> list[tuple[float, float, float]]:
    """The sample product, x outermost."""
    n = [max(1, p.vx_samples), max(1, p.vy_samples), max(1, p.vth_samples)]
    axes = [[f32(v) for v in velocity_iterator(lo[i], hi[i], n[i])] for i in range(3)]
    return [(x, y, w) for x in axes[0] for y in axes[1] for w in axes[2]]


def _ramp(target, current, acc, dt):
    if current < target:
        return f32(min(target, current + acc * dt))
    return f32(max(target, current - acc * dt))


def generate(p, pos, vel, sample):
    """generateTrajectory: ('too_slow' | 'too_fast' | 'no_motion', None) or ('ok', (poses, cmd))."""
    vmag = math.hypot(sample[0], sample[1])
    eps = 1e-4
    if (p.min_vel_trans >= 0 and vmag + eps < p.min_vel_trans) and (
        p.min_vel_theta >= 0 and abs(sample[2]) + eps < p.min_vel_theta
    ):
        return "too_slow", None
    if p.max_vel_trans >= 0 and vmag - eps > p.max_vel_trans:
        return "too_fast", None
    steps = math.ceil(
        max(
            vmag * p.sim_time / p.sim_granularity,
            abs(sample[2]) * p.sim_time / p.angular_sim_granularity,
        )
    )
    if steps == 0:
        return "no_motion", None
    dt = p.sim_time / steps
    acc = [f32(p.acc_lim_x), f32(p.acc_lim_y), f32(p.acc_lim_theta)]
    ramped = [_ramp(sample[i], vel[i], acc[i], dt) for i in range(3)]
    v = list(sample) if p.use_dwa else ramped
    cmd = tuple(v)
    x, y, th = pos
    poses = []
    for _ in range(steps):
        poses.append((x, y, th))
        if not p.use_dwa:
            v = [_ramp(sample[i], v[i], acc[i], dt) for i in range(3)]
        nx = x + (v[0] * math.cos(th) + v[1] * math.cos(math.pi / 2 + th)) * dt
        ny = y + (v[0] * math.sin(th) + v[1] * math.sin(math.pi / 2 + th)) * dt
        x, y, th = f32(nx), f32(ny), f32(th + v[2] * dt)
    return "ok", (poses, cmd)


@dataclass
class Costmap:
    """The costmap as the reference reads it."""

    data: np.ndarray
    res: float
    ox: float
    oy: float

    def cell(self, x, y):
        return world_to_cell(
            x, y, self.ox, self.oy, self.res, self.data.shape[1], self.data.shape[0]
        )


def obstacle(cm: Costmap, p, vertices, poses, cmd) -> float:
    """ObstacleCostFunction::scoreTrajectory."""
    vmag = math.hypot(cmd[0], cmd[1])
    scale = 1.0
    if vmag > p.scaling_speed:
        scale = (
            p.max_scaling_factor * ((vmag - p.scaling_speed) / (p.max_vel_trans - p.scaling_speed))
            + 1.0
        )
    scaled = np.array([[scale * float(vx), scale * float(vy)] for vx, vy in vertices])
    cost = 0.0
    for x, y, th in poses:
        f = footprint_cost(cm.data, cm.res, cm.ox, cm.oy, scaled, x, y, th)
        if f < 0:
            return -6.0
        c = cm.cell(x, y)
        if c is None:
            return -7.0
        occ = max(max(0.0, f), float(cm.data[c[1], c[0]]))
        cost = cost + occ if p.sum_scores else max(cost, occ)
    return cost


def map_grid(cm: Costmap, grid, poses, xshift, stop_on_failure) -> float:
    """MapGridCostFunction::scoreTrajectory with Last aggregation."""
    n = grid.shape[0] * grid.shape[1]
    cost = 0.0
    for x, y, th in poses:
        if xshift != 0.0:
            x, y = x + xshift * math.cos(th), y + xshift * math.sin(th)
        c = cm.cell(x, y)
        if c is None:
            return -4.0
        v = float(grid[c[1], c[0]])
        if stop_on_failure and v == n:
            return -3.0
        if stop_on_failure and v == n + 1:
            return -2.0
        cost = v
    return cost


def oscillation(flags: dict[str, bool], cmd) -> float:
    """OscillationCostFunction::scoreTrajectory."""
    bad = (
        (flags.get("forward_pos_only", False) and cmd[0] < 0)
        or (flags.get("forward_neg_only", False) and cmd[0] > 0)
        or (flags.get("strafe_pos_only", False) and cmd[1] < 0)
        or (flags.get("strafe_neg_only", False) and cmd[1] > 0)
        or (flags.get("rot_pos_only", False) and cmd[2] < 0)
        or (flags.get("rot_neg_only", False) and cmd[2] > 0)
    )
    return -5.0 if bad else 0.0


def grid_of(cm: Costmap, plan, local_goal: bool) -> np.ndarray:
    """MapGrid setTargetCells / setLocalGoal of a plan."""
    cells = ref_grids.seeds(cm.data, cm.res, cm.ox, cm.oy, ref_grids.densify(plan, cm.res))
    if local_goal:
        cells = cells[-1:]
    return ref_grids.bfs(cm.data, cells)


@dataclass
class Result:
    """Every sample with its outcome ('too_slow', ..., or the cost) and the choice."""

    samples: list[tuple[float, float, float]]
    outcome: list[str | float] = field(default_factory=list)
    best: int = -1
    cost: float = -7.0
    command: tuple[float, float, float] = (0.0, 0.0, 0.0)


def find_best_path(
    cm: Costmap, vertices, p, pose, vel, plan, sim_period, flags, early_stop=True
) -> Result:
    """DWAPlanner::updatePlanAndLocalCosts then findBestPath on the (already windowed) plan.

    ``early_stop`` False scores every trajectory completely (the decision is the same).
    """
    pos = [f32(v) for v in pose]
    vel = [f32(v) for v in vel]
    goal = [f32(v) for v in plan[-1]]
    gx, gy = float(plan[-1][0]), float(plan[-1][1])
    fpd = p.forward_point_distance
    sq = (pos[0] - gx) ** 2 + (pos[1] - gy) ** 2
    angle = math.atan2(gy - pos[1], gx - pos[0])
    front = np.array(plan, dtype=float)
    front[-1, 0] = gx + fpd * math.cos(angle)
    front[-1, 1] = gy + fpd * math.sin(angle)
    b_p, b_g = cm.res * p.path_distance_bias, cm.res * p.goal_distance_bias
    align = b_p if sq > fpd * fpd * p.cheat_factor else 0.0
    path_grid, goal_grid = grid_of(cm, plan, False), grid_of(cm, plan, True)
    front_grid = grid_of(cm, front, True)
    lo, hi = window(p, pos, vel, goal, sim_period)
    res = Result(samples(p, lo, hi))
    best = -1.0
    for i, s in enumerate(res.samples):
        why, traj = generate(p, pos, vel, s)
        if traj is None:
            res.outcome.append(why)
            continue
        poses, cmd = traj
        critics = [
            (1.0, lambda poses=poses, cmd=cmd: oscillation(flags, cmd)),
            (p.occdist_scale, lambda poses=poses, cmd=cmd: obstacle(cm, p, vertices, poses, cmd)),
            (b_g, lambda poses=poses: map_grid(cm, front_grid, poses, fpd, False)),
            (align, lambda poses=poses: map_grid(cm, path_grid, poses, fpd, False)),
            (b_p, lambda poses=poses: map_grid(cm, path_grid, poses, 0.0, True)),
            (b_g, lambda poses=poses: map_grid(cm, goal_grid, poses, 0.0, True)),
            (p.twirling_scale, lambda cmd=cmd: abs(cmd[2])),
        ]
        total = 0.0
        for scale, critic in critics:
            if scale == 0:
                continue
            c = critic()
            if c < 0:
                total = c
                break
            total += c * scale if c != 0 else c
            if early_stop and best > 0 and total > best:
                break
        res.outcome.append(total)
        if total >= 0 and (best < 0 or total < best):
            best, res.best, res.command = total, i, cmd
    res.cost = best if res.best >= 0 else -7.0
    return res
