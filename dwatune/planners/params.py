"""The parameters of the built-in planners, with the originals' names, defaults and ranges.

Defaults are the effective ones: where a parameter has a ``.cfg`` entry, dynamic_reconfigure's
default and range win over the wrapper's C++ default (navigation issue 212). ``range`` is the
``.cfg`` range values are clamped to (None: the ``.cfg`` declares no bound, or there is no
``.cfg`` entry). ``aliases`` are old names the original still loads (the ROS name wins when both
are given). ``IGNORED`` lists keys the original reads under its namespace that do not change a
decision offline (accepted without a warning). ``NO_EFFECT`` maps keys users still write that the
original reads but then overwrites, or only warns about, to the reason: accepted with a warning,
never applied.

Checked against ros-planning/navigation noetic-devel (BaseLocalPlanner.cfg,
trajectory_planner_ros.cpp, DWAPlanner.cfg, local_planner_limits, dwa_planner_ros.cpp,
nav_core/parameter_magic.h) and utexas-bwi/eband_local_planner (EBandPlanner.cfg).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

from dwatune.params import param

_R20 = (0.0, 20.0)
_POS = (0.0, math.inf)  # a .cfg minimum of 0 and no maximum
_COUNT = (1.0, float(2**31 - 1))  # int_t with a .cfg minimum of 1
_RENAMED = "deprecated in the original, which only warns that it will not load: use "


@dataclass(frozen=True, slots=True)
class TrajectoryParams:
    """``TrajectoryPlannerROS``: base_local_planner's TrajectoryPlanner (Trajectory Rollout/DWA)."""

    NAMESPACE: ClassVar[str] = "TrajectoryPlannerROS"
    IGNORED: ClassVar[frozenset[str]] = frozenset(
        {
            "stop_time_buffer",
            "publish_cost_grid_pc",
            "global_frame_id",
            "restore_defaults",
            "world_model",
            "point_grid",
        }
    )
    NO_EFFECT: ClassVar[Mapping[str, str]] = {
        "backup_vel": "the wrapper reads it, then the .cfg's escape_vel overwrites it at start-up;"
        " use escape_vel",
        "acc_lim_th": "the sampling reads acc_lim_theta only (the wrapper's stop and"
        " rotate-to-goal use acc_lim_th when acc_lim_theta is unset); use acc_lim_theta",
        "acc_limit_x": "the original only logs an error: use acc_lim_x",
        "acc_limit_y": "the original only logs an error: use acc_lim_y",
        "acc_limit_th": "the original only logs an error: use acc_lim_theta",
    }

    acc_lim_x: float = param(2.5, unit="m/s^2", range=_R20)
    acc_lim_y: float = param(2.5, unit="m/s^2", range=_R20)
    acc_lim_theta: float = param(3.2, unit="rad/s^2", range=_R20)
    max_vel_x: float = param(0.55, unit="m/s", range=_R20)
    min_vel_x: float = param(0.0, unit="m/s", range=_R20, note="the .cfg range forbids < 0")
    max_vel_theta: float = param(1.0, unit="rad/s", range=(0.0, 20.0))
    min_vel_theta: float = param(-1.0, unit="rad/s", range=(-20.0, 0.0))
    min_in_place_vel_theta: float = param(
        0.4,
        unit="rad/s",
        range=_R20,
        aliases=("min_in_place_rotational_vel",),
        note="the original applies the old name min_in_place_rotational_vel to rotate-to-goal"
        " only; dwatune applies it to both",
    )
    sim_time: float = param(1.7, unit="s", range=(0.0, 10.0))
    sim_granularity: float = param(0.025, unit="m", range=(0.0, 5.0))
    angular_sim_granularity: float = param(0.025, unit="rad", range=(0.0, math.pi / 2))
    path_distance_bias: float = param(
        0.6,
        range=(0.0, 5.0),
        aliases=("pdist_scale",),
        note="times the costmap resolution when meter_scoring is true",
    )
    goal_distance_bias: float = param(
        0.8,
        range=(0.0, 5.0),
        aliases=("gdist_scale",),
        note="times the costmap resolution when meter_scoring is true",
    )
    occdist_scale: float = param(0.01, range=(0.0, 5.0))
    oscillation_reset_dist: float = param(0.05, unit="m", range=(0.0, 5.0))
    escape_reset_dist: float = param(0.10, unit="m", range=(0.0, 5.0))
    escape_reset_theta: float = param(math.pi / 2, unit="rad", range=(0.0, 5.0))
    vx_samples: int = param(20, range=(1.0, 300.0))
    vtheta_samples: int = param(20, range=(1.0, 300.0))
    heading_lookahead: float = param(0.325, unit="m", range=(0.0, 5.0))
    holonomic_robot: bool = param(
        True, note="true by default: a differential robot must set it false"
    )
    escape_vel: float = param(-0.1, unit="m/s", range=(-2.0, 2.0))
    dwa: bool = param(False)
    heading_scoring: bool = param(False)
    heading_scoring_timestep: float = param(0.1, unit="s", range=(0.0, 1.0))
    simple_attractor: bool = param(False)
    y_vels: str = param(
        "-0.3,-0.1,0.1,-0.3",
        unit="m/s",
        note="the original .cfg default lists -0.3 twice and lacks +0.3; reproduced",
    )
    prune_plan: bool = param(True)
    xy_goal_tolerance: float = param(0.10, unit="m")
    yaw_goal_tolerance: float = param(0.05, unit="rad")
    latch_xy_goal_tolerance: bool = param(False)
    meter_scoring: bool = param(
        False,
        note="the original leaves it undefined when not set; dwatune's default is false (cells)",
    )
    trans_stopped_velocity: float = param(
        0.01, unit="m/s", note="not a ROS parameter: the original hard-codes 0.01"
    )
    rot_stopped_velocity: float = param(
        0.01, unit="rad/s", note="not a ROS parameter: the original hard-codes 0.01"
    )
    max_rotational_vel: float = param(
        1.0,
        unit="rad/s",
        note="the wrapper's rotate-to-goal bound; the sampling uses max_vel_theta",
    )


