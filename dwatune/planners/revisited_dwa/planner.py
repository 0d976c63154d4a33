"""``revisited-dwa``: the design chapter's holonomic DWA on TrajectoryPlanner (planners.md 6).

The control cycle is TrajectoryPlannerROS's (plan transform and pruning, goal checks, stop and
rotate to goal, oscillation flags, escape state): this planner is a
:class:`~dwatune.planners.trajectory.TrajectoryPlanner` whose findBestPath is replaced. The new
findBestPath builds the path grid as the original does and the goal grid along the plan
(:mod:`.goal`), computes the tick's limits and the 3-D (vx, vy, w) loop
(:mod:`.window`), and rolls every moving sample out with TrajectoryPlanner's
forward simulation and cost (:mod:`.search`). Nothing else is searched: no
holonomic extras, in-place, lateral or blind escape block. When no sample is legal the command
is zero and the next tick escapes (halved limits, doubled counts, backward motion searched);
escaping ends as TrajectoryPlanner's does. The oscillation flags are updated as after
TrajectoryPlanner's sampling blocks, but forbid nothing here: only its in-place and lateral
blocks consulted them.

The pose and odometry enter the search rounded to float32, as TrajectoryPlanner's do.
"""

from __future__ import annotations

import math
import time
from dataclasses import fields
from typing import Any, ClassVar

import numpy as np

from dwatune.errors import PlannerError
from dwatune.planners.base import PlannerConfig
from dwatune.planners.description import WindowDescription
from dwatune.planners.params import RevisitedParams, TrajectoryParams
from dwatune.planners.revisited_dwa.describe import revisited_description
from dwatune.planners.revisited_dwa.goal import along_plan_goal_grid
from dwatune.planners.revisited_dwa.search import SearchResult, search
from dwatune.planners.revisited_dwa.window import (
    ADMISSIBLE_SETS,
    RevisitedLimits,
    RevisitedSamples,
    sample_velocities,
    tick_limits,
)
from dwatune.planners.shared.footprint_cost import footprint_cells
from dwatune.planners.shared.grids import densify_plan, goal_distance_grid, path_distance_grid
from dwatune.planners.trajectory.candidates import Window, quat_yaw
from dwatune.planners.trajectory.planner import TrajectoryPlanner, _f32, _Search
from dwatune.planners.trajectory.scene import RolloutConfig, rollout_config
from dwatune.types import F64, Costmap, Decision, PlannerInput, SampleSet

GROUP_NAMES = ("window", "escape")
GOAL_DISTANCES = ("along_plan", "local_goal")
_TERMS = ("path_dist", "goal_dist", "occ_cost", "heading_diff")


def _trajectory_view(p: RevisitedParams) -> TrajectoryParams:
    """TrajectoryPlanner's parameters carrying the shared values of ``p`` (for its wrapper)."""
    shared = {f.name for f in fields(TrajectoryParams)} & {f.name for f in fields(RevisitedParams)}
    values = {name: getattr(p, name) for name in shared}
    # TrajectoryPlanner's own sampling (which needs at least 2) is never run here.
    values["vx_samples"] = max(2, p.vx_samples)
    values["vtheta_samples"] = max(2, p.vtheta_samples)
    # The chapter's planner has one rotation limit: rotate-to-goal uses it too.
    values["max_rotational_vel"] = max(abs(p.max_vel_theta), abs(p.min_vel_theta))
    return TrajectoryParams(**values)


def _validate(p: RevisitedParams) -> None:
    ns = RevisitedParams.NAMESPACE
    for key in ("vx_samples", "vy_samples", "vtheta_samples"):
        if getattr(p, key) < 1:
            msg = f"{ns}/{key} must be at least 1, got {getattr(p, key)}"
            raise PlannerError(msg)
    for key in ("sim_time", "sim_granularity", "angular_sim_granularity"):
        if not getattr(p, key) > 0.0:
            msg = f"{ns}/{key} must be positive, got {getattr(p, key)}"
            raise PlannerError(msg)
    if p.admissible_set not in ADMISSIBLE_SETS:
        allowed = " or ".join(ADMISSIBLE_SETS)
        msg = f"{ns}/admissible_set must be {allowed}, got {p.admissible_set!r}"
        raise PlannerError(msg)
    if p.goal_distance not in GOAL_DISTANCES:
        msg = f"{ns}/goal_distance must be along_plan or local_goal, got {p.goal_distance!r}"
        raise PlannerError(msg)


def limits_extras(lim: RevisitedLimits) -> dict[str, Any]:
    """The tick's search space as JSON values (what ``Decision.extras["limits"]`` holds)."""
    return {
        "vx": [lim.min_vx, lim.max_vx],
        "vy": [lim.min_vy, lim.max_vy],
        "omega": [lim.min_w, lim.max_w],
        "samples": [lim.vx_samples, lim.vy_samples, lim.vtheta_samples],
        "axes": [lim.forward_axis, lim.backward_axis, lim.lateral_axis],
        "admissible_set": "ellipse" if lim.ellipse else "rectangle",
        "escaping": lim.escaping,
    }


