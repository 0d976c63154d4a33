"""The closed loop: a move_base-like supervisor driving a simulated robot with a local planner.

The simulated robot publishes its odometry, scans, tf and plans (:mod:`dwatune.simulate.record`),
and each control tick (``controller_frequency``, on the same tick grid a replay of the run's
recording has) is a frame made from those messages, planned by the tick engine
(:class:`~dwatune.engine.Engine`: the local costmap updated from the latest scan, the planner
asked), as a replay plans a recording's frames; the supervisor acts on the decision as
move_base's ``executeCycle`` does:

- GOAL_REACHED ends the run: succeeded;
- a valid command is sent to the base; otherwise the base gets zero and the plan is made
  again, and once no valid command came for ``controller_patience`` seconds the next recovery
  runs (move_base's defaults: a conservative costmap reset, a clearing rotation, an aggressive
  reset, a clearing rotation; the rotations only with ``clearing_rotation_allowed``, none
  without ``recovery_behavior_enabled``); with every recovery spent, the run is stuck;
- no progress of ``oscillation_distance`` for ``oscillation_timeout`` seconds (when positive)
  also runs the next recovery.

A costmap reset is clear_costmap_recovery's: a costmap's obstacle layer, when its name is among
the reset's ``layer_names`` (default ``obstacles``: BARN's ``obstacles_layer`` and costmap_2d's
own ``obstacle_layer`` are not, so there a reset clears nothing), is cleared outside a square of
``conservative_reset_dist`` (3 m) or, for the aggressive reset, 4 circumscribed radii of the
padded footprint around the robot. The rotation is rotate_recovery's: one turn to the left at
``sqrt(2 acc_lim_theta dist_left)`` clamped to ``[min_in_place_vel_theta, max_vel_theta]``
(``dist_left`` is pi minus the angle turned, so it ends at full speed), done within
``yaw_goal_tolerance`` of the start after passing half a turn, and abandoned at once when the
padded footprint would meet a lethal cell of the local costmap (updated meanwhile) anywhere on
what is left of the turn. The global plan is made on the global costmap
(:class:`~dwatune.simulate.config.GlobalCostmapSpec`): the map's static one, or, without a static
layer (BARN's), one marked from the scans in odom (:mod:`dwatune.simulate.global_costmap`),
first after the first scan. The plan is made at ``planner_frequency`` (0: at the start and
whenever move_base would replan); a failed replan keeps the previous plan. A replan asked for by
a tick's decision is made at the next scan or tick, from the pose then (move_base's planner
thread runs between control cycles), so that a tick's frame never sees a plan made after it.
The base integrates at the profile's ``integration_step``, shortened where needed so that a
whole number of steps fills the control period.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Sequence
from contextlib import nullcontext
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from dwatune.costmap import LocalCostmap, inflate
from dwatune.costmap.clearance import ObstacleDistance
from dwatune.engine import BuiltCostmaps, Engine
from dwatune.errors import DwatuneError
from dwatune.footprint import Footprint
from dwatune.geometry import compose, inverse, wrap_angle
from dwatune.planners.base import load_planner
from dwatune.profiles import Profile, resolve_profile
from dwatune.recording.writer import RecordingWriter
from dwatune.simulate.config import LaserSpec, SimConfig, sim_config
from dwatune.simulate.global_costmap import SensedCostmap, clear_outside
from dwatune.simulate.metrics import Outcome, barn_score, smoothness
from dwatune.simulate.navfn import Navfn, plan_length
from dwatune.simulate.raycast import GridCaster
from dwatune.simulate.record import ODOM, SIM_START_NS, Published, open_writer
from dwatune.simulate.robot import Base
from dwatune.simulate.world import OccupancyMap
from dwatune.types import F64, Costmap, Decision, DecisionStatus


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
    """A finished run: its outcome, the per-tick trace, the first global plan (map), the wall
    seconds spent in each part (``scan``, ``costmap``, ``planning``, ``global_planner``,
    ``frame``: the ticks' frames from the messages, ``row``: the engine's row of a tick, its
    obstacle distances and rollout check; ``total``) and the engine's row of every planned
    tick (the replay's columns)."""

    outcome: Outcome
    trace: Trace
    plan: F64
    timings: dict[str, float]
    rows: list[dict[str, Any]] = field(default_factory=list)


@dataclass(slots=True)
class Loop:
    """The state the supervisor reads and changes."""

    world: OccupancyMap
    profile: Profile[Any]
    config: SimConfig
    engine: Engine
    base: Base
    published: Published
    gcm: Costmap
    navfn: Navfn  # navfn on the global costmap, its costs computed once
    goal: F64
    replan_due: bool = False
    sensed: SensedCostmap | None = None  # the global costmap marked from the scans, if so
    sensed_navfn: Navfn | None = None  # navfn on its latest costs
    rows: list[dict[str, Any]] = field(default_factory=list)
    plans: dict[bytes, F64] = field(default_factory=dict)  # the last plan, by its grid plan
    timings: dict[str, float] = field(
        default_factory=lambda: dict.fromkeys(
            ("scan", "costmap", "planning", "global_planner", "frame", "row"), 0.0
        )
    )


def scan_costmaps(profile: Profile[Any]) -> BuiltCostmaps:
    """The local costmap the engine updates from the scans, in ``odom`` (as a replay's)."""

    def fresh() -> LocalCostmap:
        return LocalCostmap(profile.costmap, profile.footprint, frame_id=ODOM)

    return BuiltCostmaps(fresh(), fresh)


def cast_scan(world: OccupancyMap, laser: LaserSpec, base: Base) -> F64:
    """The laser's ranges cast in the world from its true pose (with the scan noise drawn from
    the base's generator); +inf where nothing is within range."""
    mount, angles = _beams(laser)
    origin = world.to_grid(compose(base.pose, mount))
    ranges = _caster(world).cast(origin, angles, laser.range_max)
    if laser.scan_noise > 0.0:
        ranges = ranges + base.rng.normal(0.0, laser.scan_noise, ranges.shape[0])
    return np.where(ranges <= laser.range_max, ranges, np.inf)


@functools.lru_cache(maxsize=8)
def _beams(laser: LaserSpec) -> tuple[F64, F64]:
    """The laser's mount pose and beam angles, made once per laser."""
    mount = np.asarray(laser.pose, dtype=np.float64)
    angles = np.asarray(laser.angle_min + laser.angle_increment * np.arange(laser.beams))
    mount.setflags(write=False)
    angles.setflags(write=False)
    return mount, angles


@functools.lru_cache(maxsize=8)
def _caster(world: OccupancyMap) -> GridCaster:
    """The world's ray caster, built once per world (its distance grid costs a few ms)."""
    return GridCaster(world.occupied, world.resolution)


def _planned_tick(loop: Loop, index: int, t_ns: int) -> Decision:
    """The tick's frame from the published messages, planned by the engine."""
    t0 = time.perf_counter()
    frame = loop.published.frame(index, t_ns)
    t1 = time.perf_counter()
    tick = loop.engine.step(frame)
    engine_s = time.perf_counter() - t1
    costmap_s, plan_s = tick.row["costmap_ms"] / 1e3, tick.row["plan_ms"] / 1e3
    loop.timings["frame"] += t1 - t0
    loop.timings["costmap"] += costmap_s
    loop.timings["planning"] += plan_s
    loop.timings["row"] += engine_s - costmap_s - plan_s
    loop.rows.append(tick.row)
    loop.published.decision(t_ns, tick.decision)
    return tick.decision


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


def _plan(
    world: OccupancyMap, navfn: Navfn, pose: F64, goal: F64, memo: dict[bytes, F64] | None = None
) -> F64:
    """navfn's plan from ``pose`` to ``goal`` in the map frame; with ``memo``, a grid plan
    equal to the last one (bit for bit: a replan from the same cells) is not moved again."""
    grid_plan = navfn.plan(world.to_grid(pose), world.to_grid(goal), shown=(pose, goal))
    if memo is None:
        return np.asarray(world.from_grid(grid_plan))
    key = grid_plan.tobytes()
    if key not in memo:
        memo.clear()
        memo[key] = np.asarray(world.from_grid(grid_plan))
    return memo[key].copy()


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
    record: Path | None = None,
    laser: LaserSpec | None = None,
    run: int = 0,
    resolved: Profile[Any] | None = None,
) -> SimulationResult:
    """Drive ``planner_name`` with ``profile`` files (and ``--set`` overrides) from ``start``
    ``[x, y, yaw]`` to ``goal`` ``[x, y]`` or ``[x, y, yaw]`` (map frame) in ``world``.

    Without a goal yaw the goal faces along the plan's last leg. ``recovery`` False turns
    every recovery off. With ``goal_radius_m`` the run also succeeds once the true pose is that
    close to the goal at a control tick (BARN's rule). ``record`` (``.bag`` or ``.mcap``)
    writes the run as a recording (:mod:`dwatune.simulate.record`). ``laser`` replaces the
    laser of the profile's ``dwatune:`` block when that has none. ``run`` is added to the
    realism seed (repeated runs of one world differ). ``resolved`` is the planner's profile
    already resolved from ``profile`` and ``sets`` (a sweep's configuration). Raises
    PlacementError for a start or goal off the map or in an obstacle, NoPathError when the
    global planner finds no path, RecordingError when ``record`` cannot be written, all before
    any step. The first plan (the result's ``plan`` and the reference length) is made on the
    map's static costmap even when the robot's plans come from a sensed global costmap.
    """
    cls = load_planner(planner_name)
    prof = resolved or resolve_profile(cls.Params, list(profile), list(sets))
    config = sim_config(list(profile), prof.params)
    if laser is not None and not config.laser_set:
        config = replace(config, laser=replace(laser, scan_noise=config.laser.scan_noise))
    start_pose = np.asarray(start, dtype=np.float64).reshape(3)
    goal_pose = np.zeros(3)
    g = np.asarray(goal, dtype=np.float64).reshape(-1)
    goal_pose[: g.shape[0]] = g[:3]
    cp = prof.costmap
    body = Footprint.build(cp.footprint, cp.robot_radius, 0.0)
    check_placement(world, body, start_pose, goal_pose)
    gcm = global_costmap(world, prof)
    navfn = Navfn(gcm)
    plan = _plan(world, navfn, start_pose, goal_pose)
    if g.shape[0] < 3 and plan.shape[0] >= 3:
        last = plan[-1, :2] - plan[-3, :2]
        goal_pose[2] = plan[-1, 2] = math.atan2(last[1], last[0])
    reference = plan_length(plan) if reference_length_m is None else reference_length_m
    period_ns = round(1e9 / prof.controller_frequency)
    per_tick = max(1, round(period_ns / (config.base.step_s * 1e9)))
    spec = replace(config.base, step_s=period_ns / per_tick / 1e9)
    with open_writer(record) if record is not None else nullcontext() as writer:
        loop = Loop(
            world, prof, replace(config, base=spec),
            Engine.build(cls, prof, scan_costmaps(prof), SIM_START_NS),
            Base(spec, start_pose, np.random.default_rng(config.seed + run)),
            Published(config.laser, writer if isinstance(writer, RecordingWriter) else None),
            gcm, navfn, goal_pose, sensed=sensed_costmap(config, prof),
        )  # fmt: skip
        loop.published.start(SIM_START_NS, world, goal_pose)
        if loop.sensed is None:
            loop.published.global_plan(SIM_START_NS, plan)
        return _drive(loop, body, timeout_s, recovery, reference, plan, goal_radius_m, per_tick)


