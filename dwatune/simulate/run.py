"""The closed loop: a move_base-like supervisor driving a simulated robot with a local planner.

Each control tick (``controller_frequency``) :func:`control_tick` builds what the planner sees
(the local costmap updated from the latest simulated scan, the odometry, the global plan moved
from ``map`` into ``odom``) and asks the planner; the supervisor acts on its decision as
move_base's ``executeCycle`` does:

- GOAL_REACHED ends the run: succeeded;
- a valid command is sent to the base; otherwise the base gets zero and the plan is made
  again, and once no valid command came for ``controller_patience`` seconds the next recovery
  runs (move_base's defaults: a conservative costmap reset, a clearing rotation, an aggressive
  reset, a clearing rotation; the rotations only with ``clearing_rotation_allowed``, none
  without ``recovery_behavior_enabled``); with every recovery spent, the run is stuck;
- no progress of ``oscillation_distance`` for ``oscillation_timeout`` seconds (when positive)
  also runs the next recovery.

A costmap reset here starts the local costmap afresh (the original clears only the cells
beyond a distance; in a static world the next scan marks the same obstacles again). The
rotation turns one full circle at rotate_recovery's defaults (0.4 to 1.0 rad/s, 3.2 rad/s^2)
without checking the costmap. The plan is made at ``planner_frequency`` (0: at the start and
whenever move_base would replan); a failed replan keeps the previous plan.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from dwatune.costmap import LocalCostmap, inflate
from dwatune.costmap.clearance import ObstacleDistance
from dwatune.errors import DwatuneError
from dwatune.footprint import Footprint
from dwatune.geometry import compose, inverse, wrap_angle
from dwatune.planners.base import Planner, build_planner, load_planner
from dwatune.profiles import Profile, resolve_profile
from dwatune.simulate.config import SimConfig, sim_config
from dwatune.simulate.metrics import Outcome, barn_score, smoothness
from dwatune.simulate.navfn import U8, make_plan, navfn_costs, plan_length
from dwatune.simulate.raycast import cast_grid
from dwatune.simulate.robot import Base
from dwatune.simulate.world import OccupancyMap
from dwatune.types import F64, Costmap, Decision, DecisionStatus, PlannerInput, Scan

ROTATE_MAX, ROTATE_MIN, ROTATE_ACC, ROTATE_TOLERANCE = 1.0, 0.4, 3.2, 0.1


class PlacementError(DwatuneError):
    """The start or the goal is off the map or inside an obstacle."""


@dataclass(slots=True)
class Trace:
    """Per control tick: time (s), true pose (map), odometry pose, true velocity, command and
    the planner's status."""

    time_s: list[float] = field(default_factory=list)
    pose: list[F64] = field(default_factory=list)
    odom: list[F64] = field(default_factory=list)
    velocity: list[F64] = field(default_factory=list)
    command: list[F64] = field(default_factory=list)
    status: list[str] = field(default_factory=list)


@dataclass(frozen=True, slots=True)
class SimulationResult:
    """A finished run: its outcome, the per-tick trace, the first global plan (map) and the
    wall seconds spent in each part (``scan``, ``costmap``, ``planning``, ``global_planner``,
    ``total``)."""

    outcome: Outcome
    trace: Trace
    plan: F64
    timings: dict[str, float]


@dataclass(slots=True)
class Loop:
    """The state one control tick reads and changes."""

    world: OccupancyMap
    profile: Profile[Any]
    config: SimConfig
    planner: Planner
    base: Base
    local: LocalCostmap
    plan: F64
    navfn: U8  # navfn's costs of the global costmap, computed once
    plan_id: int = 0
    scan: Scan | None = None
    timings: dict[str, float] = field(
        default_factory=lambda: dict.fromkeys(
            ("scan", "costmap", "planning", "global_planner"), 0.0
        )
    )