@dataclass(frozen=True, slots=True)
class DWAParams:
    """``DWAPlannerROS``: dwa_local_planner's DWAPlanner with base_local_planner's critics."""

    NAMESPACE: ClassVar[str] = "DWAPlannerROS"
    IGNORED: ClassVar[frozenset[str]] = frozenset(
        {
            "publish_traj_pc",
            "publish_cost_grid_pc",
            "global_frame_id",
            "restore_defaults",
            "odom_topic",
        }
    )
    NO_EFFECT: ClassVar[Mapping[str, str]] = {
        "max_trans_vel": _RENAMED + "max_vel_trans",
        "min_trans_vel": _RENAMED + "min_vel_trans",
        "max_rot_vel": _RENAMED + "max_vel_theta",
        "min_rot_vel": _RENAMED + "min_vel_theta",
        "acc_limit_trans": _RENAMED + "acc_lim_trans",
        "rot_stopped_vel": _RENAMED + "theta_stopped_vel",
        "latch_xy_goal_tolerance": "dwa_local_planner reads latch_xy_goal_tolerance at"
        " move_base's root, not under DWAPlannerROS: set it at the top level",
    }
    # read at move_base's root (LatchedStopRotateController's NodeHandle "~/")
    ROOT_KEYS: ClassVar[frozenset[str]] = frozenset({"latch_xy_goal_tolerance"})

    max_vel_trans: float = param(0.55, unit="m/s", range=_POS)
    min_vel_trans: float = param(0.1, unit="m/s", range=_POS)
    max_vel_x: float = param(0.55, unit="m/s")
    min_vel_x: float = param(0.0, unit="m/s")
    max_vel_y: float = param(0.1, unit="m/s", note="a differential robot sets both to 0")
    min_vel_y: float = param(-0.1, unit="m/s", note="a differential robot sets both to 0")
    max_vel_theta: float = param(1.0, unit="rad/s", range=_POS)
    min_vel_theta: float = param(0.4, unit="rad/s", range=_POS, note="a minimum |w|")
    acc_lim_x: float = param(2.5, unit="m/s^2", range=_R20)
    acc_lim_y: float = param(2.5, unit="m/s^2", range=_R20)
    acc_lim_theta: float = param(3.2, unit="rad/s^2", range=_R20)
    acc_lim_trans: float = param(0.1, unit="m/s^2", range=_POS, note="read but unused")
    prune_plan: bool = param(False)
    xy_goal_tolerance: float = param(0.1, unit="m")
    yaw_goal_tolerance: float = param(0.1, unit="rad")
    trans_stopped_vel: float = param(0.1, unit="m/s")
    theta_stopped_vel: float = param(0.1, unit="rad/s")
    sim_time: float = param(1.7, unit="s", range=_POS)
    sim_granularity: float = param(0.025, unit="m", range=_POS)
    angular_sim_granularity: float = param(0.1, unit="rad", range=_POS)
    path_distance_bias: float = param(
        0.6, range=_POS, note="the critics use it times the costmap resolution (original)"
    )
    goal_distance_bias: float = param(
        0.8, range=_POS, note="the critics use it times the costmap resolution (original)"
    )
    occdist_scale: float = param(
        0.01, range=_POS, note="0 switches the footprint check off entirely (original)"
    )
    twirling_scale: float = param(0.0, range=_POS)
    stop_time_buffer: float = param(0.2, unit="s", range=_POS, note="read but unused")
    oscillation_reset_dist: float = param(0.05, unit="m", range=_POS)
    oscillation_reset_angle: float = param(0.2, unit="rad", range=_POS)
    forward_point_distance: float = param(0.325, unit="m")
    scaling_speed: float = param(0.25, unit="m/s", range=_POS)
    max_scaling_factor: float = param(0.2, range=_POS)
    vx_samples: int = param(3, range=_COUNT, note="the .cfg clamps values <= 0 to 1")
    vy_samples: int = param(10, range=_COUNT, note="the .cfg clamps values <= 0 to 1")
    vth_samples: int = param(20, range=_COUNT, note="the .cfg clamps values <= 0 to 1")
    use_dwa: bool = param(True)
    sum_scores: bool = param(False, note="not reconfigurable in the original")
    cheat_factor: float = param(1.0, note="not reconfigurable in the original")
    latch_xy_goal_tolerance: bool = param(
        False,
        note="the original reads it at the node's root namespace, not under DWAPlannerROS",
    )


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


