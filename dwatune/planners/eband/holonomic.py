"""eband's holonomic controller (``differential_drive: false``), after eband_trajectory_controller.

A damped attractor toward a point 0.7 r0 along the band (Khatib's equilibrium velocity), capped
by what each bubble allows for braking, integrated at ``Ctrl_Rate`` into an internal velocity
that lives in the band (odom) frame and is kept between ticks. Distances in (x, y, th) use
th R_c as the angular length. The rotational acceleration limit divides the wrong way round, so
an |a_w| beyond its limit amplifies the whole acceleration (reproduced; ``fix_rot_acc_limit``).
A zero translation meets the minimum speed as ``min_vel_lin / 0``: the original commands NaN
vx, vy and keeps NaN in its velocity from then on; dwatune keeps 0 unless ``fix_zero_speed_nan``
is false.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

from dwatune.planners.eband.band import Bubble, normalize_angle
from dwatune.planners.eband.params import EBandParams

Twist = tuple[float, float, float]

_PI = 3.14159265
"""The original's literal pi in angularDiff."""


@dataclass(frozen=True, slots=True)
class HoloCommand:
    """A holonomic command ``(vx, vy, w)`` in the robot frame, the new internal velocity (band
    frame) and whether the goal is reached."""

    command: Twist
    velocity: Twist
    goal_reached: bool


def _diff(a: Bubble, b: Bubble) -> Twist:
    """Return ``b - a`` in the band frame: ``(dx, dy, normalize(th_b - th_a))``."""
    return b[0] - a[0], b[1] - a[1], normalize_angle(normalize_angle(b[2]) - normalize_angle(a[2]))


def _norm(t: Twist, rc: float) -> float:
    a = t[2] * rc
    return math.sqrt(t[0] * t[0] + t[1] * t[1] + a * a)


def _scale(t: Twist, k: float) -> Twist:
    return t[0] * k, t[1] * k, t[2] * k


def _sign(value: float) -> float:
    return -1.0 if value < 0.0 else 1.0


def bubble_speed_cap(band: Sequence[Bubble], i: int, acc_max: float, rc: float) -> float:
    """Return the highest speed allowed in bubble ``i``: 0 at the last bubble, else
    sqrt(2 r_i a) unless the next centre lies inside bubble ``i`` and its own cap is lower (then
    that cap plus sqrt(2 d a))."""
    if i >= len(band) - 1:
        return 0.0
    v_cur = math.sqrt(2.0 * band[i][3] * acc_max)
    d = _norm(_diff(band[i], band[i + 1]), rc)
    if d > band[i][3]:
        return v_cur
    v_next = bubble_speed_cap(band, i + 1, acc_max, rc)
    if v_next >= v_cur:
        return v_cur
    return v_next + math.sqrt(2.0 * d * acc_max)


def _control_deviation(band: Sequence[Bubble], rc: float) -> tuple[Twist, Twist]:
    """Return (the target bubble difference as scaled, the control deviation)."""
    scaled_radius = 0.7 * band[0][3]
    diff = _diff(band[0], band[1])
    dist = _norm(diff, rc)
    deviation = diff
    if scaled_radius < dist:
        diff = _scale(diff, scaled_radius / dist)
        deviation = diff
    if scaled_radius > dist and len(band) > 2:
        nxt = _diff(band[1], band[2])
        next_dist = _norm(nxt, rc)
        if scaled_radius > dist + next_dist:
            deviation = (diff[0] + nxt[0], diff[1] + nxt[1], diff[2] + nxt[2])
        else:
            # The point where the circle of scaled_radius leaves the segment 1 -> 2.
            dot = -(diff[0] * nxt[0] + diff[1] * nxt[1] + (diff[2] * rc) * (nxt[2] * rc))
            n1 = _norm(diff, rc)
            # Coinciding bubbles 0 and 1 (0/0 in the original): the circle meets the segment
            # at scaled_radius from bubble 1, the limit of the formula.
            cosine = 0.0 if n1 == 0.0 else dot / n1 / next_dist
            b = dist * cosine + math.sqrt(
                scaled_radius * scaled_radius - dist * dist * (1.0 - cosine * cosine)
            )
            part = _scale(nxt, b / next_dist)
            deviation = (diff[0] + part[0], diff[1] + part[1], diff[2] + part[2])
    return diff, deviation


def _angular_diff(heading: Twist, yaw: float) -> float:
    d = math.atan2(heading[1], heading[0]) - yaw
    if abs(d) < _PI:
        return d
    return d + 2 * _PI if d < 0 else d - 2 * _PI