def control_tick(loop: Loop, time_ns: int) -> Decision:
    """One planning cycle: update the local costmap from the latest scan at the odometry pose,
    move the plan into ``odom`` with the current ``map -> odom`` and ask the planner."""
    t0 = time.perf_counter()
    odom_pose = loop.base.odom.copy()
    scans = [loop.scan] if loop.scan is not None else []
    costmap = loop.local.update(odom_pose, scans, time_ns)
    plan_odom = compose(inverse(loop.base.map_to_odom), loop.plan)
    inp = PlannerInput(
        costmap, odom_pose, loop.base.measured.copy(), plan_odom, time_ns, loop.plan_id
    )
    t1 = time.perf_counter()
    decision = loop.planner.plan(inp)
    loop.timings["costmap"] += t1 - t0
    loop.timings["planning"] += time.perf_counter() - t1
    return decision


def simulated_scan(loop: Loop, time_ns: int) -> Scan:
    """A scan cast in the world from the true laser pose, placed at the odometry's laser pose."""
    laser = loop.config.laser
    mount = np.asarray(laser.pose, dtype=np.float64)
    angles = laser.angle_min + laser.angle_increment * np.arange(laser.beams)
    origin = loop.world.to_grid(compose(loop.base.pose, mount))
    ranges = cast_grid(loop.world.occupied, loop.world.resolution, origin, angles, laser.range_max)
    if laser.scan_noise > 0.0:
        ranges = ranges + loop.base.rng.normal(0.0, laser.scan_noise, ranges.shape[0])
    beams = np.where(ranges <= laser.range_max, ranges, np.inf).astype(np.float32)
    return Scan(
        "/scan", laser.frame_id, time_ns, compose(loop.base.odom, mount), laser.angle_min,
        laser.angle_increment, laser.range_min, laser.range_max, beams,
    )  # fmt: skip


def global_costmap(world: OccupancyMap, profile: Profile[Any]) -> Costmap:
    """The global costmap in the grid frame: the static layer inflated with the profile's
    inflation radius and scaling, at the padded footprint's inscribed radius."""
    static = world.static_costs()
    cp = profile.costmap
    data = inflate(
        static.data, world.resolution, profile.footprint.inscribed_radius,
        cp.inflation_radius, cp.cost_scaling_factor,
    )  # fmt: skip
    return Costmap(data, world.resolution, 0.0, 0.0, "map")


def _named(what: str, pose: F64) -> str:
    return f"the {what} ({pose[0]:g}, {pose[1]:g})"


def check_placement(world: OccupancyMap, footprint: Footprint, start: F64, goal: F64) -> None:
    """Raise PlacementError when the start or goal is off the map or in an occupied cell, or
    the footprint at the start overlaps one."""
    for what, pose in (("start", start), ("goal", goal)):
        cell = world.cell_of(pose)
        if cell is None:
            msg = f"{_named(what, pose)} is off the map {world.source or ''}".rstrip()
            raise PlacementError(msg)
        if world.occupied[cell[1], cell[0]]:
            msg = f"{_named(what, pose)} is inside an obstacle of the map"
            raise PlacementError(msg)
    distance = ObstacleDistance(world.static_costs())
    if distance.along(footprint, world.to_grid(start)[None, :]) == 0.0:
        msg = f"the robot's footprint at {_named('start', start)[4:]} overlaps an obstacle"
        raise PlacementError(msg)


def _plan(world: OccupancyMap, gcm: Costmap, costs: U8, pose: F64, goal: F64) -> F64:
    grid_plan = make_plan(
        gcm, world.to_grid(pose), world.to_grid(goal), shown=(pose, goal), costs=costs
    )
    return np.asarray(world.from_grid(grid_plan))