def _sample_set(
    smp: RevisitedSamples,
    found: SearchResult,
    lim: RevisitedLimits,
    cfg: RolloutConfig,
    heading: bool,
) -> SampleSet:
    """Every sample of the loop in order, with TrajectoryPlanner's cost terms and scales."""
    ncols = 4 if heading else 3
    scales = [cfg.path_distance_bias, cfg.goal_distance_bias, cfg.occdist_scale]
    scales += [0.3] if heading else []
    return SampleSet(
        vx=smp.vx,
        vy=smp.vy,
        omega=smp.omega,
        status=found.status,
        terms=np.ascontiguousarray(found.terms[:, :ncols]),
        term_names=_TERMS[:ncols],
        term_scales=np.array(scales),
        total=found.total,
        group=np.full(smp.vx.shape[0], 1 if lim.escaping else 0, dtype=np.int8),
        group_names=GROUP_NAMES,
        chosen=found.best,
        chosen_rollout=found.best_rollout,
        rollouts=found.rollouts,
    )


def _window(lim: RevisitedLimits) -> Window:
    """The (vx, w) part of the limits in TrajectoryPlanner's form (its ``extras["window"]``)."""
    dvx = (lim.max_vx - lim.min_vx) / (lim.vx_samples - 1) if lim.vx_samples > 1 else 0.0
    dw = (lim.max_w - lim.min_w) / (lim.vtheta_samples - 1) if lim.vtheta_samples > 1 else 0.0
    return Window(lim.min_vx, lim.max_vx, lim.min_w, lim.max_w, dvx, dw)


class RevisitedDWAPlanner(TrajectoryPlanner):
    """Revisited DWA (Algorithm 5.4) behind TrajectoryPlannerROS's control cycle.

    ``plan`` returns mode ``"sampling"`` (with every sample of the loop in ``samples``, group
    ``"window"`` or ``"escape"``), ``"stop"``, ``"rotate_to_goal"`` or ``"goal_reached"``;
    sampling decisions carry the tick's limits in ``extras["limits"]``.
    """

    name: ClassVar[str] = "revisited-dwa"
    Params: ClassVar[type[RevisitedParams]] = RevisitedParams  # type: ignore[assignment]

    def __init__(
        self,
        config: PlannerConfig[RevisitedParams],
        keep_rollouts: bool = False,
        threads: int = 1,
    ):
        """Build the planner; ``keep_rollouts`` keeps every rollout in the sample set, and
        ``threads`` > 1 rolls the samples out in that many threads (same decisions).
        """
        p = config.params
        _validate(p)
        if threads < 1:
            msg = f"threads must be at least 1, got {threads}"
            raise PlannerError(msg)
        view = PlannerConfig(_trajectory_view(p), config.footprint, config.controller_frequency)
        super().__init__(view, keep_rollouts=keep_rollouts)
        self._rp = p
        self._threads = threads
        self._limits: RevisitedLimits | None = None
        self._timings: dict[str, float] = {}

    def plan(self, inp: PlannerInput) -> Decision:
        """Run one control cycle (see the class docstring)."""
        self._limits = None
        self._timings = {}
        decision = super().plan(inp)
        decision.timings.update(self._timings)
        if decision.mode == "sampling" and self._limits is not None:
            decision.extras["limits"] = limits_extras(self._limits)
        return decision

    def _find_best_path(self, costmap: Costmap, plan: F64, pose: F64, velocity: F64) -> _Search:
        p, st = self._rp, self.state
        t0 = time.perf_counter()
        x, y, th = _f32(pose[0]), _f32(pose[1]), _f32(quat_yaw(float(pose[2])))
        vx, vy, w = _f32(velocity[0]), _f32(velocity[1]), _f32(quat_yaw(float(velocity[2])))
        vertices = self._config.footprint.vertices
        cells = footprint_cells(costmap, vertices, x, y, th, fill=True)
        within = np.zeros(costmap.data.shape, dtype=np.bool_)
        within[cells[:, 1], cells[:, 0]] = True
        dense = densify_plan(plan, costmap.resolution)
        path_grid, _ = path_distance_grid(costmap, dense, within)
        if p.goal_distance == "along_plan":
            goal_grid, _ = along_plan_goal_grid(costmap, dense)
        else:
            goal_grid, _ = goal_distance_grid(costmap, dense, None)
        t1 = time.perf_counter()

        vel = np.array([vx, vy, w])
        goal_distance = math.hypot(float(plan[-1, 0]) - x, float(plan[-1, 1]) - y)
        lim = tick_limits(p, vel, goal_distance, st.escaping, self._h)
        smp = sample_velocities(lim, p)
        samples = np.column_stack([smp.vx, smp.vy, smp.omega])
        cfg = rollout_config(self._p, costmap, plan)
        found = search(
            costmap, vertices, path_grid, goal_grid, plan, np.array([x, y, th]), vel, cfg,
            samples, smp.moving, self._keep, self._threads,
        )  # fmt: skip
        t2 = time.perf_counter()

        if found.best >= 0:
            best: F64 | None = samples[found.best]
            st.after_sampling(self._p, samples[found.best], x, y, th, swapped=False)
        else:
            best = None
            # As TrajectoryPlanner enters escape mode after a blind escape of cost -1: remember
            # this pose (unless already escaping); the reset checks run as after every return.
            st.after_escape(self._p, x, y, th, -1.0)
        self._limits = lim
        self._timings.update(grids=t1 - t0, search=t2 - t1)
        return _Search(
            data=found.data,
            block_max=found.block_max,
            path_grid=path_grid,
            goal_grid=goal_grid,
            samples=_sample_set(smp, found, lim, cfg, p.heading_scoring),
            best=best,
            cost=found.best_cost,
            escaped=False,
            window=_window(lim),
        )

    def describe(
        self, inp: PlannerInput | None = None, decision: Decision | None = None
    ) -> WindowDescription:
        """The tick's velocity sets for ``plot-window`` (:mod:`dwatune.planners.description`)."""
        return revisited_description(self._rp, self._h, inp, decision)
