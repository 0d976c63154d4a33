"""Plain-Python Revisited DWA: the 3-D sample loop, the along-plan goal seeds, and the search
(every sample rolled out by TrajectoryPlanner's generateTrajectory, the first least cost kept).
"""

from __future__ import annotations

import math

import numpy as np

from tests.reference.footprint_cost import bresenham, footprint_cost, world_to_cell

KEPT, NO_MOTION, COLLISION, OFF_MAP, NO_PATH = 0, 3, 4, 5, 6


def lateral_half_width(limits, vx: float) -> float:
    """local_MAX_Vy at ``vx``: on the two half-ellipses, or MAX_Vy for the rectangle."""
    top = limits.lateral_axis
    if not limits.ellipse:
        return top
    axis = limits.forward_axis if vx >= 0.0 else limits.backward_axis
    ratio = vx / axis if axis > 0.0 else (0.0 if vx == 0.0 else math.inf)
    return top * math.sqrt(max(0.0, 1.0 - ratio * ratio))


def sample_loop(limits, max_vel_x: float, max_vel_y: float, max_vel_theta: float):
    """Algorithm 5.4's loops, one (vx, vy, w, moving) tuple per sample, in loop order."""
    nx, ny, nw = limits.vx_samples, limits.vy_samples, limits.vtheta_samples
    dvx = (limits.max_vx - limits.min_vx) / (nx - 1) if nx > 1 else 0.0
    dw = (limits.max_w - limits.min_w) / (nw - 1) if nw > 1 else 0.0
    out = []
    vx = limits.min_vx
    for _ in range(nx):
        half = lateral_half_width(limits, vx)
        lo = min(max(-half, limits.min_vy), half)
        hi = max(min(half, limits.max_vy), -half)
        dvy = (hi - lo) / (ny - 1) if ny > 1 else 0.0
        vy = lo
        for _ in range(ny):
            w = limits.min_w
            for _ in range(nw):
                still = (
                    abs(vx) <= max_vel_x / 100.0
                    and abs(vy) <= max_vel_y / 100.0
                    and abs(w) <= max_vel_theta / 100.0
                )
                out.append((vx, vy, w, not still))
                w += dw
            vy += dvy
        vx += dvx
    return out


def along_plan_seeds(data: np.ndarray, res: float, ox: float, oy: float, plan):
    """Seeds of the first on-map, non-unknown run, each with its length to go in cells."""
    size_y, size_x = data.shape
    run: list[int] = []
    cells: list[tuple[int, int]] = []
    for i, p in enumerate(plan):
        c = world_to_cell(float(p[0]), float(p[1]), ox, oy, res, size_x, size_y)
        if c is not None and data[c[1], c[0]] != 255:
            run.append(i)
            cells.append(c)
        elif run:
            break
    values = [0.0] * len(run)
    for j in range(len(run) - 2, -1, -1):
        a, b = plan[run[j]], plan[run[j + 1]]
        dx, dy = float(b[0]) - float(a[0]), float(b[1]) - float(a[1])
        values[j] = values[j + 1] + math.sqrt(dx * dx + dy * dy) / res
    return cells, values


def normalize_angle(a: float) -> float:
    """angles::normalize_angle (fmod based)."""
    two_pi = 2.0 * math.pi
    a = math.fmod(math.fmod(a, two_pi) + two_pi, two_pi)
    return a - two_pi if a > math.pi else a


def clear_line(data, a, b) -> bool:
    """TrajectoryPlanner::lineCost >= 0: no 253, 254 or 255 cell on the line."""
    return all(int(data[y, x]) < 253 for x, y in bresenham(a[0], a[1], b[0], b[1]))


def heading_diff(data, res, ox, oy, plan_xy, cell, x: float, y: float, heading: float) -> float:
    """|angle| to the farthest plan cell seen along a clear line (no 253-255), else DBL_MAX."""
    size_y, size_x = data.shape
    for px, py in reversed(list(plan_xy)):
        goal = world_to_cell(float(px), float(py), ox, oy, res, size_x, size_y)
        if goal is not None and clear_line(data, cell, goal):
            gx, gy = ox + (goal[0] + 0.5) * res, oy + (goal[1] + 0.5) * res
            return abs(normalize_angle(math.atan2(gy - y, gx - x) - heading))
    return 1.7976931348623157e308


def ramp(goal: float, v: float, acc: float, dt: float) -> float:
    """computeNewVelocity."""
    if goal - v >= 0:
        return min(goal, v + acc * dt)
    return max(goal, v - acc * dt)


