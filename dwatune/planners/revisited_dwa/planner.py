"""``revisited-dwa``: the design chapter's holonomic DWA in TrajectoryPlannerROS's cycle
(planners.md 6).

The control cycle is TrajectoryPlannerROS's (:class:`~dwatune.planners.trajectory.cycle.
ControlCycle`: plan transform and pruning, goal checks, stop and rotate to goal, oscillation
and escape state) around this planner's findBestPath, :class:`RevisitedSearch`: the path grid
as the original builds it and the goal grid along the plan (:mod:`.goal`), the tick's limits
and the 3-D (vx, vy, w) loop (:mod:`.window`), every moving sample rolled out with
TrajectoryPlanner's forward simulation and cost (:mod:`.search`). Nothing else is searched: no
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
from typing import Any, ClassVar

import numpy as np

from dwatune.errors import PlannerError
from dwatune.planners.base import PlannerConfig
from dwatune.planners.description import WindowDescription
from dwatune.planners.revisited_dwa.describe import revisited_description
from dwatune.planners.revisited_dwa.goal import along_plan_goal_grid
from dwatune.planners.revisited_dwa.params import RevisitedParams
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
from dwatune.planners.trajectory.candidates import quat_yaw
from dwatune.planners.trajectory.cycle import (
    ControlCycle,
    CyclePlanner,
    SearchInput,
    SearchOutcome,
)
from dwatune.planners.trajectory.planner import as_float32
from dwatune.planners.trajectory.scene import RolloutConfig, rollout_config
from dwatune.types import F64, Decision, PlannerInput, SampleSet

GOAL_DISTANCES = ("along_plan", "local_goal")
GROUP_NAMES = ("window", "escape")
_TERMS = ("path_dist", "goal_dist", "occ_cost", "heading_diff")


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


class RevisitedSearch:
    """Revisited DWA's findBestPath (see the module docstring); ``threads`` > 1 rolls the
    samples out in that many threads (same result)."""

    def __init__(
        self,
        params: RevisitedParams,
        footprint: F64,
        sim_period: float,
        keep_rollouts: bool,
        threads: int,
    ) -> None:
        self._p = params
        self._footprint = footprint
        self._h = sim_period
        self._keep = keep_rollouts
        self._threads = threads

    def find_best_path(self, inp: SearchInput) -> SearchOutcome:
        """The 3-D loop from the float32 pose and odometry; updates ``inp.state``. The outcome's
        extras hold the (vx, w) window and the tick's limits (:func:`limits_extras`)."""
        p, st = self._p, inp.state
        costmap, plan, pose, velocity = inp.costmap, inp.plan, inp.pose, inp.velocity
        t0 = time.perf_counter()
        f32 = as_float32
        x, y, th = f32(pose[0]), f32(pose[1]), f32(quat_yaw(float(pose[2])))
        vx, vy, w = f32(velocity[0]), f32(velocity[1]), f32(quat_yaw(float(velocity[2])))
        cells = footprint_cells(costmap, self._footprint, x, y, th, fill=True)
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
        cfg = rollout_config(p, costmap, plan)
        found = search(
            costmap, self._footprint, path_grid, goal_grid, plan, np.array([x, y, th]), vel, cfg,
            samples, smp.moving, self._keep, self._threads,
        )  # fmt: skip
        t2 = time.perf_counter()

        if found.best >= 0:
            best: F64 | None = samples[found.best]
            st.after_sampling(p, samples[found.best], x, y, th, swapped=False)
        else:
            best = None
            # As TrajectoryPlanner enters escape mode after a blind escape of cost -1: remember
            # this pose (unless already escaping); the reset checks run as after every return.
            st.after_escape(p, x, y, th, -1.0)
        window = [lim.min_vx, lim.max_vx, lim.min_w, lim.max_w]
        return SearchOutcome(
            scene=found.scene,
            config=cfg,
            samples=_sample_set(smp, found, lim, cfg, p.heading_scoring),
            best=best,
            cost=found.best_cost,
            extras={"window": window, "limits": limits_extras(lim)},
            timings={"grids": t1 - t0, "search": t2 - t1},
        )


class RevisitedDWAPlanner(CyclePlanner):
    """Revisited DWA (Algorithm 5.4) behind TrajectoryPlannerROS's control cycle.

    ``plan`` returns mode ``"sampling"`` (with every sample of the loop in ``samples``, group
    ``"window"`` or ``"escape"``), ``"stop"``, ``"rotate_to_goal"`` or ``"goal_reached"``;
    sampling decisions carry the tick's limits in ``extras["limits"]``.
    """

    name: ClassVar[str] = "revisited-dwa"
    Params: ClassVar[type[RevisitedParams]] = RevisitedParams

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
        self._p = p
        self._h = config.sim_period
        found = RevisitedSearch(p, config.footprint.vertices, self._h, keep_rollouts, threads)
        # The chapter's planner has one rotation limit: rotate-to-goal uses it too.
        top = max(abs(p.max_vel_theta), abs(p.min_vel_theta))
        self._cycle = ControlCycle(p, found, self._h, top)

    def describe(
        self, inp: PlannerInput | None = None, decision: Decision | None = None
    ) -> WindowDescription:
        """The tick's velocity sets for ``plot-window`` (:mod:`dwatune.planners.description`)."""
        return revisited_description(self._p, self._h, inp, decision)
