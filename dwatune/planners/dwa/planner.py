"""DWAPlannerROS and DWAPlanner: one control cycle of dwa_local_planner (planners.md section 4).

Each cycle: a new plan (a new ``plan_id``, or without one other contents) is set (setPlan:
the oscillation flags and the xy latch clear); the goal check move_base makes first; the plan
window (and the pruning, which also trims the stored plan, with prune_plan); the critics'
targets; then the stop-rotate controller within the xy tolerance of the goal, else the sampling
(findBestPath) and the oscillation flag update.

The critics are an ordered list (:data:`dwatune.planners.dwa.critics.DWA_CRITICS`, or the
``critics`` a planner is built with): each cycle they get their scale, are prepared before the
sampling only (the stop-rotate checks read what the last sampling cycle prepared, as the
original's do), score the samples (:mod:`.scoring`) and are debriefed with the chosen command.
The built-in list itself (:data:`DWA_CRITICS`, in its order) takes a fast path instead of
prepare and score: one kernel call (:mod:`.fused`) with the same outcome bit for bit; any other
list, a plugin critic in it for instance, goes through the critics one by one.

State kept between ticks, as the original keeps it: each critic's own (the oscillation flags,
under the critic's name), the xy latch, the rotating-to-goal flag, how many points pruning
erased from the stored plan, and the alignment critic's targets (only updated while far from
the goal).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from time import perf_counter
from typing import Any, ClassVar

import numpy as np

from dwatune.planners.base import PlannerConfig
from dwatune.planners.description import WindowDescription
from dwatune.planners.dwa import fused as fast
from dwatune.planners.dwa import generator as gen
from dwatune.planners.dwa.critics import DWA_CRITICS, Batch, CriticFactory, Tick
from dwatune.planners.dwa.critics.map_grid_critics import MapGridCritic
from dwatune.planners.dwa.critics.oscillation import ONLY_FLAGS
from dwatune.planners.dwa.describe import dwa_description
from dwatune.planners.dwa.goal import StopRotateState, goal_reached, position_reached, stop_rotate
from dwatune.planners.dwa.params import DWAParams
from dwatune.planners.dwa.scoring import Reasons, Scored, score_samples
from dwatune.planners.shared.plan import plan_key, prune_plan, transform_plan
from dwatune.types import (
    F64,
    Decision,
    DecisionStatus,
    PlannerInput,
    SampleSet,
    SampleStatus,
)

ZERO = np.zeros(3)

_STATE_KEYS = ("xy_tolerance_latch", "rotating_to_goal", "plan_key", "pruned", "alignment_targets")


def _plan_list(plan: F64 | None) -> list[list[float]] | None:
    return None if plan is None else plan.tolist()


def _plan_array(value: Any) -> F64 | None:
    return None if value is None else np.asarray(value, dtype=np.float64).reshape(-1, 3)


class DWAPlanner:
    """dwa_local_planner's DWAPlannerROS with its DWAPlanner, reproduced decision for decision.

    ``keep_rollouts`` keeps every sample's trajectory in the decision's sample set. The sample
    set's velocities are the samples; without use_dwa the command is the chosen sample's
    first-step velocity (the sample ramped from the current velocity over one step). Its
    totals are complete for every scored sample, where the original stops summing once a
    sample is already worse than the best (that never changes the choice); terms of critics
    after the one that rejected a sample, or of critics with scale 0, are NaN. ``critics``
    are the critic factories in scoring order (names unique). With the built-in list
    (:data:`DWA_CRITICS`) the sampling runs in fused kernels (:mod:`.fused`), unless
    ``fused`` is False; results are the same either way.
    """

    name: ClassVar[str] = "dwa"
    Params: ClassVar[type[DWAParams]] = DWAParams

    def __init__(
        self,
        config: PlannerConfig[DWAParams],
        keep_rollouts: bool = False,
        critics: Sequence[CriticFactory] = DWA_CRITICS,
        fused: bool = True,
    ) -> None:
        self.config = config
        self.keep_rollouts = keep_rollouts
        self.critics = tuple(make(config.params) for make in critics)
        names = [c.name for c in self.critics]
        clash = set(names) & set(_STATE_KEYS)
        if len(set(names)) != len(names) or clash:
            msg = f"critic names must be unique and none of {_STATE_KEYS}, got {names}"
            raise ValueError(msg)
        self.term_names = tuple(names)
        # the built-in list as it is takes the fused kernels (:mod:`.fused`), any other the list
        built_in = fused and tuple(critics) == DWA_CRITICS
        self._static = fast.Static(config.params, config.footprint) if built_in else None
        self._reasons = Reasons(self.critics)
        self._goal = StopRotateState()
        self._plan_key: str | None = None
        self._pruned = 0
        self._global_plan: F64 | None = None
        self._align_targets: F64 | None = None
        self._buffers = fast.Buffers()

    # -- state -------------------------------------------------------------------------------

    def critic(self, name: str) -> Any:
        """Return the critic called ``name`` (KeyError if none is)."""
        for critic in self.critics:
            if critic.name == name:
                return critic
        raise KeyError(name)

    def get_state(self) -> dict[str, Any]:
        """Return the state between ticks as JSON values, each critic's under its name."""
        state = {c.name: s for c in self.critics if (s := c.get_state()) is not None}
        return state | {
            "xy_tolerance_latch": self._goal.latched,
            "rotating_to_goal": self._goal.rotating,
            "plan_key": self._plan_key,
            "pruned": self._pruned,
            "alignment_targets": _plan_list(self._align_targets),
        }

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore what :meth:`get_state` returned (missing keys keep a fresh planner's values)."""
        for critic in self.critics:
            critic.set_state(state.get(critic.name))
        self._goal = StopRotateState(
            bool(state.get("xy_tolerance_latch", False)), bool(state.get("rotating_to_goal", False))
        )
        key = state.get("plan_key")
        self._plan_key = None if key is None else str(key)
        self._pruned = int(state.get("pruned", 0))
        self._align_targets = _plan_array(state.get("alignment_targets"))

    # -- the cycle ---------------------------------------------------------------------------

    def plan(self, inp: PlannerInput) -> Decision:
        """Return this cycle's decision (planners.md section 4), updating the planner's state."""
        start = perf_counter()
        p = self.config.params
        if inp.plan is None or inp.plan.shape[0] == 0:
            return Decision(ZERO.copy(), DecisionStatus.NO_PLAN, "no_plan")
        key = plan_key(inp)
        if key != self._plan_key:
            self._set_plan(key)
        # The stored plan is the one received less what pruning erased, here in today's frame.
        self._global_plan = inp.plan[min(self._pruned, inp.plan.shape[0]) :]
        latch = p.latch_xy_goal_tolerance
        if self._global_plan.shape[0] and goal_reached(
            p, self._goal, inp.pose, inp.velocity, self._global_plan[-1], latch
        ):
            return Decision(ZERO.copy(), DecisionStatus.GOAL_REACHED, "goal_reached")
        local = self._local_plan(inp)
        if local.shape[0] == 0:
            return Decision(ZERO.copy(), DecisionStatus.NO_PLAN, "no_plan")
        tick = self._targets(inp, local)
        scales = tuple(c.scale(tick) for c in self.critics)
        if position_reached(p, self._goal, inp.pose, self._global_plan[-1], latch):
            return self._stop_rotate(inp, tick, scales, start)
        return self._find_best_path(inp, tick, scales, start)

    def _set_plan(self, key: str) -> None:
        for critic in self.critics:
            critic.reset()
        self._goal.latched = False
        self._plan_key = key
        self._pruned = 0

    def _local_plan(self, inp: PlannerInput) -> F64:
        """getLocalPlan: the window of the stored plan, pruned (stored plan too) if prune_plan."""
        assert self._global_plan is not None
        if self._global_plan.shape[0] == 0:
            return self._global_plan.copy()
        local = transform_plan(self._global_plan, inp.pose, inp.costmap)
        if self.config.params.prune_plan and local.shape[0]:
            pruned = prune_plan(local, inp.pose)
            # the original erases as many points from the front of the stored plan
            erased = local.shape[0] - pruned.shape[0]
            self._pruned += erased
            self._global_plan = self._global_plan[erased:]
            local = pruned
        return local

    def _targets(self, inp: PlannerInput, local: F64) -> Tick:
        """updatePlanAndLocalCosts: the critics' targets (the nose goal's plan, alignment's)."""
        p = self.config.params
        pos = gen.as_f32(inp.pose)
        px, py = float(pos[0]), float(pos[1])
        gx, gy = float(local[-1, 0]), float(local[-1, 1])
        sq_dist = (px - gx) * (px - gx) + (py - gy) * (py - gy)
        fpd = p.forward_point_distance
        angle = math.atan2(gy - py, gx - px)
        front = local.copy()
        front[-1, 0] = gx + fpd * math.cos(angle)
        front[-1, 1] = gy + fpd * math.sin(angle)
        far = sq_dist > fpd * fpd * p.cheat_factor
        if far:
            self._align_targets = local
        vel = gen.as_f32([inp.velocity[0], inp.velocity[1], gen.quaternion_yaw(inp.velocity[2])])
        footprint = self.config.footprint
        targets = self._align_targets
        return Tick(p, inp.costmap, footprint, pos, vel, local, front, targets, far)

    def _find_best_path(
        self, inp: PlannerInput, tick: Tick, scales: tuple[float, ...], start: float
    ) -> Decision:
        t0 = perf_counter()
        if self._static is not None:
            flags = self.critics[0].flags  # type: ignore[attr-defined]
            cycle = fast.find_best_path(
                self.config.params, self._static, tick, self.config.sim_period, scales,
                tuple(flags[k] for k in ONLY_FLAGS), self._buffers,
            )  # fmt: skip
            for critic in self.critics:
                if isinstance(critic, MapGridCritic):
                    critic.grids = cycle.grids
            velocities = (cycle.vx, cycle.vy, cycle.omega)
            scored, best, command, rollout = cycle.scored, cycle.best, cycle.command, cycle.rollout
            t1 = t2 = perf_counter()  # one kernel call: prepared, rolled out and scored
        else:
            samples, scored, rolled, t1, t2 = self._score_general(tick, scales)
            best, rollout = scored.best(), rolled.of
            command = rolled.commands[best] if best >= 0 else None
            s = samples.astype(np.float64)
            velocities = (s[:, 0].copy(), s[:, 1].copy(), s[:, 2].copy())
        if command is not None:
            for critic in self.critics:
                critic.debrief(tick, command)
        t3 = perf_counter()
        sample_set = self._sample_set(velocities, scored, scales, best, rollout, "window")
        timings = {"prepare": t1 - t0, "rollout": t2 - t1, "critics": t3 - t2}
        if self._static is not None:
            timings = {"kernel": t1 - t0, "debrief": t3 - t2}
        timings["total"] = perf_counter() - start
        if command is None:
            return Decision(
                ZERO.copy(),
                DecisionStatus.NO_VALID_TRAJECTORY,
                "sampling",
                samples=sample_set,
                timings=timings,
            )
        c = command
        cmd = np.array([float(c[0]), float(c[1]), gen.quaternion_yaw(float(c[2]))])
        cost = float(scored.total[best])
        return Decision(
            cmd, DecisionStatus.OK, "sampling", cost, samples=sample_set, timings=timings
        )

    def _score_general(
        self, tick: Tick, scales: tuple[float, ...]
    ) -> tuple[gen.F32, Scored, gen.Rollouts, float, float]:
        """findBestPath through the critic list: prepare, generate, roll out, score_samples."""
        p = self.config.params
        for critic in self.critics:
            critic.prepare(tick)
        t1 = perf_counter()
        pos, vel = tick.pose, tick.velocity
        goal = gen.as_f32(tick.local_plan[-1])
        lo, hi = gen.velocity_window(p, pos, vel, goal, self.config.sim_period)
        samples = gen.sample_velocities(lo, hi, gen.sample_counts(p))
        status = gen.speed_status(p, samples)
        steps = gen.step_counts(p, samples)
        status[(status == SampleStatus.KEPT) & (steps == 0)] = SampleStatus.NO_MOTION
        rolled = gen.rollouts(p, pos, vel, samples, steps, status == SampleStatus.KEPT)
        t2 = perf_counter()
        scored = score_samples(self.critics, scales, self._reasons, Batch(tick, rolled), status)
        return samples, scored, rolled, t1, t2

    def _check(
        self, tick: Tick, scales: tuple[float, ...], sample: tuple[float, float, float]
    ) -> Scored:
        """DWAPlanner::checkTrajectory: one sample scored by every critic, flags cleared first.

        A sample the generator refuses (too slow, too fast, no motion) leaves an empty
        trajectory of zero velocity, which every critic scores 0: the check passes.
        """
        p = self.config.params
        # the original clears the oscillation flags here: every critic's reset()
        for critic in self.critics:
            critic.reset()
        pos, vel = tick.pose, tick.velocity
        samples = gen.as_f32([sample]).reshape(1, 3)
        status = gen.speed_status(p, samples)
        steps = gen.step_counts(p, samples)
        status[(status == SampleStatus.KEPT) & (steps == 0)] = SampleStatus.NO_MOTION
        if status[0] != SampleStatus.KEPT:
            return Scored(np.full((1, len(self.critics)), np.nan), np.zeros(1), status, status)
        rolled = gen.rollouts(p, pos, vel, samples, steps, status == SampleStatus.KEPT)
        return score_samples(self.critics, scales, self._reasons, Batch(tick, rolled), status)

    def _stop_rotate(
        self, inp: PlannerInput, tick: Tick, scales: tuple[float, ...], start: float
    ) -> Decision:
        p = self.config.params
        assert self._global_plan is not None
        checks: list[tuple[tuple[float, float, float], Scored]] = []

        def check(sample: tuple[float, float, float]) -> bool:
            scored = self._check(tick, scales, sample)
            checks.append((sample, scored))
            return bool(scored.total[0] >= 0.0)

        step = stop_rotate(
            p,
            self._goal,
            inp.pose,
            inp.velocity,
            self._global_plan[-1],
            self.config.sim_period,
            p.latch_xy_goal_tolerance,
            check,
        )
        status = DecisionStatus.OK if step.ok else DecisionStatus.NO_VALID_TRAJECTORY
        sample_set = None
        cost = float("nan")
        if checks:
            sample, scored = checks[-1]
            v = np.array(gen.as_f32(sample), dtype=np.float64)
            chosen = 0 if step.ok else -1
            velocities = (v[0:1].copy(), v[1:2].copy(), v[2:3].copy())
            sample_set = self._sample_set(velocities, scored, scales, chosen, None, step.mode)
            cost = float(scored.total[0]) if step.ok else cost
        timings = {"total": perf_counter() - start}
        return Decision(
            np.array(step.command, dtype=np.float64),
            status,
            step.mode,
            cost,
            samples=sample_set,
            timings=timings,
        )

    def _sample_set(
        self,
        velocities: tuple[F64, F64, F64],
        scored: Scored,
        scales: tuple[float, ...],
        chosen: int,
        rollout: Callable[[int], F64] | None,
        group: str,
    ) -> SampleSet:
        vx, vy, omega = velocities
        n = vx.shape[0]
        chosen_rollout = rollout(chosen).copy() if rollout is not None and chosen >= 0 else None
        every = None
        if self.keep_rollouts and rollout is not None:
            every = tuple(rollout(i).copy() for i in range(n))
        return SampleSet(
            vx=vx,
            vy=vy,
            omega=omega,
            status=scored.status,
            terms=scored.terms,
            term_names=self.term_names,
            term_scales=np.array(scales, dtype=np.float64),
            total=scored.total,
            group=np.zeros(n, dtype=np.int8),
            group_names=(group,),
            chosen=chosen,
            chosen_rollout=chosen_rollout,
            rollouts=every,
            reason=scored.reason,
            reason_names=self._reasons.names,
        )

    def describe(
        self, inp: PlannerInput | None = None, decision: Decision | None = None
    ) -> WindowDescription:
        """The tick's velocity sets for ``plot-window`` (:mod:`dwatune.planners.description`)."""
        return dwa_description(self.config.params, self.config.sim_period, inp, decision)