def rollout(data, res, ox, oy, vertices, path_grid, goal_grid, plan_xy, start, vel, sample, c):
    """generateTrajectory: (cost, status, poses, terms); ``c`` is a dict of the settings."""
    size_y, size_x = data.shape
    vx_s, vy_s, w_s = (float(v) for v in sample)
    t_sim = c["sim_time"]
    if c["heading_scoring"]:
        n = int(t_sim / c["sim_granularity"] + 0.5)
    else:  # the angular term is not multiplied by sim_time in the original
        n = int(max(math.hypot(vx_s, vy_s) * t_sim / c["sim_granularity"],
                    abs(w_s) / c["angular_sim_granularity"]) + 0.5)  # fmt: skip
    n = max(n, 1)
    dt = t_sim / n
    x, y, th = (float(v) for v in start)
    vx, vy, w = (float(v) for v in vel)
    path = goal = occ = head = 0.0
    poses = []
    t = 0.0
    for _ in range(n):
        cell = world_to_cell(x, y, ox, oy, res, size_x, size_y)
        if cell is None:
            return -1.0, OFF_MAP, poses, None
        f = footprint_cost(data, res, ox, oy, vertices, x, y, th)
        if f < 0:
            return -1.0, OFF_MAP if f == -3.0 else COLLISION, poses, None
        occ = max(occ, f, float(data[cell[1], cell[0]]))
        if c["simple_attractor"]:
            dx, dy = x - float(c["goal_x"]), y - float(c["goal_y"])
            goal = dx * dx + dy * dy
        elif not c["heading_scoring"] or c["hst"] <= t < c["hst"] + dt:
            if c["heading_scoring"]:
                head = heading_diff(data, res, ox, oy, plan_xy, cell, x, y, th)
            path = float(path_grid[cell[1], cell[0]])
            goal = float(goal_grid[cell[1], cell[0]])
            if goal >= c["impossible"] or path >= c["impossible"]:
                return -2.0, NO_PATH, poses, None
        poses.append((x, y, th))
        vx = ramp(vx_s, vx, c["acc_x"], dt)
        vy = ramp(vy_s, vy, c["acc_y"], dt)
        w = ramp(w_s, w, c["acc_th"], dt)
        nx = x + (vx * math.cos(th) + vy * math.cos(math.pi / 2 + th)) * dt
        ny = y + (vx * math.sin(th) + vy * math.sin(math.pi / 2 + th)) * dt
        x, y, th = nx, ny, th + w * dt
        t += dt
    bp, bg, co = c["b_p"], c["b_g"], c["c_o"]
    if c["heading_scoring"]:
        cost = co * occ + bp * path + 0.3 * head + goal * bg
    else:
        cost = bp * path + goal * bg + co * occ
    return cost, KEPT, poses, (path, goal, occ, head)


def search(data, res, ox, oy, vertices, path_grid, goal_grid, plan_xy, start, vel, samples,
           moving, c):  # fmt: skip
    """Every moving sample rolled out in order; (statuses, totals, best index, best poses)."""
    statuses, totals = [], []
    best, best_cost, best_poses = -1, -1.0, None
    for i, (sample, move) in enumerate(zip(samples, moving, strict=True)):
        if not move:
            statuses.append(NO_MOTION)
            totals.append(math.nan)
            continue
        cost, status, poses, _ = rollout(data, res, ox, oy, vertices, path_grid, goal_grid,
                                         plan_xy, start, vel, sample, c)  # fmt: skip
        statuses.append(status)
        totals.append(cost if status == KEPT else math.nan)
        if status == KEPT and cost >= 0 and (best < 0 or cost < best_cost):
            best, best_cost, best_poses = i, cost, poses
    return statuses, totals, best, best_poses


def least_cost(path_grid, goal_grid, res, ox, oy, start, vel, sample, c) -> float:
    """The least cost a legal rollout of ``sample`` can have: every pose made (legal or not),
    the cost of the distances at the pose they come from with occ_cost and heading_diff 0;
    inf when that pose is off the map or has no path."""
    size_y, size_x = path_grid.shape
    vx_s, vy_s, w_s = (float(v) for v in sample)
    t_sim = c["sim_time"]
    if c["heading_scoring"]:
        n = int(t_sim / c["sim_granularity"] + 0.5)
    else:
        n = int(max(math.hypot(vx_s, vy_s) * t_sim / c["sim_granularity"],
                    abs(w_s) / c["angular_sim_granularity"]) + 0.5)  # fmt: skip
    n = max(n, 1)
    dt = t_sim / n
    x, y, th = (float(v) for v in start)
    vx, vy, w = (float(v) for v in vel)
    t = 0.0
    end = None
    for _ in range(n):
        if c["simple_attractor"] or not c["heading_scoring"] or c["hst"] <= t < c["hst"] + dt:
            end = (x, y)
        vx = ramp(vx_s, vx, c["acc_x"], dt)
        vy = ramp(vy_s, vy, c["acc_y"], dt)
        w = ramp(w_s, w, c["acc_th"], dt)
        nx = x + (vx * math.cos(th) + vy * math.cos(math.pi / 2 + th)) * dt
        ny = y + (vx * math.sin(th) + vy * math.sin(math.pi / 2 + th)) * dt
        x, y, th = nx, ny, th + w * dt
        t += dt
    path = goal = 0.0
    if end is not None:
        cell = world_to_cell(end[0], end[1], ox, oy, res, size_x, size_y)
        if cell is None:
            return math.inf
        if c["simple_attractor"]:
            dx, dy = end[0] - float(c["goal_x"]), end[1] - float(c["goal_y"])
            goal = dx * dx + dy * dy
        else:
            path = float(path_grid[cell[1], cell[0]])
            goal = float(goal_grid[cell[1], cell[0]])
            if goal >= c["impossible"] or path >= c["impossible"]:
                return math.inf
    return c["b_p"] * path + goal * c["b_g"]


def skipped(lows, totals, best: int) -> list[bool]:
    """Which moving samples a search rolled out from the least possible cost up leaves unseen:
    those that cannot be legal (bound inf), and, when a best exists, those whose (bound, index)
    comes after the best's (cost, index)."""
    out = []
    for i, low in enumerate(lows):
        if low is None:
            out.append(False)
        elif low == math.inf:
            out.append(True)
        elif best >= 0:
            out.append((low, i) > (totals[best], best))
        else:
            out.append(False)
    return out
