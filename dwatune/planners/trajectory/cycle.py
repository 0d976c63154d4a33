"""TrajectoryPlannerROS's control cycle around a velocity search (planners.md section 2).

One :meth:`ControlCycle.step` is one computeVelocityCommands: transform and prune the plan, the
goal checks (stop, rotate to goal), else the search's findBestPath. The search is any
:class:`VelocitySearch`: TrajectoryPlanner's candidate blocks
(:class:`~dwatune.planners.trajectory.planner.TrajectorySearch`) or revisited DWA's 3-D loop.
It reads and updates the oscillation and escape state it is handed in :class:`SearchInput`;
the cycle owns that state and the goal-approach flags. A stop or rotate-to-goal command is
checked with TrajectoryPlanner's generateTrajectory on the map and constants the search used.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, Protocol

import numpy as np

from dwatune.planners.trajectory.candidates import quat_yaw, shortest_angular_distance
from dwatune.planners.trajectory.local_plan import local_plan
from dwatune.planners.trajectory.rollout import rollout
from dwatune.planners.trajectory.scene import RolloutConfig, RolloutMap, SearchMap
from dwatune.planners.trajectory.state import TPState
from dwatune.types import F64, Costmap, Decision, DecisionStatus, PlannerInput, SampleSet

_ZERO = np.zeros(3)


@dataclass(frozen=True, slots=True)
class SearchInput:
    """What findBestPath reads: the tick's costmap, the plan transformed (and pruned) into its
    frame (K, 3) with K >= 1 (its last point is the local goal), the pose (x, y, yaw) and the
    odometry (vx, vy, w) as :class:`~dwatune.types.PlannerInput` holds them, and the state
    between cycles, which the search updates (oscillation flags, escape mode)."""

    costmap: Costmap
    plan: F64
    pose: F64
    velocity: F64
    state: TPState

    def __post_init__(self) -> None:
        if self.plan.ndim != 2 or self.plan.shape[0] == 0 or self.plan.shape[1] != 3:
            msg = f"plan must be (K, 3) with K >= 1, got {self.plan.shape}"
            raise ValueError(msg)


@dataclass(frozen=True, slots=True)
class SearchOutcome:
    """What findBestPath leaves behind.

    ``scene`` and ``config``: the map and constants its rollouts used (a stop or rotate command
    is checked on them); ``samples``: every sample tried; ``best``: the chosen sample (vx, vy, w)
    or None when none is legal, with its ``cost`` (NaN without one); ``escaped``: the choice is
    TrajectoryPlanner's escape sample; ``extras`` go into a sampling decision's extras,
    ``timings`` (seconds) into every decision of the cycle.
    """

    scene: RolloutMap | SearchMap
    config: RolloutConfig
    samples: SampleSet
    best: F64 | None
    cost: float
    escaped: bool = False
    extras: dict[str, Any] = field(default_factory=dict)
    timings: dict[str, float] = field(default_factory=dict)


class VelocitySearch(Protocol):
    """A findBestPath: the velocity search a :class:`ControlCycle` runs every cycle."""

    def find_best_path(self, inp: SearchInput) -> SearchOutcome:
        """Search the tick's velocities; update ``inp.state`` as the original's search does."""
        ...


class CycleParams(Protocol):
    """The parameters the control cycle reads (TrajectoryPlannerROS's names)."""

    @property
    def prune_plan(self) -> bool: ...
    @property
    def xy_goal_tolerance(self) -> float: ...
    @property
    def yaw_goal_tolerance(self) -> float: ...
    @property
    def latch_xy_goal_tolerance(self) -> bool: ...
    @property
    def trans_stopped_velocity(self) -> float: ...
    @property
    def rot_stopped_velocity(self) -> float: ...
    @property
    def acc_lim_x(self) -> float: ...
    @property
    def acc_lim_y(self) -> float: ...
    @property
    def acc_lim_theta(self) -> float: ...
    @property
    def min_in_place_vel_theta(self) -> float: ...


class ControlCycle:
    """TrajectoryPlannerROS::computeVelocityCommands around ``search``.

    ``sim_period`` is the control period h (stop and rotate-to-goal decelerate over it);
    ``max_rotational_vel`` bounds rotate-to-goal (the wrapper's own bound, not the search's).
    """

    def __init__(
        self,
        params: CycleParams,
        search: VelocitySearch,
        sim_period: float,
        max_rotational_vel: float,
    ) -> None:
        self._p = params
        self._search = search
        self._h = sim_period
        self._top = max_rotational_vel
        self.state = TPState()

    def step(self, inp: PlannerInput) -> Decision:
        """Run one computeVelocityCommands; ``timings`` get ``plan`` (seconds) and the search's."""
        t0 = time.perf_counter()
        decision, found = self._cycle(inp)
        decision.timings["plan"] = time.perf_counter() - t0
        if found is not None:
            decision.timings.update(found.timings)
        return decision

    def _cycle(self, inp: PlannerInput) -> tuple[Decision, SearchOutcome | None]:
        p = self._p
        if inp.plan is None or inp.plan.shape[0] == 0:
            return Decision(_ZERO.copy(), DecisionStatus.NO_PLAN, "sampling"), None
        plan = local_plan(inp.plan, inp.pose, inp.costmap, p.prune_plan)
        if plan.shape[0] == 0:
            return Decision(_ZERO.copy(), DecisionStatus.NO_PLAN, "sampling"), None
        x, y = float(inp.pose[0]), float(inp.pose[1])
        yaw = quat_yaw(float(inp.pose[2]))
        goal_x, goal_y = float(plan[-1, 0]), float(plan[-1, 1])
        goal_th = quat_yaw(float(plan[-1, 2]))
        st = self.state
        search_in = SearchInput(inp.costmap, plan, inp.pose, inp.velocity, st)
        if st.xy_latch or math.hypot(goal_x - x, goal_y - y) <= p.xy_goal_tolerance:
            if p.latch_xy_goal_tolerance:
                st.xy_latch = True
            if abs(shortest_angular_distance(yaw, goal_th)) <= p.yaw_goal_tolerance:
                st.rotating_to_goal = False
                st.xy_latch = False
                return Decision(_ZERO.copy(), DecisionStatus.GOAL_REACHED, "goal_reached"), None
            found = self._search.find_best_path(search_in)
            vel = inp.velocity
            stopped = (
                abs(vel[2]) <= p.rot_stopped_velocity
                and abs(vel[0]) <= p.trans_stopped_velocity
                and abs(vel[1]) <= p.trans_stopped_velocity
            )
            if not st.rotating_to_goal and not stopped:
                return self._stop(inp, found, x, y, yaw), found
            st.rotating_to_goal = True
            return self._rotate(inp, found, x, y, yaw, goal_th), found
        found = self._search.find_best_path(search_in)
        extras = dict(found.extras)
        if found.best is None:
            decision = Decision(
                _ZERO.copy(),
                DecisionStatus.NO_VALID_TRAJECTORY,
                "sampling",
                samples=found.samples,
                extras=extras,
            )
            return decision, found
        b = found.best
        command = np.array([b[0], b[1], quat_yaw(float(b[2]))])
        mode = "escape" if found.escaped else "sampling"
        decision = Decision(
            command, DecisionStatus.OK, mode, found.cost, samples=found.samples, extras=extras
        )
        return decision, found

    # -- goal approach ----------------------------------------------------------------------

    def _check(
        self, inp: PlannerInput, found: SearchOutcome, x: float, y: float, yaw: float,
        cmd: tuple[float, float, float],
    ) -> float:  # fmt: skip
        """TrajectoryPlanner::scoreTrajectory of ``cmd`` from the double-precision pose."""
        vel = np.array([inp.velocity[0], inp.velocity[1], quat_yaw(float(inp.velocity[2]))])
        start = np.array([x, y, yaw])
        return rollout(found.scene, found.config, start, vel, np.array(cmd)).cost

    def _stop(
        self, inp: PlannerInput, found: SearchOutcome, x: float, y: float, yaw: float
    ) -> Decision:
        """stopWithAccLimits: decelerate every axis by one period, if that rollout is legal."""
        p, h = self._p, self._h
        v = inp.velocity
        vel_yaw = quat_yaw(float(v[2]))

        def down(value: float, acc: float) -> float:
            return (-1.0 if value < 0.0 else 1.0) * max(0.0, abs(value) - acc * h)

        cmd = (down(float(v[0]), p.acc_lim_x), down(float(v[1]), p.acc_lim_y),
               down(vel_yaw, p.acc_lim_theta))  # fmt: skip
        cost = self._check(inp, found, x, y, yaw, cmd)
        if cost >= 0.0:
            return Decision(np.array(cmd), DecisionStatus.OK, "stop", cost)
        return Decision(_ZERO.copy(), DecisionStatus.NO_VALID_TRAJECTORY, "stop")

    def _rotate(
        self, inp: PlannerInput, found: SearchOutcome, x: float, y: float, yaw: float,
        goal_th: float,
    ) -> Decision:  # fmt: skip
        """rotateToGoal: turn in place toward the goal yaw within the acceleration limits."""
        p, h = self._p, self._h
        vel_yaw = quat_yaw(float(inp.velocity[2]))
        diff = shortest_angular_distance(yaw, goal_th)
        mip = p.min_in_place_vel_theta
        top = self._top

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
        cost = self._check(inp, found, x, y, yaw, (0.0, 0.0, w))
        if cost >= 0.0:
            return Decision(np.array([0.0, 0.0, w]), DecisionStatus.OK, "rotate_to_goal", cost)
        return Decision(_ZERO.copy(), DecisionStatus.NO_VALID_TRAJECTORY, "rotate_to_goal")


class CyclePlanner:
    """What a planner built on a :class:`ControlCycle` answers through it: the state between
    cycles (also as JSON values) and one control cycle a tick."""

    _cycle: ControlCycle

    @property
    def state(self) -> TPState:
        """The oscillation, escape and goal-approach state between cycles."""
        return self._cycle.state

    def get_state(self) -> dict[str, Any]:
        """Return the oscillation, escape and goal-approach state as JSON values."""
        return self._cycle.state.to_dict()

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a state from :meth:`get_state`."""
        self._cycle.state = TPState.from_dict(state)

    def plan(self, inp: PlannerInput) -> Decision:
        """Run one control cycle: one computeVelocityCommands of the ROS wrapper."""
        return self._cycle.step(inp)
