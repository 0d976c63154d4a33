"""navfn's global planner (ros-planning/navigation noetic ``navfn``) on the inflated map.

As ``NavfnROS::makePlan`` does it: the robot's cell is cleared; every cost ``v < 253`` becomes
``50 + 3 v`` (``COST_NEUTRAL``, ``COST_FACTOR``), capped at 253; unknown (255) becomes 253
(``allow_unknown``); 253 and 254 become the obstacle value 254, as does the map's outer ring.
The potential grows from the robot's cell (potential 0) with navfn's planar-wave update (the
quadratic interpolation between the two lowest 4-neighbours) in its breadth-first priority
blocks (threshold from 254, raised by 100 when a block empties; blocks of at most 10 000
cells, further pushes dropped), at most ``max(nx ny / 20, nx + ny)`` cycles, stopping once the
goal's cell has a potential. The path runs from the goal's cell down the potential to the
robot (navfn's ``calcPath``, at most ``4 nx`` steps) and is returned robot first.

Where this differs from the original: the path always follows the grid (navfn's fallback
branch: the lowest of the 8 neighbours, compared as floats; navfn interpolates the gradient
where every neighbour has a potential), so the poses lie on cell corners
(``origin + index * resolution``: navfn's ``mapToWorld`` has no half-cell offset). Every pose
has yaw 0 but the last, which is the goal pose itself, as ``NavfnROS`` appends it.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from dwatune._jit import kernel
from dwatune.errors import DwatuneError
from dwatune.types import F64, Costmap

U8 = NDArray[np.uint8]
F32 = NDArray[np.float32]
I64 = NDArray[np.int64]

COST_NEUTRAL = 50
COST_FACTOR = 3
COST_OBS = 254
COST_OBS_ROS = 253
COST_UNKNOWN_ROS = 255
POT_HIGH = 1.0e10
PRIORITYBUFSIZE = 10000
INVSQRT2 = 0.707106781


class NoPathError(DwatuneError):
    """The global planner finds no path from the start to the goal."""


def _cost_table(allow_unknown: bool) -> U8:
    """navfn's cost of each costmap value 0..255 (``setCostmap``)."""
    v = np.arange(256, dtype=np.int64)
    table = np.where(
        v < COST_OBS_ROS, np.minimum(COST_NEUTRAL + COST_FACTOR * v, COST_OBS - 1), COST_OBS
    )
    if allow_unknown:
        table[COST_UNKNOWN_ROS] = COST_OBS - 1
    return table.astype(np.uint8)


_TABLES = {flag: _cost_table(flag) for flag in (False, True)}


def navfn_costs(costs: U8, allow_unknown: bool = True) -> U8:
    """navfn's cost array from a costmap's costs (``setCostmap`` and the outer ring of
    ``setupNavFn``), same shape."""
    out = _TABLES[allow_unknown][costs]
    out[0, :] = out[-1, :] = out[:, 0] = out[:, -1] = COST_OBS
    return out