def sensed_costmap(config: SimConfig, profile: Profile[Any]) -> SensedCostmap | None:
    """The global costmap marked from the scans (in odom) when the profile's has no static
    layer, else None."""
    spec = config.global_costmap
    if not spec.sensed:
        return None
    params = replace(
        profile.costmap, width=int(spec.width), height=int(spec.height),
        resolution=spec.resolution, update_frequency=spec.update_frequency,
    )  # fmt: skip
    return SensedCostmap(params, profile.footprint, (spec.origin_x, spec.origin_y), frame_id=ODOM)


def _drive(
    loop: Loop, body: Footprint, timeout_s: float, recovery: bool, reference: float,
    first_plan: F64, goal_radius_m: float | None, per_tick: int,
) -> SimulationResult:  # fmt: skip
    wall = time.perf_counter()
    cfg, base, pub, goal = loop.config, loop.base, loop.published, loop.goal
    sup = cfg.supervisor
    period_ns = round(1e9 / loop.profile.controller_frequency)
    per_scan = max(1, round(1.0 / (cfg.laser.rate * cfg.base.step_s)))
    plan_period_ns = round(1e9 / sup.planner_frequency) if sup.planner_frequency > 0.0 else 0
    next_plan_ns = plan_period_ns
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
    rotation: _Rotation | None = None
    min_clear, path_len = math.inf, 0.0
    poses: list[F64] = []  # the true poses (n, 3) stepped since the last control tick
    k = 0
    while True:
        rel_ns = k * period_ns // per_tick
        t_ns, t = SIM_START_NS + rel_ns, rel_ns / 1e9
        pub.odometry(t_ns, base.odom, base.measured)
        if loop.replan_due:
            _replan(loop, t_ns)
        if k % per_scan == 0:
            t0 = time.perf_counter()
            pub.scan_ranges(t_ns, cast_scan(loop.world, cfg.laser, base))
            loop.timings["scan"] += time.perf_counter() - t0
            if loop.sensed is not None and pub.scan is not None:
                t0 = time.perf_counter()
                loop.sensed.update(base.odom, (pub.scan,), t_ns)
                loop.timings["global_planner"] += time.perf_counter() - t0
                if k == 0:
                    _replan(loop, t_ns)
        if k % per_tick == 0:
            pub.map_to_odom(t_ns, base.map_to_odom)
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
            if plan_period_ns and rel_ns >= next_plan_ns:
                next_plan_ns += plan_period_ns
                _replan(loop, t_ns)
            if math.hypot(*(base.pose[:2] - osc_pose[:2])) >= sup.oscillation_distance:
                last_reset, osc_pose = t, base.pose.copy()
                if trigger == "oscillation":
                    recovery_index = 0
            cmd = np.zeros(3)
            label = "recovery"
            clearing = False
            if rotation is not None:
                w, done = rotation.step(loop, rel_ns // period_ns, t_ns)
                cmd = np.array([0.0, 0.0, w])
                if done:
                    rotation = None
                    loop.replan_due = True
            elif sup.oscillation_timeout > 0.0 and t - last_reset > sup.oscillation_timeout:
                clearing, trigger = True, "oscillation"
            else:
                decision = _planned_tick(loop, rel_ns // period_ns, t_ns)
                label = str(decision.status)
                if decision.status is DecisionStatus.GOAL_REACHED:
                    status, reason = "succeeded", "the planner's goal check passed"
                    pub.command(t_ns, cmd)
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
                    loop.replan_due = True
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
                    _reset_costmaps(loop, aggressive=recovery_index > 1)
                    loop.replan_due = True
                else:
                    rotation = _Rotation(loop)
            base.command(cmd)
            pub.command(t_ns, cmd)
            _record(trace, t, base, cmd, label)
        # Up to the next scan or control tick in one call.
        steps = min(per_scan - k % per_scan, per_tick - k % per_tick)
        before = base.pose[:2].copy()
        stepped = base.advance(steps)
        path_len += float(np.sum(np.hypot(*np.diff(stepped[:, :2], axis=0, prepend=[before]).T)))
        poses.append(stepped)
        k += steps
    dt = period_ns / 1e9
    acc, jerk, acc_w, jerk_w = smoothness(np.asarray(trace.velocity), dt)
    time_s = trace.time_s[-1] if trace.time_s else 0.0
    outcome = Outcome(
        status, reason, time_s, path_len, min_clear, acc, jerk, acc_w, jerk_w, recoveries,
        len(trace.time_s), reference, barn_score(status == "succeeded", time_s, reference),
    )  # fmt: skip
    timings = {**loop.timings, "total": time.perf_counter() - wall}
    return SimulationResult(outcome, trace, first_plan, timings, loop.rows)


def _reset_costmaps(loop: Loop, aggressive: bool) -> None:
    """clear_costmap_recovery's conservative or aggressive reset (module docstring) of the
    local costmap and the sensed global one, each where its obstacle layer is named among
    the reset's layers."""
    spec = loop.config.global_costmap
    which = 1 if aggressive else 0
    distance = (
        4.0 * loop.profile.footprint.circumscribed_radius
        if aggressive
        else loop.config.supervisor.conservative_reset_dist
    )
    x, y = float(loop.base.odom[0]), float(loop.base.odom[1])
    local = loop.engine.costmaps
    if spec.clearable_local[which] and isinstance(local, BuiltCostmaps):
        maker = local.maker
        if isinstance(maker, LocalCostmap):
            clear_outside(maker, x, y, distance)
    if loop.sensed is not None and spec.clearable_global[which]:
        clear_outside(loop.sensed, x, y, distance)


class _Rotation:
    """rotate_recovery's ``runBehavior`` (module docstring), one control period a step."""

    def __init__(self, loop: Loop) -> None:
        self.start_offset = -float(wrap_angle(loop.base.odom[2]))
        self.got_180 = False
        self._distance: ObstacleDistance | None = None

    def step(self, loop: Loop, index: int, t_ns: int) -> tuple[float, bool]:
        """The turn rate to send at ``t_ns`` and whether the rotation ends with it (done, or
        abandoned with rate 0 for a potential collision)."""
        rot = loop.config.rotation
        # The local costmap keeps updating while the recovery runs (the map update thread).
        costmap, _ = loop.engine.costmaps.at(loop.published.frame(index, t_ns))
        x, y, yaw = (float(v) for v in loop.base.odom)
        current = float(wrap_angle(wrap_angle(yaw) + self.start_offset))
        dist_left = math.pi - current
        angles = yaw + np.arange(0.0, dist_left, rot.sim_granularity)
        if self._distance is None or self._distance.costmap is not costmap:
            self._distance = ObstacleDistance(costmap)
        poses = np.column_stack([np.full_like(angles, x), np.full_like(angles, y), angles])
        if angles.size and self._distance.along(loop.profile.footprint, poses) == 0.0:
            return 0.0, True
        vel = math.sqrt(2.0 * rot.acc_lim_theta * dist_left)
        vel = min(max(vel, rot.min_in_place_vel_theta), rot.max_vel_theta)
        if current < 0.0:
            self.got_180 = True
        return vel, self.got_180 and current >= -rot.yaw_goal_tolerance


def _replan(loop: Loop, t_ns: int) -> None:
    """A new global plan published at ``t_ns``; a failure keeps the previous plan. On the
    static costmap from the true pose (move_base's planner sees the localised pose); on the
    sensed one, in odom from the odometry pose, moved into the map."""
    loop.replan_due = False
    t0 = time.perf_counter()
    try:
        if loop.sensed is None:
            plan = _plan(loop.world, loop.navfn, loop.base.pose, loop.goal, loop.plans)
        else:
            plan = _sensed_plan(loop)
    except DwatuneError:
        if loop.published.plan is None:  # no plan at all yet: the static one to start with
            loop.published.global_plan(
                t_ns, _plan(loop.world, loop.navfn, loop.base.pose, loop.goal)
            )
        return
    finally:
        loop.timings["global_planner"] += time.perf_counter() - t0
    plan[-1] = loop.goal
    loop.published.global_plan(t_ns, plan)


def _sensed_plan(loop: Loop) -> F64:
    """navfn on the sensed global costmap's latest costs (its costs made again only when they
    changed), from the odometry pose to the goal in odom; the plan in the map."""
    assert loop.sensed is not None
    costmap = loop.sensed.costmap
    if costmap is None:
        msg = "the sensed global costmap has had no update yet"
        raise DwatuneError(msg)
    last = loop.sensed_navfn
    if last is None or not np.array_equal(last.costmap.data, costmap.data):
        last = loop.sensed_navfn = Navfn(costmap)
    map_to_odom = loop.base.map_to_odom
    goal = compose(inverse(map_to_odom), loop.goal)
    odom_plan = last.plan(loop.base.odom, goal, shown=(loop.base.pose, loop.goal))
    return np.asarray(compose(map_to_odom, odom_plan))


def _record(trace: Trace, t: float, base: Base, cmd: F64, status: str) -> None:
    trace.time_s.append(t)
    trace.pose.append(base.pose.copy())
    trace.odom.append(base.odom.copy())
    trace.velocity.append(base.velocity.copy())
    trace.command.append(np.asarray(cmd, dtype=np.float64).copy())
    trace.status.append(status)
