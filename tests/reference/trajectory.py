"""Plain-Python TrajectoryPlanner findBestPath: grids, window, blocks (A)-(E), rollout, scoring.

Written straight from planners.md section 2 and the original's createTrajectories, without any
of the kernels' shortcuts (every footprint outline is rasterised, every trigonometric term is
computed). Angles are handled as in the original (no wrapping of the integrated heading).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from tests.reference import footprint_cost as fpref
from tests.reference import grids as gref


def normalize(a: float) -> float:
    """angles::normalize_angle."""
    two_pi = 2 * math.pi
    a = math.fmod(math.fmod(a, two_pi) + two_pi, two_pi)
    return a - two_pi if a > math.pi else a


@dataclass
class Flags:
    """The oscillation and escape members."""

    rotating_left: bool = False
    rotating_right: bool = False
    strafe_left: bool = False
    strafe_right: bool = False
    stuck_left: bool = False
    stuck_right: bool = False
    stuck_left_strafe: bool = False
    stuck_right_strafe: bool = False
    prev_x: float = 0.0
    prev_y: float = 0.0
    escaping: bool = False
    escape_x: float = 0.0
    escape_y: float = 0.0
    escape_theta: float = 0.0


@dataclass
class Result:
    """One candidate: sample, group, cost and whether it ended legal."""

    vx: float
    vy: float
    w: float
    group: str
    cost: float
    points: list[tuple[float, float, float]] = field(default_factory=list)


class ReferenceTP:
    """findBestPath on plain Python data; ``p`` is a TrajectoryParams, ``h`` the sim period."""

    def __init__(self, p, vertices: np.ndarray, h: float, flags: Flags | None = None) -> None:
        self.p = p
        self.vertices = vertices
        self.h = h
        self.f = flags or Flags()

    def rollout(self, cm, grids, plan, start, vel, sample) -> Result:
        p = self.p
        data, res, ox, oy = cm.data, cm.resolution, cm.origin_x, cm.origin_y
        size_y, size_x = data.shape
        path, goal = grids
        impossible = float(size_x * size_y)
        scale = res if p.meter_scoring else 1.0
        b_p, b_g, c_o = p.path_distance_bias * scale, p.goal_distance_bias * scale, p.occdist_scale
        vx_s, vy_s, w_s = sample
        if p.heading_scoring:
            n = int(p.sim_time / p.sim_granularity + 0.5)
        else:
            vmag = math.hypot(vx_s, vy_s)
            steps = max(vmag * p.sim_time / p.sim_granularity, abs(w_s) / p.angular_sim_granularity)
            n = int(steps + 0.5)
        n = max(n, 1)
        dt = p.sim_time / n
        x, y, th = start
        vx, vy, w = vel
        out = Result(vx_s, vy_s, w_s, "", -1.0)
        path_dist = goal_dist = occ = heading = 0.0
        t = 0.0
        for _ in range(n):
            cell = fpref.world_to_cell(x, y, ox, oy, res, size_x, size_y)
            if cell is None:
                return out
            f = fpref.footprint_cost(data, res, ox, oy, self.vertices, x, y, th)
            if f < 0:
                return out
            occ = max(occ, f, float(data[cell[1], cell[0]]))
            if p.simple_attractor:
                goal_dist = (x - plan[-1][0]) ** 2 + (y - plan[-1][1]) ** 2
            else:
                scored = True
                if p.heading_scoring:
                    if p.heading_scoring_timestep <= t < p.heading_scoring_timestep + dt:
                        heading = self.heading_diff(cm, plan, cell, x, y, th)
                    else:
                        scored = False
                if scored:
                    path_dist = float(path[cell[1], cell[0]])
                    goal_dist = float(goal[cell[1], cell[0]])
                    if goal_dist >= impossible or path_dist >= impossible:
                        out.cost = -2.0
                        return out
            out.points.append((x, y, th))
            vx = ramp(vx_s, vx, p.acc_lim_x, dt)
            vy = ramp(vy_s, vy, p.acc_lim_y, dt)
            w = ramp(w_s, w, p.acc_lim_theta, dt)
            x, y = (
                x + (vx * math.cos(th) + vy * math.cos(math.pi / 2 + th)) * dt,
                y + (vx * math.sin(th) + vy * math.sin(math.pi / 2 + th)) * dt,
            )
            th += w * dt
            t += dt
        if p.heading_scoring:
            out.cost = c_o * occ + b_p * path_dist + 0.3 * heading + goal_dist * b_g
        else:
            out.cost = b_p * path_dist + goal_dist * b_g + c_o * occ
        return out

    def heading_diff(self, cm, plan, cell, x, y, th) -> float:
        size_y, size_x = cm.data.shape
        for px, py, *_ in reversed(plan):
            g = fpref.world_to_cell(px, py, cm.origin_x, cm.origin_y, cm.resolution, size_x, size_y)
            if g is None:
                continue
            line = list(fpref.bresenham(cell[0], cell[1], g[0], g[1]))
            if all(int(cm.data[cy, cx]) < 253 for cx, cy in line):
                gx = cm.origin_x + (g[0] + 0.5) * cm.resolution
                gy = cm.origin_y + (g[1] + 0.5) * cm.resolution
                return abs(normalize(math.atan2(gy - y, gx - x) - th))
        return 1.7976931348623157e308

    def grids(self, cm, plan, pose) -> tuple[np.ndarray, np.ndarray]:
        cells = fpref.footprint_cells(
            cm.data.shape, cm.resolution, cm.origin_x, cm.origin_y, self.vertices, *pose, True
        )
        within = np.zeros(cm.data.shape, dtype=bool)
        for cx, cy in cells:
            within[cy, cx] = True
        dense = gref.densify(plan, cm.resolution)
        seeds = gref.seeds(cm.data, cm.resolution, cm.origin_x, cm.origin_y, dense)
        return gref.bfs(cm.data, seeds, within), gref.bfs(cm.data, seeds[-1:], None)

    def find_best_path(self, cm, plan, pose, vel, y_vels) -> tuple[list[Result], int, float]:
        """Return (candidates tried in order, index of the returned best, its final cost)."""
        p, f = self.p, self.f
        x, y, th = pose
        vx0, _, w0 = vel
        grids = self.grids(cm, plan, pose)
        horizon = self.h if p.dwa else p.sim_time
        top = min(p.max_vel_x, math.hypot(plan[-1][0] - x, plan[-1][1] - y) / p.sim_time)
        vx_max = max(min(top, vx0 + p.acc_lim_x * horizon), p.min_vel_x)
        vx_min = max(p.min_vel_x, vx0 - p.acc_lim_x * horizon)
        w_max = min(p.max_vel_theta, w0 + p.acc_lim_theta * horizon)
        w_min = max(p.min_vel_theta, w0 - p.acc_lim_theta * horizon)
        with np.errstate(divide="ignore", invalid="ignore"):  # one sample: C's x / 0.0
            dvx = float(np.float64(vx_max - vx_min) / np.float64(p.vx_samples - 1))
            dw = float(np.float64(w_max - w_min) / np.float64(p.vtheta_samples - 1))
        tried: list[Result] = []
        best = -1

        def run(sample, group) -> Result:
            r = self.rollout(cm, grids, plan, pose, vel, sample)
            r.group = group
            tried.append(r)
            return r

        def better(r: Result) -> bool:
            return r.cost >= 0 and (best < 0 or r.cost < tried[best].cost)

        if not f.escaping:
            vx = vx_min
            for _ in range(p.vx_samples):
                if better(run((vx, 0.0, 0.0), "forward")):
                    best = len(tried) - 1
                w = w_min
                for _ in range(p.vtheta_samples - 1):
                    if better(run((vx, 0.0, w), "forward")):
                        best = len(tried) - 1
                    w += dw
                vx += dvx
            if p.holonomic_robot:
                for vy in (0.1, -0.1):
                    if better(run((0.1, vy, 0.0), "holonomic")):
                        best = len(tried) - 1
        heading_dist = math.inf
        w = w_min
        for _ in range(p.vtheta_samples):
            lim = max(w, p.min_in_place_vel_theta) if w > 0 else min(w, -p.min_in_place_vel_theta)
            r = run((0.0, 0.0, lim), "in_place")
            ok = r.cost >= 0 and (best < 0 or r.cost <= tried[best].cost or tried[best].vy != 0)
            if ok and (w > dw or w < -dw):
                ahead = self.lookahead(cm, grids[1], r)
                allowed = (w < 0 and not f.stuck_left) or (w > 0 and not f.stuck_right)
                if ahead is not None and ahead < heading_dist and allowed:
                    best = len(tried) - 1
                    heading_dist = ahead
            w += dw
        if best >= 0:
            self.flags_after(tried[best], x, y, th, swapped=False)
            return tried, best, tried[best].cost
        if p.holonomic_robot:
            for vy in y_vels:
                r = run((0.0, vy, 0.0), "lateral")
                if r.cost >= 0 and (best < 0 or r.cost <= tried[best].cost):
                    ahead = self.lookahead(cm, grids[1], r)
                    allowed = (vy > 0 and not f.stuck_left_strafe) or (
                        vy < 0 and not f.stuck_right_strafe
                    )
                    if ahead is not None and ahead < heading_dist and allowed:
                        best = len(tried) - 1
                        heading_dist = ahead
        if best >= 0:
            self.flags_after(tried[best], x, y, th, swapped=True)
            return tried, best, tried[best].cost
        r = run((p.escape_vel, 0.0, 0.0), "escape")
        self.reset(x, y, th, escape_entry=r.cost > -2)
        return tried, len(tried) - 1, 1.0 if r.cost == -1.0 else r.cost

    def lookahead(self, cm, goal, r: Result) -> float | None:
        ex, ey, eth = r.points[-1]
        size_y, size_x = cm.data.shape
        c = fpref.world_to_cell(
            ex + self.p.heading_lookahead * math.cos(eth),
            ey + self.p.heading_lookahead * math.sin(eth),
            cm.origin_x, cm.origin_y, cm.resolution, size_x, size_y,
        )  # fmt: skip
        return None if c is None else float(goal[c[1], c[0]])

    def flags_after(self, r: Result, x: float, y: float, th: float, swapped: bool) -> None:
        f = self.f
        if r.vx <= 0:
            if r.w < 0:
                f.stuck_right |= f.rotating_right
                if swapped:
                    f.rotating_left = True
                else:
                    f.rotating_right = True
            elif r.w > 0:
                f.stuck_left |= f.rotating_left
                if swapped:
                    f.rotating_right = True
                else:
                    f.rotating_left = True
            elif r.vy > 0:
                f.stuck_right_strafe |= f.strafe_right
                if swapped:
                    f.strafe_left = True
                else:
                    f.strafe_right = True
            elif r.vy < 0:
                f.stuck_left_strafe |= f.strafe_left
                if swapped:
                    f.strafe_right = True
                else:
                    f.strafe_left = True
            f.prev_x, f.prev_y = x, y
        self.reset(x, y, th, escape_entry=False)

    def reset(self, x: float, y: float, th: float, escape_entry: bool) -> None:
        f, p = self.f, self.p
        if math.hypot(x - f.prev_x, y - f.prev_y) > p.oscillation_reset_dist:
            for name in (
                "rotating_left", "rotating_right", "strafe_left", "strafe_right",
                "stuck_left", "stuck_right", "stuck_left_strafe", "stuck_right_strafe",
            ):  # fmt: skip
                setattr(f, name, False)
        if escape_entry and not f.escaping:
            f.escape_x, f.escape_y, f.escape_theta, f.escaping = x, y, th, True
        far = math.hypot(x - f.escape_x, y - f.escape_y) > p.escape_reset_dist
        if far or abs(normalize(th - f.escape_theta)) > p.escape_reset_theta:
            f.escaping = False


def ramp(target: float, current: float, acc: float, dt: float) -> float:
    """computeNewVelocity."""
    if target - current >= 0:
        return min(target, current + acc * dt)
    return max(target, current - acc * dt)