@kernel
def _potential_kernel(cost: U8, nx: int, ny: int, source: int, target: int, pot: F32) -> bool:
    """navfn's ``setupNavFn`` and ``propNavFnDijkstra(cycles, atStart=true)`` from ``source``;
    True if the cycles did not run out.

    One flat loop (navfn's ``updateCell`` and ``push`` written in place): calls into helper
    kernels that take arrays cost reference counting on every cell."""
    ns = nx * ny
    pot[:] = np.float32(POT_HIGH)
    pending = np.zeros(ns, np.bool_)
    # Rows of ``blocks``: the current, next and overflow priority blocks, swapped by index.
    blocks = np.empty((3, PRIORITYBUFSIZE), np.int64)
    ends = np.zeros(3, np.int64)
    cur, nxt, over = 0, 1, 2
    cur_t = np.float32(COST_OBS)
    pri_inc = np.float32(2 * COST_NEUTRAL)
    pot[source] = 0.0
    for m in (source + 1, source - 1, source - nx, source + nx):
        if 0 <= m < ns and not pending[m] and cost[m] < COST_OBS:
            blocks[cur, ends[cur]] = m
            ends[cur] += 1
            pending[m] = True
    cycles = max(nx * ny // 20, nx + ny)
    cycle = 0
    while cycle < cycles:
        if ends[cur] == 0 and ends[nxt] == 0:
            break
        for i in range(ends[cur]):
            pending[blocks[cur, i]] = False
        for i in range(ends[cur]):
            n = blocks[cur, i]
            left, right, up, down = pot[n - 1], pot[n + 1], pot[n - nx], pot[n + nx]
            tc = left if left < right else right
            ta = up if up < down else down
            if cost[n] >= COST_OBS:
                continue
            hf = np.float32(cost[n])
            dc = np.float32(tc - ta)
            if dc < 0:
                dc = np.float32(-dc)
                ta = tc
            if dc >= hf:
                new = np.float32(ta + hf)
            else:
                # In double, as the C++ (its constants are doubles), however numpy promotes.
                d = float(np.float32(dc / hf))
                v = np.float32(-0.2301 * d * d + 0.5307 * d + 0.7040)
                new = np.float32(ta + np.float32(hf * v))
            if not new < pot[n]:
                continue
            pot[n] = new
            to = nxt if new < cur_t else over
            for m in (n - 1, n + 1, n - nx, n + nx):
                if pot[m] > np.float32(new + np.float32(INVSQRT2 * float(cost[m]))) and (
                    0 <= m < ns
                    and not pending[m]
                    and cost[m] < COST_OBS
                    and ends[to] < PRIORITYBUFSIZE
                ):
                    blocks[to, ends[to]] = m
                    ends[to] += 1
                    pending[m] = True
        cur, nxt = nxt, cur
        ends[nxt] = 0
        if ends[cur] == 0:
            cur_t = np.float32(cur_t + pri_inc)
            cur, over = over, cur
            ends[over] = 0
        cycle += 1
        if pot[target] < POT_HIGH:
            break
    return cycle < cycles


@kernel
def _descend_kernel(pot: F32, nx: int, ny: int, start: int, source: int, out: I64) -> int:
    """Cells from ``start`` down the potential to ``source`` (navfn's grid-following
    ``calcPath``, at most ``len(out)`` steps); the count, 0 when it fails."""
    ns = nx * ny
    stc = start
    n = 0
    while n < out.shape[0]:
        if pot[stc] < COST_NEUTRAL:
            out[n] = source
            return n + 1
        if stc < nx or stc > ns - nx:
            return 0
        out[n] = stc
        n += 1
        best, best_p = stc, pot[stc]
        for off in (-nx - 1, -nx, -nx + 1, -1, 1, nx - 1, nx, nx + 1):
            c = stc + off
            if pot[c] < best_p:
                best, best_p = c, pot[c]
        if best == stc:
            return 0
        stc = best
    return 0


def potential(cost: U8, source: tuple[int, int], target: tuple[int, int]) -> F32:
    """navfn's potential (ny, nx) from ``source`` ``(mx, my)`` on navfn costs ``cost``
    (:func:`navfn_costs`), grown until ``target`` has one."""
    c = np.ascontiguousarray(cost, dtype=np.uint8)
    if c.ndim != 2 or c.shape[0] < 3 or c.shape[1] < 3:
        msg = f"navfn costs must be (ny, nx) with at least 3 x 3 cells, got {c.shape}"
        raise ValueError(msg)
    ny, nx = c.shape
    for name, (mx, my) in (("source", source), ("target", target)):
        if not (0 <= mx < nx and 0 <= my < ny):
            msg = f"{name} cell {(mx, my)} is outside the {nx} x {ny} grid"
            raise ValueError(msg)
    pot = np.empty(nx * ny, np.float32)
    s = source[1] * nx + source[0]
    t = target[1] * nx + target[0]
    _potential_kernel(c.reshape(-1), nx, ny, s, t, pot)
    return pot.reshape(ny, nx)


def descend(pot: F32, start: tuple[int, int], source: tuple[int, int]) -> I64:
    """Cells (K, 2) ``(mx, my)`` from ``start`` down ``pot`` to ``source``; empty if none."""
    p = np.ascontiguousarray(pot, dtype=np.float32)
    ny, nx = p.shape
    out = np.empty(4 * nx, np.int64)
    k = _descend_kernel(
        p.reshape(-1), nx, ny, start[1] * nx + start[0], source[1] * nx + source[0], out
    )
    flat = out[:k]
    return np.stack([flat % nx, flat // nx], axis=1)


def _cell(costmap: Costmap, x: float, y: float) -> tuple[int, int] | None:
    return costmap.world_to_cell(x, y)


def make_plan(
    costmap: Costmap,
    start: F64,
    goal: F64,
    allow_unknown: bool = True,
    shown: tuple[F64, F64] | None = None,
    costs: U8 | None = None,
) -> F64:
    """navfn's plan (K, 3) from ``start`` to ``goal`` (``[x, y, yaw]`` in ``costmap``'s frame)
    on the inflated ``costmap``. Raises NoPathError, naming the reason and the start and goal
    (as ``shown``, e.g. in another frame, when given). ``costs``, when given, is
    ``navfn_costs(costmap.data, allow_unknown)`` computed once for many plans."""
    if costs is None:
        costs = navfn_costs(costmap.data, allow_unknown)
    s, g = _end_cells(costmap, start, goal, shown)
    return _poses(costmap, _plan_cells(costmap, costs, s, g, start, goal, shown), goal)


class Navfn:
    """navfn on one global costmap that does not change: :func:`make_plan`'s plans, the
    costs computed once. A plan depends only on the robot's and the goal's cells, so a
    replan from the same cells (move_base replans at ``planner_frequency`` while the robot
    moves a fraction of a cell) reuses the last plan's cells."""

    def __init__(self, costmap: Costmap, allow_unknown: bool = True) -> None:
        self.costmap = costmap
        self.costs = navfn_costs(costmap.data, allow_unknown)
        self._last: tuple[tuple[int, int], tuple[int, int], I64] | None = None

    def plan(self, start: F64, goal: F64, shown: tuple[F64, F64] | None = None) -> F64:
        """:func:`make_plan` from ``start`` to ``goal`` on this costmap."""
        s, g = _end_cells(self.costmap, start, goal, shown)
        if self._last is not None and self._last[:2] == (s, g):
            cells = self._last[2]
        else:
            cells = _plan_cells(self.costmap, self.costs, s, g, start, goal, shown)
            self._last = (s, g, cells)
        return _poses(self.costmap, cells, goal)


def _end_cells(
    costmap: Costmap, start: F64, goal: F64, shown: tuple[F64, F64] | None
) -> tuple[tuple[int, int], tuple[int, int]]:
    s = _cell(costmap, float(start[0]), float(start[1]))
    g = _cell(costmap, float(goal[0]), float(goal[1]))
    if s is None or g is None:
        show_start, show_goal = (start, goal) if shown is None else shown
        which, p = ("start", show_start) if s is None else ("goal", show_goal)
        msg = f"the {which} ({p[0]:g}, {p[1]:g}) is off the global costmap"
        raise NoPathError(msg)
    return s, g


def _plan_cells(
    costmap: Costmap, costs: U8, s: tuple[int, int], g: tuple[int, int], start: F64,
    goal: F64, shown: tuple[F64, F64] | None,
) -> I64:  # fmt: skip
    """The plan's cells (K, 2), robot first; NoPathError when there is none."""
    show_start, show_goal = (start, goal) if shown is None else shown
    cost = costs.copy()
    # clearRobotCell: the robot's cell as a free cell (the outer ring stays an obstacle).
    ny, nx = cost.shape
    if 0 < s[0] < nx - 1 and 0 < s[1] < ny - 1:
        cost[s[1], s[0]] = COST_NEUTRAL
    pot = potential(cost, s, g)
    if not pot[g[1], g[0]] < POT_HIGH:
        msg = f"no path from ({show_start[0]:g}, {show_start[1]:g}) to the goal"
        msg += f" ({show_goal[0]:g}, {show_goal[1]:g})"
        msg += " on the inflated global costmap"
        if costmap.data[g[1], g[0]] >= COST_OBS_ROS:
            msg += " (the goal is within the robot's inscribed radius of an obstacle)"
        raise NoPathError(msg)
    cells = descend(pot, g, s)
    if cells.shape[0] == 0:
        msg = f"navfn found a potential but no path to the goal ({show_goal[0]:g},"
        msg += f" {show_goal[1]:g})"
        raise NoPathError(msg)
    return cells[::-1]


def _poses(costmap: Costmap, cells: I64, goal: F64) -> F64:
    res = costmap.resolution
    plan = np.zeros((cells.shape[0] + 1, 3))
    plan[:-1, 0] = costmap.origin_x + cells[:, 0] * res
    plan[:-1, 1] = costmap.origin_y + cells[:, 1] * res
    plan[-1] = goal
    return plan


def plan_length(plan: F64) -> float:
    """The length (m) of a plan's polyline."""
    if plan.shape[0] < 2:
        return 0.0
    return float(np.sum(np.hypot(*np.diff(plan[:, :2], axis=0).T)))


__all__ = [
    "Navfn",
    "NoPathError",
    "descend",
    "make_plan",
    "navfn_costs",
    "plan_length",
    "potential",
]
