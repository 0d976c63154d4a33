"""``RevisitedDWAPlannerROS``'s parameters: TrajectoryPlannerROS's, declared once, and its own.

Every parameter the two planners share is declared by :class:`~dwatune.planners.trajectory.
params.TrajectoryParams` (default, unit, range, aliases, note) and taken from there with
:func:`~dwatune.planners.trajectory.params.trajectory_param`; only where this planner differs
(a negative ``min_vel_x``, its notes) is the difference written here.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import ClassVar

from dwatune.params import param
from dwatune.planners.trajectory.params import TrajectoryParams, trajectory_param

_R20 = (0.0, 20.0)
_SAMPLES = (1.0, 300.0)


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

    acc_lim_x: float = trajectory_param("acc_lim_x")
    acc_lim_y: float = trajectory_param("acc_lim_y")
    acc_lim_theta: float = trajectory_param("acc_lim_theta")
    max_vel_x: float = trajectory_param("max_vel_x")
    min_vel_x: float = trajectory_param("min_vel_x", range=(-20.0, 20.0), note="")
    max_vel_y: float = param(0.5, unit="m/s", range=_R20)
    min_vel_y: float | None = param(None, unit="m/s", note="default -max_vel_y (symmetric)")
    max_vel_theta: float = trajectory_param("max_vel_theta")
    min_vel_theta: float = trajectory_param("min_vel_theta")
    min_in_place_vel_theta: float = trajectory_param("min_in_place_vel_theta", note="")
    sim_time: float = trajectory_param("sim_time")
    sim_granularity: float = trajectory_param("sim_granularity")
    angular_sim_granularity: float = trajectory_param("angular_sim_granularity")
    path_distance_bias: float = trajectory_param("path_distance_bias")
    goal_distance_bias: float = trajectory_param("goal_distance_bias")
    occdist_scale: float = trajectory_param("occdist_scale")
    oscillation_reset_dist: float = trajectory_param("oscillation_reset_dist")
    escape_reset_dist: float = trajectory_param("escape_reset_dist")
    escape_reset_theta: float = trajectory_param("escape_reset_theta")
    vx_samples: int = trajectory_param("vx_samples")
    vy_samples: int = param(10, range=_SAMPLES)
    vtheta_samples: int = trajectory_param("vtheta_samples")
    heading_lookahead: float = trajectory_param("heading_lookahead")
    heading_scoring: bool = trajectory_param("heading_scoring")
    heading_scoring_timestep: float = trajectory_param("heading_scoring_timestep")
    simple_attractor: bool = trajectory_param("simple_attractor")
    admissible_set: str = param("ellipse", note="ellipse (the chapter) or rectangle")
    goal_distance: str = param(
        "along_plan",
        note="along_plan (the chapter, figure 5.12) or local_goal (TrajectoryPlanner's)",
    )
    prune_plan: bool = trajectory_param("prune_plan")
    xy_goal_tolerance: float = trajectory_param("xy_goal_tolerance")
    yaw_goal_tolerance: float = trajectory_param("yaw_goal_tolerance")
    latch_xy_goal_tolerance: bool = trajectory_param("latch_xy_goal_tolerance")
    meter_scoring: bool = trajectory_param(
        "meter_scoring", note="as TrajectoryPlannerROS: false means distances in cells"
    )
    trans_stopped_velocity: float = trajectory_param(
        "trans_stopped_velocity", note="as TrajectoryPlanner: 0.01"
    )
    rot_stopped_velocity: float = trajectory_param(
        "rot_stopped_velocity", note="as TrajectoryPlanner: 0.01"
    )
