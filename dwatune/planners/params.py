"""The parameters of the built-in planners, with the originals' names, defaults and ranges.

Defaults are the effective ones: where a parameter has a ``.cfg`` entry, dynamic_reconfigure's
default and range win over the wrapper's C++ default (navigation issue 212). ``range`` is the
``.cfg`` range values are clamped to. ``IGNORED`` lists keys the original reads under its
namespace that do not change a decision offline (accepted without a warning).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import ClassVar

from dwatune.params import param

_R20 = (0.0, 20.0)


@dataclass(frozen=True, slots=True)
class TrajectoryParams:
    """``TrajectoryPlannerROS``: base_local_planner's TrajectoryPlanner (planners.md section 2)."""

    NAMESPACE: ClassVar[str] = "TrajectoryPlannerROS"
    IGNORED: ClassVar[frozenset[str]] = frozenset(
        {"stop_time_buffer", "publish_cost_grid_pc", "global_frame_id", "controller_frequency"}
    )

    acc_lim_x: float = param(2.5, unit="m/s^2", range=_R20)
    acc_lim_y: float = param(2.5, unit="m/s^2", range=_R20)
    acc_lim_theta: float = param(3.2, unit="rad/s^2", range=_R20, aliases=("acc_lim_th",))
    max_vel_x: float = param(0.55, unit="m/s", range=_R20)
    min_vel_x: float = param(0.0, unit="m/s", range=_R20)
    max_vel_theta: float = param(
        1.0, unit="rad/s", range=(-20.0, 20.0), aliases=("max_rotational_vel",)
    )
    min_vel_theta: float = param(-1.0, unit="rad/s", range=(-20.0, 20.0))
    min_in_place_vel_theta: float = param(
        0.4, unit="rad/s", range=_R20, aliases=("min_in_place_rotational_vel",)
    )
    sim_time: float = param(1.7, unit="s", range=(0.0, 10.0))
    sim_granularity: float = param(0.025, unit="m", range=(0.0, 5.0))
    angular_sim_granularity: float = param(0.025, unit="rad", range=(0.0, 5.0))
    path_distance_bias: float = param(0.6, range=(0.0, 5.0), aliases=("pdist_scale",))
    goal_distance_bias: float = param(0.8, range=(0.0, 5.0), aliases=("gdist_scale",))
    occdist_scale: float = param(0.01, range=(0.0, 5.0))
    oscillation_reset_dist: float = param(0.05, unit="m", range=(0.0, 5.0))
    escape_reset_dist: float = param(0.10, unit="m", range=(0.0, 5.0))
    escape_reset_theta: float = param(math.pi / 2, unit="rad", range=(0.0, 5.0))
    vx_samples: int = param(20, range=(1.0, 300.0))
    vtheta_samples: int = param(20, range=(1.0, 300.0))
    heading_lookahead: float = param(0.325, unit="m", range=(0.0, 5.0))
    holonomic_robot: bool = param(True)
    escape_vel: float = param(-0.1, unit="m/s", range=(-2.0, 2.0), aliases=("backup_vel",))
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
        note="never initialised in the original (undefined); dwatune's default is false (cells)",
    )
    trans_stopped_velocity: float = param(0.01, unit="m/s", aliases=("trans_stopped_vel",))
    rot_stopped_velocity: float = param(0.01, unit="rad/s", aliases=("rot_stopped_vel",))