@dataclass(frozen=True, slots=True)
class RevisitedParams:
    """``RevisitedDWAPlannerROS``: the design chapter's holonomic Revisited DWA (Algorithm 5.4).

    Every TrajectoryPlanner parameter, plus the lateral axis and the admissible-set shape;
    ``min_vel_x`` may be negative (the backward limit MIN_Vx). It has no ``.cfg``: ranges and
    aliases follow TrajectoryPlannerROS so that its block can be copied over; the
    TrajectoryPlanner keys the 3-D search replaces (holonomic extras, lateral moves, the blind
    escape sample, its window mode) are accepted and ignored.
    """

    NAMESPACE: ClassVar[str] = "RevisitedDWAPlannerROS"
    IGNORED: ClassVar[frozenset[str]] = TrajectoryParams.IGNORED | {
        "holonomic_robot",
        "dwa",
        "y_vels",
        "escape_vel",
        "max_rotational_vel",
    }
    NO_EFFECT: ClassVar[Mapping[str, str]] = TrajectoryParams.NO_EFFECT

    acc_lim_x: float = param(2.5, unit="m/s^2", range=_R20)
    acc_lim_y: float = param(2.5, unit="m/s^2", range=_R20)
    acc_lim_theta: float = param(3.2, unit="rad/s^2", range=_R20)
    max_vel_x: float = param(0.55, unit="m/s", range=_R20)
    min_vel_x: float = param(0.0, unit="m/s", range=(-20.0, 20.0))
    max_vel_y: float = param(0.5, unit="m/s", range=_R20)
    min_vel_y: float | None = param(None, unit="m/s", note="default -max_vel_y (symmetric)")
    max_vel_theta: float = param(1.0, unit="rad/s", range=(0.0, 20.0))
    min_vel_theta: float = param(-1.0, unit="rad/s", range=(-20.0, 0.0))
    min_in_place_vel_theta: float = param(
        0.4, unit="rad/s", range=_R20, aliases=("min_in_place_rotational_vel",)
    )
    sim_time: float = param(1.7, unit="s", range=(0.0, 10.0))
    sim_granularity: float = param(0.025, unit="m", range=(0.0, 5.0))
    angular_sim_granularity: float = param(0.025, unit="rad", range=(0.0, math.pi / 2))
    path_distance_bias: float = param(
        0.6,
        range=(0.0, 5.0),
        aliases=("pdist_scale",),
        note="times the costmap resolution when meter_scoring is true",
    )
    goal_distance_bias: float = param(
        0.8,
        range=(0.0, 5.0),
        aliases=("gdist_scale",),
        note="times the costmap resolution when meter_scoring is true",
    )
    occdist_scale: float = param(0.01, range=(0.0, 5.0))
    oscillation_reset_dist: float = param(0.05, unit="m", range=(0.0, 5.0))
    escape_reset_dist: float = param(0.10, unit="m", range=(0.0, 5.0))
    escape_reset_theta: float = param(math.pi / 2, unit="rad", range=(0.0, 5.0))
    vx_samples: int = param(20, range=(1.0, 300.0))
    vy_samples: int = param(10, range=(1.0, 300.0))
    vtheta_samples: int = param(20, range=(1.0, 300.0))
    heading_lookahead: float = param(0.325, unit="m", range=(0.0, 5.0))
    heading_scoring: bool = param(False)
    heading_scoring_timestep: float = param(0.1, unit="s", range=(0.0, 1.0))
    simple_attractor: bool = param(False)
    admissible_set: str = param("ellipse", note="ellipse (the chapter) or rectangle")
    goal_distance: str = param(
        "along_plan",
        note="along_plan (the chapter, figure 5.12) or local_goal (TrajectoryPlanner's)",
    )
    prune_plan: bool = param(True)
    xy_goal_tolerance: float = param(0.10, unit="m")
    yaw_goal_tolerance: float = param(0.05, unit="rad")
    latch_xy_goal_tolerance: bool = param(False)
    meter_scoring: bool = param(
        False, note="as TrajectoryPlannerROS: false means distances in cells"
    )
    trans_stopped_velocity: float = param(0.01, unit="m/s", note="as TrajectoryPlanner: 0.01")
    rot_stopped_velocity: float = param(0.01, unit="rad/s", note="as TrajectoryPlanner: 0.01")
