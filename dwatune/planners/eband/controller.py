"""eband's differential-drive controller (``differential_drive: true``, the default).

It reads only the band: bubble 0 is the robot, bubble 1 the target, the last bubble the goal
(planners.md section 5). No acceleration limits, no odometry, vy = 0. Two values are float32 in
the original (the distance to the goal and the final-turn yaw error); they are rounded so here.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from dwatune.planners.eband.band import Bubble, normalize_angle
from dwatune.planners.eband.params import EBandParams

SLOW_DOWN_DISTANCE = 0.75
"""Within this distance (m) of the goal the speed cap is lowered (float32 in the original)."""


@dataclass(frozen=True, slots=True)
class DiffCommand:
    """One differential command: ``v`` (m/s) and ``w`` (rad/s), the branch that chose them,
    whether the goal is reached, and the final-turn flag to keep for the next tick."""

    v: float
    w: float
    mode: str
    goal_reached: bool
    final_turn: bool


def _f32(value: float) -> float:
    return float(np.float32(value))


def relative(robot: Bubble, target: Bubble) -> tuple[float, float, float]:
    """Return ``target`` in the robot frame: ``(x, y, bearing)``, bearing = direction to it
    minus the robot's yaw (getFrame1ToFrame2InRefFrameNew)."""
    dx = target[0] - robot[0]
    dy = target[1] - robot[1]
    yaw = robot[2]
    rot = normalize_angle(yaw)
    c, s = math.cos(rot), math.sin(rot)
    return dx * c + dy * s, -dx * s + dy * c, normalize_angle(math.atan2(dy, dx) - yaw)


def _sign(value: float) -> float:
    return -1.0 if value < 0.0 else 1.0


def _final_turn(band: Sequence[Bubble], p: EBandParams) -> DiffCommand:
    error = _f32(normalize_angle(band[-1][2] - band[0][2]))
    if abs(error) > p.yaw_goal_tolerance:
        sign = _sign(error)
        w = sign * p.min_in_place_vel_th + p.k_prop * error
        if abs(w) > p.max_vel_th:
            w = sign * p.max_vel_th
        return DiffCommand(0.0, w, "final_turn", goal_reached=False, final_turn=True)
    return DiffCommand(0.0, 0.0, "goal_reached", goal_reached=True, final_turn=False)


def differential_command(band: Sequence[Bubble], p: EBandParams, final_turn: bool) -> DiffCommand:
    """Return the command for ``band`` (at least 2 bubbles), given the final-turn flag.

    Final turn when the goal is within 0.6 xy_goal_tolerance on both robot axes (or the flag is
    set and, unless ``disallow_hysteresis``, the goal is still within the tolerance); turn in
    place when the bearing to bubble 1 exceeds ``rotation_threshold_multiplier *
    atan2(0.7 r1, d1)``; else drive at ``bubble_velocity_multiplier 0.7 r0 v_cap cos(a1)``.
    """
    tol = p.xy_goal_tolerance
    gx, gy, _ = relative(band[0], band[-1])
    if not p.disallow_hysteresis and (abs(gx) > tol or abs(gy) > tol):
        final_turn = False
    goal_distance = _f32(math.sqrt(_f32(gx * gx + gy * gy)))
    if (abs(gx) <= 0.6 * tol and abs(gy) <= 0.6 * tol) or final_turn:
        return _final_turn(band, p)

    x1, y1, a1 = relative(band[0], band[1])
    threshold = p.rotation_threshold_multiplier * abs(
        math.atan2(0.7 * band[1][3], math.sqrt(x1 * x1 + y1 * y1))
    )
    if abs(a1) > threshold:
        w = p.k_prop * a1
        sign = _sign(a1)
        if abs(w) < p.min_in_place_vel_th:
            w = sign * p.min_in_place_vel_th
        if abs(w) > p.max_vel_th:
            w = sign * p.max_vel_th
        return DiffCommand(0.0, w, "rotate", goal_reached=False, final_turn=final_turn)

    forward = _sign(x1)
    v_cap = p.max_vel_lin
    if goal_distance < SLOW_DOWN_DISTANCE:
        v_cap = 0.15 if v_cap < 0.3 else v_cap / 2
    v = p.bubble_velocity_multiplier * (0.7 * band[0][3]) * v_cap
    v *= math.cos(a1)
    if abs(v) > p.max_vel_lin:
        v = forward * p.max_vel_lin
    elif abs(v) < p.min_vel_lin:
        v = forward * p.min_vel_lin
    w = p.k_prop * a1
    sign = _sign(a1)
    if abs(w) > p.max_vel_th:
        w = sign * p.max_vel_th
    elif abs(w) < p.min_vel_th:
        w = sign * p.min_vel_th
    return DiffCommand(v, w, "band", goal_reached=False, final_turn=final_turn)
