"""``EBandPlannerROS``'s parameters, with the original's names, defaults and ranges.

Defaults and ranges are EBandPlanner.cfg's (utexas-bwi/eband_local_planner); ``range`` is the
range values are clamped to. ``IGNORED`` lists keys the original reads under its namespace that
do not change a decision offline (accepted without a warning).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from dwatune.params import param

_POS = (0.0, math.inf)  # a .cfg minimum of 0 and no maximum
_COUNT = (1.0, float(2**31 - 1))  # int_t with a .cfg minimum of 1


@dataclass(frozen=True, slots=True)
class EBandParams:
    """``EBandPlannerROS``: eband_local_planner's elastic band and its controllers."""

    NAMESPACE: ClassVar[str] = "EBandPlannerROS"
    IGNORED: ClassVar[frozenset[str]] = frozenset({"marker_lifetime"})

    xy_goal_tolerance: float = param(0.1, unit="m", range=_POS)
    yaw_goal_tolerance: float = param(0.05, unit="rad", range=_POS)
    rot_stopped_vel: float = param(0.01, unit="rad/s", range=_POS)
    trans_stopped_vel: float = param(0.01, unit="m/s", range=_POS)
    eband_min_relative_overlap: float = param(0.7, range=_POS)
    eband_tiny_bubble_distance: float = param(0.01, unit="m", range=_POS)
    eband_tiny_bubble_expansion: float = param(0.01, unit="m", range=_POS)
    eband_internal_force_gain: float = param(1.0, range=_POS)
    eband_external_force_gain: float = param(2.0, range=_POS)
    num_iterations_eband_optimization: int = param(3, range=_COUNT)
    eband_equilibrium_approx_max_recursion_depth: int = param(4, range=_COUNT)
    eband_equilibrium_relative_overshoot: float = param(0.75, range=_POS)
    eband_significant_force_lower_bound: float = param(0.15, range=_POS)
    costmap_weight: float = param(10.0, range=_POS)
    max_vel_lin: float = param(0.75, unit="m/s", range=_POS)
    max_vel_th: float = param(1.0, unit="rad/s", range=_POS)
    min_vel_lin: float = param(0.1, unit="m/s", range=_POS)
    min_vel_th: float = param(0.0, unit="rad/s", range=_POS)
    min_in_place_vel_th: float = param(0.0, unit="rad/s", range=_POS)
    in_place_trans_vel: float = param(0.0, unit="m/s", range=_POS)
    k_prop: float = param(4.0, range=_POS)
    k_damp: float = param(3.5, range=_POS)
    Ctrl_Rate: float = param(10.0, unit="Hz", range=_POS)
    max_acceleration: float = param(0.5, unit="m/s^2", range=_POS)
    virtual_mass: float = param(0.75, unit="kg", range=_POS)
    max_translational_acceleration: float = param(0.5, unit="m/s^2", range=_POS)
    max_rotational_acceleration: float = param(1.5, unit="rad/s^2", range=_POS)
    rotation_correction_threshold: float = param(0.5, unit="rad", range=_POS)
    differential_drive: bool = param(True)
    bubble_velocity_multiplier: float = param(2.0, range=_POS)
    rotation_threshold_multiplier: float = param(1.0, range=_POS)
    disallow_hysteresis: bool = param(False)
    fix_force_norm: bool = param(
        False,
        note="dwatune option: the original takes |F| before a step as sqrt(Fx^2 + Fx^2 + tau^2)"
        " (reproduced); true uses Fy",
    )
    fix_rot_acc_limit: bool = param(
        False,
        note="dwatune option: the holonomic controller scales by |a_w| / limit, amplifying an"
        " acceleration beyond the limit (reproduced); true scales by limit / |a_w|",
    )
    fix_zero_speed_nan: bool = param(
        True,
        note="dwatune option, true by default: a zero translation stays 0. The original's"
        " holonomic limitTwist scales it by min_vel_lin / 0 and commands NaN vx, vy (NaN from"
        " then on, through the velocity it keeps) unless in_place_trans_vel > 0; false"
        " reproduces that",
    )