def _limit(t: Twist, p: EBandParams) -> Twist:
    """limitTwist: speed caps keeping the ratios, minimum speeds that do not."""
    x, y, w = t
    lin = math.sqrt(x * x + y * y)
    over = lin / p.max_vel_lin
    if over > 1.0:
        x, y, w = x / over, y / over, w / over
    if lin > 0.0:
        under = p.min_vel_lin / lin
    elif p.fix_zero_speed_nan:
        under = 0.0  # a zero speed stays zero
    else:
        # The original's min_vel_lin / 0.0: +inf, so 0 * inf = NaN below (0 / 0 is NaN, not > 1).
        under = math.inf if p.min_vel_lin > 0.0 else math.nan
    if under > 1.0:
        x, y = x * under, y * under
    if abs(w) > p.max_vel_th:
        k = p.max_vel_th / abs(w)
        x, y, w = x * k, y * k, w * k
    if abs(w) < p.min_vel_th:
        w = p.min_vel_th * _sign(w)
    if lin < p.in_place_trans_vel:
        if abs(w) < p.min_in_place_vel_th:
            w = p.min_in_place_vel_th * _sign(w)
        x, y = 0.0, 0.0
    return x, y, w


def holonomic_command(
    band: Sequence[Bubble], p: EBandParams, rc: float, velocity: Twist
) -> HoloCommand:
    """Return the command for ``band`` (at least 2 bubbles) from the internal ``velocity``.

    ``rc`` is the circumscribed radius. The goal is reached (zero command, velocity reset) when
    every bubble from 1 on lies within the xy and yaw tolerances of the robot bubble.
    """
    diff, dev = _control_deviation(band, rc)
    robot = band[0]
    gdx = robot[0] - band[-1][0]
    gdy = robot[1] - band[-1][1]
    if math.sqrt(gdx * gdx + gdy * gdy) > p.rotation_correction_threshold:
        # The original's PID has gains (1, 0, 0): its command is the error itself.
        vel = _angular_diff(dev, robot[2])
        mult = p.max_vel_th / abs(vel) if abs(vel) > p.max_vel_th else 1.0
        w = vel * mult
        trans = 1.0 - abs(w) / p.max_vel_th
        trans = trans if trans > 0.01 else 0.01
        dev = (dev[0] * trans, dev[1] * trans, w)

    gain = p.k_prop / p.k_damp
    desired = _scale(dev, gain)
    cap = bubble_speed_cap(band, 0, p.max_acceleration, rc)
    norm = _norm(desired, rc)
    if norm > cap:
        desired = _scale(desired, cap / norm)
    lin = math.sqrt(desired[0] * desired[0] + desired[1] * desired[1])
    if lin > p.max_vel_lin:
        desired = _scale(desired, p.max_vel_lin / lin)
    if abs(desired[2]) > p.max_vel_th:
        desired = _scale(desired, p.max_vel_th / abs(desired[2]))

    k = 1.0 / p.virtual_mass * p.k_damp
    acc = (
        k * (desired[0] - velocity[0]),
        k * (desired[1] - velocity[1]),
        k * (desired[2] - velocity[2]),
    )
    acc_lin = math.sqrt(acc[0] * acc[0] + acc[1] * acc[1])
    if acc_lin > p.max_translational_acceleration:
        acc = _scale(acc, p.max_translational_acceleration / acc_lin)
    if abs(acc[2]) > p.max_rotational_acceleration:
        if p.fix_rot_acc_limit:
            acc = _scale(acc, p.max_rotational_acceleration / abs(acc[2]))
        else:
            acc = _scale(acc, abs(acc[2]) / p.max_rotational_acceleration)
    rate = p.Ctrl_Rate
    new_vel = _limit(
        (velocity[0] + acc[0] / rate, velocity[1] + acc[1] / rate, velocity[2] + acc[2] / rate),
        p,
    )

    yaw = normalize_angle(robot[2])
    c, s = math.cos(yaw), math.sin(yaw)
    cmd = (new_vel[0] * c + new_vel[1] * s, -new_vel[0] * s + new_vel[1] * c, new_vel[2])

    tol, tol_rot = p.xy_goal_tolerance, p.yaw_goal_tolerance
    target = 1
    while abs(diff[0]) <= tol and abs(diff[1]) <= tol and abs(diff[2]) <= tol_rot:
        if target < len(band) - 1:
            target += 1
            diff = _diff(robot, band[target])
        else:
            return HoloCommand((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), goal_reached=True)
    return HoloCommand(cmd, new_vel, goal_reached=False)