def run_simulation(
    world: OccupancyMap,
    start: Sequence[float],
    goal: Sequence[float],
    planner_name: str,
    profile: Sequence[Path | str],
    sets: Sequence[str] = (),
    timeout_s: float = 100.0,
    recovery: bool = True,
    reference_length_m: float | None = None,
    goal_radius_m: float | None = None,
) -> SimulationResult:
    """Drive ``planner_name`` with ``profile`` files (and ``--set`` overrides) from ``start``
    ``[x, y, yaw]`` to ``goal`` ``[x, y]`` or ``[x, y, yaw]`` (map frame) in ``world``.

    Without a goal yaw the goal faces along the plan's last leg. ``recovery`` False turns
    every recovery off. With ``goal_radius_m`` the run also succeeds once the true pose is that
    close to the goal at a control tick (BARN's rule). Raises PlacementError for a start or
    goal off the map or in an obstacle, NoPathError when the global planner finds no path,
    before any step.
    """
    cls = load_planner(planner_name)
    prof = resolve_profile(cls.Params, list(profile), list(sets))
    config = sim_config(list(profile), prof.params)
    start_pose = np.asarray(start, dtype=np.float64).reshape(3)
    goal_pose = np.zeros(3)
    g = np.asarray(goal, dtype=np.float64).reshape(-1)
    goal_pose[: g.shape[0]] = g[:3]
    cp = prof.costmap
    body = Footprint.build(cp.footprint, cp.robot_radius, 0.0)
    check_placement(world, body, start_pose, goal_pose)
    gcm = global_costmap(world, prof)
    costs = navfn_costs(gcm.data)
    plan = _plan(world, gcm, costs, start_pose, goal_pose)
    if g.shape[0] < 3 and plan.shape[0] >= 3:
        last = plan[-1, :2] - plan[-3, :2]
        goal_pose[2] = plan[-1, 2] = math.atan2(last[1], last[0])
    reference = plan_length(plan) if reference_length_m is None else reference_length_m
    loop = Loop(
        world, prof, config, build_planner(cls, prof.config()),
        Base(config.base, start_pose, np.random.default_rng(config.seed)),
        LocalCostmap(cp, prof.footprint), plan, costs,
    )  # fmt: skip
    return _drive(loop, gcm, goal_pose, body, timeout_s, recovery, reference, plan, goal_radius_m)