@dataclass(frozen=True, slots=True)
class DWAParams:
    """``DWAPlannerROS``: dwa_local_planner's DWAPlanner (planners.md sections 3 and 4)."""

    NAMESPACE: ClassVar[str] = "DWAPlannerROS"
    IGNORED: ClassVar[frozenset[str]] = frozenset(
        {"publish_traj_pc", "publish_cost_grid_pc", "global_frame_id", "restore_defaults"}
    )

    max_vel_trans: float = param(0.55, unit="m/s", range=_R20, aliases=("max_trans_vel",))
    min_vel_trans: float = param(0.1, unit="m/s", range=_R20, aliases=("min_trans_vel",))
    max_vel_x: float = param(0.55, unit="m/s", range=_R20)
    min_vel_x: float = param(0.0, unit="m/s", range=(-20.0, 20.0))
    max_vel_y: float = param(0.1, unit="m/s", range=_R20)
    min_vel_y: float = param(-0.1, unit="m/s", range=(-20.0, 20.0))
    max_vel_theta: float = param(1.0, unit="rad/s", range=_R20, aliases=("max_rot_vel",))
    min_vel_theta: float = param(0.4, unit="rad/s", range=_R20, aliases=("min_rot_vel",))
    acc_lim_x: float = param(2.5, unit="m/s^2", range=_R20)
    acc_lim_y: float = param(2.5, unit="m/s^2", range=_R20)
    acc_lim_theta: float = param(3.2, unit="rad/s^2", range=_R20)
    acc_lim_trans: float = param(0.1, unit="m/s^2", range=_R20, note="read but unused")
    prune_plan: bool = param(False)
    xy_goal_tolerance: float = param(0.1, unit="m", range=(0.0, 1e300))
    yaw_goal_tolerance: float = param(0.1, unit="rad", range=(0.0, 1e300))
    trans_stopped_vel: float = param(0.1, unit="m/s", range=(0.0, 1e300))
    theta_stopped_vel: float = param(0.1, unit="rad/s", range=(0.0, 1e300))
    sim_time: float = param(1.7, unit="s", range=(0.0, 1e300))
    sim_granularity: float = param(0.025, unit="m", range=(0.0, 1e300))
    angular_sim_granularity: float = param(0.1, unit="rad", range=(0.0, 1e300))
    path_distance_bias: float = param(0.6, range=(0.0, 1e300))
    goal_distance_bias: float = param(0.8, range=(0.0, 1e300))
    occdist_scale: float = param(
        0.01, range=(0.0, 1e300), note="0 switches the footprint check off entirely (original)"
    )
    twirling_scale: float = param(0.0, range=(0.0, 1e300))
    stop_time_buffer: float = param(0.2, unit="s", range=(0.0, 1e300), note="read but unused")
    oscillation_reset_dist: float = param(0.05, unit="m", range=(0.0, 1e300))
    oscillation_reset_angle: float = param(0.2, unit="rad", range=(0.0, 1e300))
    forward_point_distance: float = param(0.325, unit="m", range=(-1e300, 1e300))
    scaling_speed: float = param(0.25, unit="m/s", range=(0.0, 1e300))
    max_scaling_factor: float = param(0.2, range=(0.0, 1e300))
    vx_samples: int = param(3, range=(1.0, 1e300), note="values <= 0 become 1")
    vy_samples: int = param(10, range=(1.0, 1e300), note="values <= 0 become 1")
    vth_samples: int = param(20, range=(1.0, 1e300), note="values <= 0 become 1")
    use_dwa: bool = param(True)
    sum_scores: bool = param(False, note="not reconfigurable in the original")
    cheat_factor: float = param(1.0, note="not reconfigurable in the original")


