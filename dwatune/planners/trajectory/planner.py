"""``trajectory``: base_local_planner's TrajectoryPlanner with its ROS wrapper's control cycle.

One :meth:`TrajectoryPlanner.plan` is one computeVelocityCommands (planners.md section 2):
transform and prune the plan, the goal checks (stop, rotate to goal), else findBestPath: the
grids, the candidate blocks (A)-(E), the oscillation and escape state. The original hands the
pose and odometry to createTrajectories as float32 (an Eigen::Vector3f); so does this planner.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from numpy.typing import NDArray

from dwatune.errors import PlannerError
from dwatune.planners.base import PlannerConfig
from dwatune.planners.description import WindowDescription
from dwatune.planners.params import TrajectoryParams
from dwatune.planners.shared.footprint_cost import footprint_cells
from dwatune.planners.shared.grids import densify_plan, goal_distance_grid, path_distance_grid
from dwatune.planners.shared.plan import prune_plan, transform_plan
from dwatune.planners.shared.raster import block_max as block_maxima
from dwatune.planners.trajectory.candidates import (
    Window,
    candidates,
    parse_y_vels,
    quat_yaw,
    sampling_window,
    shortest_angular_distance,
)
from dwatune.planners.trajectory.describe import trajectory_description
from dwatune.planners.trajectory.footprint import BLOCK_SHIFT
from dwatune.planners.trajectory.rollout import (
    RETURNED_ESCAPE,
    RETURNED_LATERAL,
    rollout,
    step_counts,
)
from dwatune.planners.trajectory.scene import SearchBuffers, rollout_config, rollout_map
from dwatune.planners.trajectory.search import GROUP_NAMES, _tp_search_kernel
from dwatune.planners.trajectory.state import TPState
from dwatune.types import F64, Costmap, Decision, DecisionStatus, PlannerInput, SampleSet

_ZERO = np.zeros(3)


def _f32(v: float) -> float:
    return float(np.float32(v))


@dataclass(slots=True)
class _Search:
    """What findBestPath leaves behind: the grids, the sample set and the best sample."""

    data: NDArray[np.uint8]
    block_max: NDArray[np.uint8]
    path_grid: F64
    goal_grid: F64
    samples: SampleSet
    best: F64 | None
    cost: float
    escaped: bool
    window: Window


class TrajectoryPlanner:
    """base_local_planner's TrajectoryPlanner behind TrajectoryPlannerROS.

    Every candidate's rollout stops at its first illegal pose, as the original's does. Without
    ``keep_rollouts``, a forward or holonomic candidate whose cost can no longer beat the best
    so far is only checked for legality: its status is exact, its total and occ_cost NaN (the
    decision is the same; ``keep_rollouts=True`` computes every total, as plots need).
    """

    name: ClassVar[str] = "trajectory"
    Params: ClassVar[type[TrajectoryParams]] = TrajectoryParams

    def __init__(self, config: PlannerConfig[TrajectoryParams], keep_rollouts: bool = False):
        p = config.params
        for key in ("vx_samples", "vtheta_samples"):
            if getattr(p, key) < 1:
                msg = (
                    f"{TrajectoryParams.NAMESPACE}/{key} must be at least 1, got {getattr(p, key)}"
                )
                raise PlannerError(msg)
        for key in ("sim_granularity", "angular_sim_granularity"):
            if not getattr(p, key) > 0.0:
                msg = f"{TrajectoryParams.NAMESPACE}/{key} must be positive, got {getattr(p, key)}"
                raise PlannerError(msg)
        self._p = p
        self._config = config
        self._keep = keep_rollouts
        self._h = config.sim_period
        self._y_vels = parse_y_vels(p.y_vels)
        self.state = TPState()

    def get_state(self) -> dict[str, Any]:
        """Return the oscillation, escape and goal-approach state as JSON values."""
        return self.state.to_dict()

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a state from :meth:`get_state`."""
        self.state = TPState.from_dict(state)

    # -- the cycle --------------------------------------------------------------------------

    def plan(self, inp: PlannerInput) -> Decision:
        """Run one computeVelocityCommands."""
        t0 = time.perf_counter()
        decision = self._cycle(inp)
        decision.timings["plan"] = time.perf_counter() - t0
        return decision

    def _cycle(self, inp: PlannerInput) -> Decision:
        p = self._p
        if inp.plan is None or inp.plan.shape[0] == 0:
            return Decision(_ZERO.copy(), DecisionStatus.NO_PLAN, "sampling")
        plan = transform_plan(inp.plan, inp.pose, inp.costmap)
        if p.prune_plan:
            plan = prune_plan(plan, inp.pose)
        if plan.shape[0] == 0:
            return Decision(_ZERO.copy(), DecisionStatus.NO_PLAN, "sampling")
        x, y = float(inp.pose[0]), float(inp.pose[1])
        yaw = quat_yaw(float(inp.pose[2]))
        goal_x, goal_y = float(plan[-1, 0]), float(plan[-1, 1])
        goal_th = quat_yaw(float(plan[-1, 2]))
        st = self.state
        if st.xy_latch or math.hypot(goal_x - x, goal_y - y) <= p.xy_goal_tolerance:
            if p.latch_xy_goal_tolerance:
                st.xy_latch = True
            if abs(shortest_angular_distance(yaw, goal_th)) <= p.yaw_goal_tolerance:
                st.rotating_to_goal = False
                st.xy_latch = False
                return Decision(_ZERO.copy(), DecisionStatus.GOAL_REACHED, "goal_reached")
            search = self._find_best_path(inp.costmap, plan, inp.pose, inp.velocity)
            vel = inp.velocity
            stopped = (
                abs(vel[2]) <= p.rot_stopped_velocity
                and abs(vel[0]) <= p.trans_stopped_velocity
                and abs(vel[1]) <= p.trans_stopped_velocity
            )
            if not st.rotating_to_goal and not stopped:
                return self._stop(inp, plan, search, x, y, yaw)
            st.rotating_to_goal = True
            return self._rotate(inp, plan, search, x, y, yaw, goal_th)
        search = self._find_best_path(inp.costmap, plan, inp.pose, inp.velocity)
        extras = {"window": [search.window.vx_min, search.window.vx_max,
                             search.window.w_min, search.window.w_max]}  # fmt: skip
        if search.best is None:
            return Decision(
                _ZERO.copy(),
                DecisionStatus.NO_VALID_TRAJECTORY,
                "sampling",
                samples=search.samples,
                extras=extras,
            )
        b = search.best
        command = np.array([b[0], b[1], quat_yaw(float(b[2]))])
        mode = "escape" if search.escaped else "sampling"
        return Decision(
            command, DecisionStatus.OK, mode, search.cost, samples=search.samples, extras=extras
        )

    # -- goal approach ----------------------------------------------------------------------

    def _check(
        self, inp: PlannerInput, plan: F64, search: _Search, x: float, y: float, yaw: float,
        cmd: tuple[float, float, float],
    ) -> float:  # fmt: skip
        """TrajectoryPlanner::scoreTrajectory of ``cmd`` from the double-precision pose."""
        vel = np.array([inp.velocity[0], inp.velocity[1], quat_yaw(float(inp.velocity[2]))])
        m = rollout_map(
            inp.costmap, self._config.footprint.vertices, search.block_max, search.path_grid,
            search.goal_grid, plan,
        )  # fmt: skip
        cfg = rollout_config(self._p, inp.costmap, plan)
        return rollout(m, cfg, np.array([x, y, yaw]), vel, np.array(cmd)).cost

    def _stop(
        self, inp: PlannerInput, plan: F64, search: _Search, x: float, y: float, yaw: float
    ) -> Decision:
        """stopWithAccLimits: decelerate every axis by one period, if that rollout is legal."""
        p, h = self._p, self._h
        v = inp.velocity
        vel_yaw = quat_yaw(float(v[2]))

        def down(value: float, acc: float) -> float:
            return (-1.0 if value < 0.0 else 1.0) * max(0.0, abs(value) - acc * h)

        cmd = (down(float(v[0]), p.acc_lim_x), down(float(v[1]), p.acc_lim_y),
               down(vel_yaw, p.acc_lim_theta))  # fmt: skip
        cost = self._check(inp, plan, search, x, y, yaw, cmd)
        if cost >= 0.0:
            return Decision(np.array(cmd), DecisionStatus.OK, "stop", cost)
        return Decision(_ZERO.copy(), DecisionStatus.NO_VALID_TRAJECTORY, "stop")

    def _rotate(
        self, inp: PlannerInput, plan: F64, search: _Search, x: float, y: float, yaw: float,
        goal_th: float,
    ) -> Decision:  # fmt: skip
        """rotateToGoal: turn in place toward the goal yaw within the acceleration limits."""
        p, h = self._p, self._h
        vel_yaw = quat_yaw(float(inp.velocity[2]))
        diff = shortest_angular_distance(yaw, goal_th)
        mip = p.min_in_place_vel_theta

        # The wrapper bounds rotate-to-goal by its own max_rotational_vel, not max_vel_theta.
        top = p.max_rotational_vel

        def clamp(w: float) -> float:
            if w > 0.0:
                return min(top, max(mip, w))
            return max(-top, min(-1.0 * mip, w))

        w = clamp(diff)
        sign = -1.0 if w < 0.0 else 1.0
        w = sign * min(max(abs(w), abs(vel_yaw) - p.acc_lim_theta * h),
                       abs(vel_yaw) + p.acc_lim_theta * h)  # fmt: skip
        sign = -1.0 if w < 0.0 else 1.0
        w = sign * min(math.sqrt(2 * p.acc_lim_theta * abs(diff)), abs(w))
        w = clamp(w)
        cost = self._check(inp, plan, search, x, y, yaw, (0.0, 0.0, w))
        if cost >= 0.0:
            return Decision(np.array([0.0, 0.0, w]), DecisionStatus.OK, "rotate_to_goal", cost)
        return Decision(_ZERO.copy(), DecisionStatus.NO_VALID_TRAJECTORY, "rotate_to_goal")

    # -- findBestPath -----------------------------------------------------------------------

    def _find_best_path(self, costmap: Costmap, plan: F64, pose: F64, velocity: F64) -> _Search:
        p = self._p
        x, y, th = _f32(pose[0]), _f32(pose[1]), _f32(quat_yaw(float(pose[2])))
        vx, vy, w = _f32(velocity[0]), _f32(velocity[1]), _f32(quat_yaw(float(velocity[2])))
        cells = footprint_cells(costmap, self._config.footprint.vertices, x, y, th, fill=True)
        within = np.zeros(costmap.data.shape, dtype=np.bool_)
        within[cells[:, 1], cells[:, 0]] = True
        dense = densify_plan(plan, costmap.resolution)
        path_grid, _ = path_distance_grid(costmap, dense, within)
        goal_grid, _ = goal_distance_grid(costmap, dense, None)

        data = np.ascontiguousarray(costmap.data)
        block_max = block_maxima(data, BLOCK_SHIFT)
        st = self.state
        win = sampling_window(p, self._h, x, y, vx, w, (float(plan[-1, 0]), float(plan[-1, 1])))
        samples, raw_w, group = candidates(p, win, st.escaping, self._y_vels)
        cfg = rollout_config(p, costmap, plan)
        m = rollout_map(
            costmap, self._config.footprint.vertices, block_max, path_grid, goal_grid, plan
        )
        steps = step_counts(samples, cfg)
        ncand = samples.shape[0]
        if self._keep:
            offsets = np.zeros(ncand + 1, dtype=np.int64)
            np.cumsum(steps, out=offsets[1:])
            buf = np.empty((int(offsets[-1]), 3))
        else:
            offsets = np.zeros(ncand + 1, dtype=np.int64)
            buf = np.empty((int(steps.max()), 3))
        status = np.zeros(ncand, dtype=np.int8)
        total = np.full(ncand, np.nan)
        terms = np.full((ncand, 4), np.nan)
        npts = np.zeros(ncand, dtype=np.int64)
        best_traj = np.empty((int(steps.max()), 3))
        stuck = np.array([st.stuck_left, st.stuck_right, st.stuck_left_strafe,
                          st.stuck_right_strafe], dtype=np.bool_)  # fmt: skip
        out = SearchBuffers(offsets, buf, status, total, terms, npts, best_traj)
        tried, best, returned, best_cost = _tp_search_kernel(
            m, cfg, np.array([x, y, th]), np.array([vx, vy, w]), samples, raw_w, group, win.dw,
            p.heading_lookahead, stuck, out, not self._keep,
        )  # fmt: skip

        best_sample = samples[best] if best >= 0 else None
        if returned == RETURNED_ESCAPE:
            best_cost = st.after_escape(p, x, y, th, best_cost)
        elif best_sample is not None:
            st.after_sampling(p, best_sample, x, y, th, swapped=returned == RETURNED_LATERAL)
        commanded = best_sample is not None and best_cost >= 0.0
        ncols = 4 if p.heading_scoring else 3
        names = ("path_dist", "goal_dist", "occ_cost", "heading_diff")[:ncols]
        scales = [cfg.path_distance_bias, cfg.goal_distance_bias, cfg.occdist_scale]
        scales += [0.3] if p.heading_scoring else []
        rollouts = None
        if self._keep:
            rollouts = tuple(buf[offsets[i] : offsets[i] + npts[i]].copy() for i in range(tried))
        sample_set = SampleSet(
            vx=samples[:tried, 0].copy(),
            vy=samples[:tried, 1].copy(),
            omega=samples[:tried, 2].copy(),
            status=status[:tried].copy(),
            terms=terms[:tried, :ncols].copy(),
            term_names=names,
            term_scales=np.array(scales),
            total=total[:tried].copy(),
            group=group[:tried].copy(),
            group_names=GROUP_NAMES,
            chosen=best if commanded else -1,
            chosen_rollout=best_traj[: npts[best]].copy() if commanded else None,
            rollouts=rollouts,
        )
        return _Search(
            data,
            block_max,
            path_grid,
            goal_grid,
            sample_set,
            best_sample if commanded else None,
            best_cost if commanded else math.nan,
            commanded and returned == RETURNED_ESCAPE,
            win,
        )

    def describe(
        self, inp: PlannerInput | None = None, decision: Decision | None = None
    ) -> WindowDescription:
        """The tick's velocity sets for ``plot-window`` (:mod:`dwatune.planners.description`)."""
        return trajectory_description(self._p, self._h, inp, decision)
