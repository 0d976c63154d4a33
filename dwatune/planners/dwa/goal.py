"""base_local_planner's LatchedStopRotateController, as DWAPlannerROS uses it (planners.md 4).

Within the xy tolerance of the goal (or latched there) the sampling is bypassed: with the yaw
within tolerance the command is zero; else, until the robot has stopped once, it slows down at
the acceleration limits over one sim period; then it turns in place toward the goal yaw. Both
commands must pass the planner's trajectory check, else the command is zero and the cycle
fails.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from dwatune.planners.dwa.generator import acc_limits, quaternion_yaw
from dwatune.planners.dwa.params import DWAParams
from dwatune.types import F64

Check = Callable[[tuple[float, float, float]], bool]
"""The trajectory check of a (vx, vy, w) sample from the current pose and velocity."""


def normalize_angle(angle: float) -> float:
    """Return ``angle`` in (-pi, pi], as ROS ``angles::normalize_angle`` computes it."""
    two_pi = 2.0 * math.pi
    a = math.fmod(math.fmod(angle, two_pi) + two_pi, two_pi)
    return a - two_pi if a > math.pi else a


def shortest_angular_distance(start: float, end: float) -> float:
    """Return the signed angle turning ``start`` into ``end`` (``angles`` semantics)."""
    return normalize_angle(end - start)


def stopped(params: DWAParams, velocity: F64) -> bool:
    """Return whether the odometry twist is within the stopped velocities (both axes, and w)."""
    return (
        abs(float(velocity[2])) <= params.theta_stopped_vel
        and abs(float(velocity[0])) <= params.trans_stopped_vel
        and abs(float(velocity[1])) <= params.trans_stopped_vel
    )


def _sign(x: float) -> float:
    return -1.0 if x < 0.0 else 1.0


def stop_command(params: DWAParams, velocity: F64, sim_period: float) -> tuple[float, float, float]:
    """Return stopWithAccLimits' command: each axis |v| reduced by a h, never past zero."""
    acc = acc_limits(params)
    w = quaternion_yaw(float(velocity[2]))
    vx, vy = float(velocity[0]), float(velocity[1])
    return (
        _sign(vx) * max(0.0, abs(vx) - float(acc[0]) * sim_period),
        _sign(vy) * max(0.0, abs(vy) - float(acc[1]) * sim_period),
        _sign(w) * max(0.0, abs(w) - float(acc[2]) * sim_period),
    )


def rotate_command(
    params: DWAParams, yaw: float, goal_yaw: float, velocity: F64, sim_period: float
) -> float:
    """Return rotateToGoal's w toward ``goal_yaw``.

    |d| clamped to [min_vel_theta, max_vel_theta], then to the acceleration band around |w|,
    then to sqrt(2 a |d|) (to stop in time), then clamped again (the minimum wins); sign of d.
    """
    acc = float(acc_limits(params)[2])
    w = quaternion_yaw(float(velocity[2]))
    diff = shortest_angular_distance(yaw, goal_yaw)
    lo, hi = params.min_vel_theta, params.max_vel_theta
    v = min(hi, max(lo, abs(diff)))
    v = min(max(abs(v), abs(w) - acc * sim_period), abs(w) + acc * sim_period)
    v = min(math.sqrt(2.0 * acc * abs(diff)), abs(v))
    v = min(hi, max(lo, v))
    return -v if diff < 0.0 else v


@dataclass(slots=True)
class StopRotateState:
    """The controller's state: the xy latch and whether it is turning toward the goal yaw."""

    latched: bool = False
    rotating: bool = False


@dataclass(frozen=True, slots=True)
class GoalStep:
    """One stop-rotate cycle: the mode, the command, whether it passed, the sample it checked."""

    mode: str
    command: tuple[float, float, float]
    ok: bool
    checked: tuple[float, float, float] | None


def position_reached(
    params: DWAParams, state: StopRotateState, pose: F64, goal: F64, latch_enabled: bool
) -> bool:
    """isPositionReached: within the xy tolerance, or latched (sets the latch either way)."""
    dist = math.hypot(float(goal[0]) - float(pose[0]), float(goal[1]) - float(pose[1]))
    if (latch_enabled and state.latched) or dist <= params.xy_goal_tolerance:
        state.latched = True
        return True
    return False


def goal_reached(
    params: DWAParams,
    state: StopRotateState,
    pose: F64,
    velocity: F64,
    goal: F64,
    latch_enabled: bool,
) -> bool:
    """isGoalReached: position (or latch), yaw within tolerance, and stopped."""
    dist = math.hypot(float(goal[0]) - float(pose[0]), float(goal[1]) - float(pose[1]))
    if not ((latch_enabled and state.latched) or dist <= params.xy_goal_tolerance):
        return False
    if latch_enabled:
        state.latched = True
    angle = shortest_angular_distance(float(pose[2]), float(goal[2]))
    return abs(angle) <= params.yaw_goal_tolerance and stopped(params, velocity)


def stop_rotate(
    params: DWAParams,
    state: StopRotateState,
    pose: F64,
    velocity: F64,
    goal: F64,
    sim_period: float,
    latch_enabled: bool,
    check: Check,
) -> GoalStep:
    """computeVelocityCommandsStopRotate: zero, stop, or rotate, each command checked."""
    if latch_enabled:
        state.latched = True
    angle = shortest_angular_distance(float(pose[2]), float(goal[2]))
    zero = (0.0, 0.0, 0.0)
    if abs(angle) <= params.yaw_goal_tolerance:
        state.rotating = False
        return GoalStep("stop", zero, True, None)
    if not state.rotating and not stopped(params, velocity):
        cmd = stop_command(params, velocity, sim_period)
        ok = check(cmd)
        return GoalStep("stop", cmd if ok else zero, ok, cmd)
    state.rotating = True
    w = rotate_command(params, float(pose[2]), float(goal[2]), velocity, sim_period)
    cmd = (0.0, 0.0, w)
    ok = check(cmd)
    return GoalStep("rotate_to_goal", cmd if ok else zero, ok, cmd)
