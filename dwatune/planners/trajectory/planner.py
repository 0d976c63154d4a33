"""``trajectory``: base_local_planner's TrajectoryPlanner with its ROS wrapper's control cycle.

One :meth:`TrajectoryPlanner.plan` is one computeVelocityCommands (planners.md section 2): the
wrapper's cycle (:mod:`.cycle`: plan transform and pruning, goal checks, stop, rotate to goal)
around :class:`TrajectorySearch`, findBestPath: the grids, the candidate blocks (A)-(E), the
oscillation and escape state. The original hands the pose and odometry to createTrajectories as
float32 (an Eigen::Vector3f); so does this planner.
"""

from __future__ import annotations

import math
from typing import ClassVar

import numpy as np

from dwatune.errors import PlannerError
from dwatune.planners.base import PlannerConfig
from dwatune.planners.description import WindowDescription
from dwatune.planners.trajectory.candidates import (
    candidates,
    parse_y_vels,
    quat_yaw,
    sampling_window,
)
from dwatune.planners.trajectory.cycle import (
    ControlCycle,
    CyclePlanner,
    SearchInput,
    SearchOutcome,
)
from dwatune.planners.trajectory.describe import trajectory_description
from dwatune.planners.trajectory.params import TrajectoryParams
from dwatune.planners.trajectory.rollout import RETURNED_ESCAPE, RETURNED_LATERAL
from dwatune.planners.trajectory.scene import rollout_config
from dwatune.planners.trajectory.search import GROUP_NAMES, _tp_find_best_path_kernel
from dwatune.types import F64, Decision, PlannerInput, SampleSet


def as_float32(v: float) -> float:
    """``v`` rounded to float32, as the original's Eigen::Vector3f holds the pose and odometry."""
    return float(np.float32(v))


class TrajectorySearch:
    """TrajectoryPlanner::findBestPath: the distance grids, then the candidate blocks (A)-(E)
    of createTrajectories (:mod:`.search`), and the oscillation and escape state they update.

    Without ``keep_rollouts``, a forward or holonomic candidate whose cost can no longer beat
    the best so far is only checked for legality: its status is exact, its total and occ_cost
    NaN (the decision is the same; ``keep_rollouts=True`` computes every total, as plots need).
    """

    def __init__(
        self, params: TrajectoryParams, footprint: F64, sim_period: float, keep_rollouts: bool
    ) -> None:
        self._p = params
        self._footprint = footprint
        self._h = sim_period
        self._keep = keep_rollouts
        self._y_vels = np.array(parse_y_vels(params.y_vels), dtype=np.float64)
        self._fx = np.ascontiguousarray(footprint[:, 0], dtype=np.float64)
        self._fy = np.ascontiguousarray(footprint[:, 1], dtype=np.float64)

    def find_best_path(self, inp: SearchInput) -> SearchOutcome:
        """findBestPath from the float32 pose and odometry; updates ``inp.state``."""
        p = self._p
        costmap, plan, pose, velocity = inp.costmap, inp.plan, inp.pose, inp.velocity
        # the pose and odometry through float32 at once: start (x, y, th), then (vx, vy, w)
        both = np.array(
            [pose[0], pose[1], quat_yaw(float(pose[2])), velocity[0], velocity[1],
             quat_yaw(float(velocity[2]))], dtype=np.float32,
        ).astype(np.float64)  # fmt: skip
        x, y, th, vx, vy, w = both.tolist()
        st = inp.state
        win = sampling_window(p, self._h, x, y, vx, w, (float(plan[-1, 0]), float(plan[-1, 1])))
        samples, raw_w, group = candidates(p, win, st.escaping, self._y_vels)
        cfg = rollout_config(p, costmap, plan)
        stuck = np.array([st.stuck_left, st.stuck_right, st.stuck_left_strafe,
                          st.stuck_right_strafe], dtype=np.bool_)  # fmt: skip
        m, (tried, best, returned, best_cost, out) = _tp_find_best_path_kernel(
            np.ascontiguousarray(costmap.data), float(costmap.resolution),
            float(costmap.origin_x), float(costmap.origin_y), self._fx, self._fy,
            np.ascontiguousarray(plan, dtype=np.float64),
            both[:3], both[3:], samples, raw_w, group, win.dw,
            p.heading_lookahead, stuck, cfg, not self._keep,
        )  # fmt: skip
        status, total, terms, npts = out.status, out.total, out.terms, out.npts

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
            buf, offsets = out.buf, out.offsets
            rollouts = tuple(buf[offsets[i] : offsets[i] + npts[i]].copy() for i in range(tried))
        # the kernel's arrays are this tick's own: views of them, not copies
        vx, vy, omega = np.ascontiguousarray(samples[:tried].T)
        sample_set = SampleSet(
            vx=vx,
            vy=vy,
            omega=omega,
            status=status[:tried],
            terms=np.ascontiguousarray(terms[:tried, :ncols]),
            term_names=names,
            term_scales=np.array(scales),
            total=total[:tried],
            group=group[:tried],
            group_names=GROUP_NAMES,
            chosen=best if commanded else -1,
            chosen_rollout=out.best_traj[: npts[best]].copy() if commanded else None,
            rollouts=rollouts,
        )
        window = [win.vx_min, win.vx_max, win.w_min, win.w_max]
        return SearchOutcome(
            scene=m,
            config=cfg,
            samples=sample_set,
            best=best_sample if commanded else None,
            cost=best_cost if commanded else math.nan,
            escaped=commanded and returned == RETURNED_ESCAPE,
            extras={"window": window},
        )


class TrajectoryPlanner(CyclePlanner):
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
        self._h = config.sim_period
        search = TrajectorySearch(p, config.footprint.vertices, self._h, keep_rollouts)
        # The wrapper bounds rotate-to-goal by its own max_rotational_vel, not max_vel_theta.
        self._cycle = ControlCycle(p, search, self._h, p.max_rotational_vel)

    def describe(
        self, inp: PlannerInput | None = None, decision: Decision | None = None
    ) -> WindowDescription:
        """The tick's velocity sets for ``plot-window`` (:mod:`dwatune.planners.description`)."""
        return trajectory_description(self._p, self._h, inp, decision)