def _drive(
    loop: Loop, gcm: Costmap, goal: F64, body: Footprint, timeout_s: float, recovery: bool,
    reference: float, first_plan: F64, goal_radius_m: float | None,
) -> SimulationResult:  # fmt: skip
    wall = time.perf_counter()
    cfg, base = loop.config, loop.base
    sup = cfg.supervisor
    step_ns = round(cfg.base.step_s * 1e9)
    per_tick = max(1, round(1.0 / (loop.profile.controller_frequency * cfg.base.step_s)))
    per_scan = max(1, round(1.0 / (cfg.laser.rate * cfg.base.step_s)))
    per_plan = (
        max(1, round(1.0 / (sup.planner_frequency * cfg.base.step_s)))
        if sup.planner_frequency > 0.0
        else 0
    )
    behaviours = (
        ["reset", "rotate", "reset", "rotate"] if recovery and sup.recovery_behavior_enabled else []
    )
    if not sup.clearing_rotation_allowed:
        behaviours = [b for b in behaviours if b != "rotate"]
    distance = ObstacleDistance(loop.world.static_costs())
    trace = Trace()
    status, reason = "timed_out", f"no outcome within {timeout_s:g} s"
    last_valid = last_reset = 0.0
    osc_pose = base.pose.copy()
    recovery_index, recoveries, trigger = 0, 0, ""
    rotate_left = 0.0
    last_yaw = base.pose[2]
    min_clear, path_len = math.inf, 0.0
    poses: list[F64] = []  # the true poses (n, 3) stepped since the last control tick
    k = 0
    while True:
        t_ns = k * step_ns
        t = t_ns / 1e9
        if k % per_scan == 0:
            t0 = time.perf_counter()
            loop.scan = simulated_scan(loop, t_ns)
            loop.timings["scan"] += time.perf_counter() - t0
        if k % per_tick == 0:
            if poses:
                clear = distance.along(body, loop.world.to_grid(np.concatenate(poses)))
                min_clear = min(min_clear, clear)
                poses.clear()
                if clear == 0.0:
                    status, reason = "collided", "the footprint overlaps an occupied map cell"
                    _record(trace, t, base, np.zeros(3), "collided")  # where it hit, for plots
                    break
            if (
                goal_radius_m is not None
                and math.hypot(*(base.pose[:2] - goal[:2])) <= goal_radius_m
            ):
                status, reason = "succeeded", f"within {goal_radius_m:g} m of the goal"
                _record(trace, t, base, np.zeros(3), "goal_radius")
                break
            if t >= timeout_s:
                break
            if per_plan and k % per_plan == 0 and k > 0:
                _replan(loop, gcm, goal)
            if math.hypot(*(base.pose[:2] - osc_pose[:2])) >= sup.oscillation_distance:
                last_reset, osc_pose = t, base.pose.copy()
                if trigger == "oscillation":
                    recovery_index = 0
            cmd = np.zeros(3)
            label = "recovery"
            clearing = False
            if rotate_left > 0.0:
                turned = abs(float(wrap_angle(base.pose[2] - last_yaw)))
                rotate_left -= turned
                if rotate_left > ROTATE_TOLERANCE:
                    w = min(ROTATE_MAX, max(ROTATE_MIN, math.sqrt(2.0 * ROTATE_ACC * rotate_left)))
                    cmd = np.array([0.0, 0.0, w])
                else:
                    rotate_left = 0.0
                    _replan(loop, gcm, goal)
            elif sup.oscillation_timeout > 0.0 and t - last_reset > sup.oscillation_timeout:
                clearing, trigger = True, "oscillation"
            else:
                decision = control_tick(loop, t_ns)
                label = str(decision.status)
                if decision.status is DecisionStatus.GOAL_REACHED:
                    status, reason = "succeeded", "the planner's goal check passed"
                    _record(trace, t, base, cmd, label)
                    break
                if decision.status is DecisionStatus.OK:
                    cmd = decision.command
                    last_valid = t
                    if trigger == "controlling":
                        recovery_index = 0
                elif t - last_valid > sup.controller_patience:
                    clearing, trigger = True, "controlling"
                else:
                    _replan(loop, gcm, goal)
            if clearing:
                if recovery_index >= len(behaviours):
                    status = "stuck"
                    reason = (
                        f"no valid command for {sup.controller_patience:g} s"
                        if trigger == "controlling"
                        else f"no progress of {sup.oscillation_distance:g} m in"
                        f" {sup.oscillation_timeout:g} s"
                    )
                    reason += f" after {recoveries} recoveries"
                    _record(trace, t, base, cmd, label)
                    break
                action = behaviours[recovery_index]
                recovery_index += 1
                recoveries += 1
                last_reset = t
                if action == "reset":
                    loop.local = LocalCostmap(loop.profile.costmap, loop.profile.footprint)
                    _replan(loop, gcm, goal)
                else:
                    rotate_left = 2.0 * math.pi
            last_yaw = base.pose[2]
            base.command(cmd)
            _record(trace, t, base, cmd, label)
        # Up to the next scan or control tick in one call.
        steps = min(per_scan - k % per_scan, per_tick - k % per_tick)
        before = base.pose[:2].copy()
        stepped = base.advance(steps)
        path_len += float(np.sum(np.hypot(*np.diff(stepped[:, :2], axis=0, prepend=[before]).T)))
        poses.append(stepped)
        k += steps
    dt = 1.0 / loop.profile.controller_frequency
    acc, jerk, acc_w, jerk_w = smoothness(np.asarray(trace.velocity), dt)
    time_s = trace.time_s[-1] if trace.time_s else 0.0
    outcome = Outcome(
        status, reason, time_s, path_len, min_clear, acc, jerk, acc_w, jerk_w, recoveries,
        len(trace.time_s), reference, barn_score(status == "succeeded", time_s, reference),
    )  # fmt: skip
    timings = {**loop.timings, "total": time.perf_counter() - wall}
    return SimulationResult(outcome, trace, first_plan, timings)


def _replan(loop: Loop, gcm: Costmap, goal: F64) -> None:
    """A new global plan from the true pose (move_base's planner sees the localised pose); a
    failure keeps the previous plan."""
    t0 = time.perf_counter()
    try:
        plan = _plan(loop.world, gcm, loop.navfn, loop.base.pose, goal)
    except DwatuneError:
        return
    finally:
        loop.timings["global_planner"] += time.perf_counter() - t0
    plan[-1] = goal
    loop.plan = plan
    loop.plan_id += 1


def _record(trace: Trace, t: float, base: Base, cmd: F64, status: str) -> None:
    trace.time_s.append(t)
    trace.pose.append(base.pose.copy())
    trace.odom.append(base.odom.copy())
    trace.velocity.append(base.velocity.copy())
    trace.command.append(np.asarray(cmd, dtype=np.float64).copy())
    trace.status.append(status)