@dataclass(frozen=True, slots=True)
class EBandParams:
    """``EBandPlannerROS``: eband_local_planner (planners.md section 5)."""

    NAMESPACE: ClassVar[str] = "EBandPlannerROS"
    IGNORED: ClassVar[frozenset[str]] = frozenset({"marker_lifetime"})

    xy_goal_tolerance: float = param(0.1, unit="m")
    yaw_goal_tolerance: float = param(0.05, unit="rad")
    rot_stopped_vel: float = param(0.01, unit="rad/s")
    trans_stopped_vel: float = param(0.01, unit="m/s")
    eband_min_relative_overlap: float = param(0.7)
    eband_tiny_bubble_distance: float = param(0.01, unit="m")
    eband_tiny_bubble_expansion: float = param(0.01, unit="m")
    eband_internal_force_gain: float = param(1.0)
    eband_external_force_gain: float = param(2.0)
    num_iterations_eband_optimization: int = param(3)
    eband_equilibrium_approx_max_recursion_depth: int = param(4)
    eband_equilibrium_relative_overshoot: float = param(0.75)
    eband_significant_force_lower_bound: float = param(0.15)
    costmap_weight: float = param(10.0)
    max_vel_lin: float = param(0.75, unit="m/s")
    max_vel_th: float = param(1.0, unit="rad/s")
    min_vel_lin: float = param(0.1, unit="m/s")
    min_vel_th: float = param(0.0, unit="rad/s")
    min_in_place_vel_th: float = param(0.0, unit="rad/s")
    in_place_trans_vel: float = param(0.0, unit="m/s")
    k_prop: float = param(4.0)
    k_damp: float = param(3.5)
    Ctrl_Rate: float = param(10.0, unit="Hz")
    max_acceleration: float = param(0.5, unit="m/s^2")
    virtual_mass: float = param(0.75, unit="kg")
    max_translational_acceleration: float = param(0.5, unit="m/s^2")
    max_rotational_acceleration: float = param(1.5, unit="rad/s^2")
    rotation_correction_threshold: float = param(0.5, unit="rad")
    differential_drive: bool = param(True)
    bubble_velocity_multiplier: float = param(2.0)
    rotation_threshold_multiplier: float = param(1.0)
    disallow_hysteresis: bool = param(False)


@dataclass(frozen=True, slots=True)
class RevisitedParams:
    """``RevisitedDWAPlannerROS``: the design chapter's Revisited DWA (planners.md section 6).

    Every TrajectoryPlanner parameter, plus the lateral axis and the admissible-set shape;
    ``min_vel_x`` may be negative (the backward limit MIN_Vx).
    """

    NAMESPACE: ClassVar[str] = "RevisitedDWAPlannerROS"
    IGNORED: ClassVar[frozenset[str]] = TrajectoryParams.IGNORED

    acc_lim_x: float = param(2.5, unit="m/s^2", range=_R20)
    acc_lim_y: float = param(2.5, unit="m/s^2", range=_R20)
    acc_lim_theta: float = param(3.2, unit="rad/s^2", range=_R20, aliases=("acc_lim_th",))
    max_vel_x: float = param(0.55, unit="m/s", range=_R20)
    min_vel_x: float = param(0.0, unit="m/s", range=(-20.0, 20.0))
    max_vel_y: float = param(0.5, unit="m/s", range=_R20)
    min_vel_y: float | None = param(None, unit="m/s", note="default -max_vel_y (symmetric)")
    max_vel_theta: float = param(1.0, unit="rad/s", range=(-20.0, 20.0))
    min_vel_theta: float = param(-1.0, unit="rad/s", range=(-20.0, 20.0))
    min_in_place_vel_theta: float = param(0.4, unit="rad/s", range=_R20)
    sim_time: float = param(1.7, unit="s", range=(0.0, 10.0))
    sim_granularity: float = param(0.025, unit="m", range=(0.0, 5.0))
    angular_sim_granularity: float = param(0.025, unit="rad", range=(0.0, 5.0))
    path_distance_bias: float = param(0.6, range=(0.0, 5.0), aliases=("pdist_scale",))
    goal_distance_bias: float = param(0.8, range=(0.0, 5.0), aliases=("gdist_scale",))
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
    prune_plan: bool = param(True)
    xy_goal_tolerance: float = param(0.10, unit="m")
    yaw_goal_tolerance: float = param(0.05, unit="rad")
    latch_xy_goal_tolerance: bool = param(False)
    meter_scoring: bool = param(False)
    trans_stopped_velocity: float = param(0.01, unit="m/s", aliases=("trans_stopped_vel",))
    rot_stopped_velocity: float = param(0.01, unit="rad/s", aliases=("rot_stopped_vel",))
