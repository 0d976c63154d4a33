"""``TrajectoryPlannerROS``'s parameters, with the original's names, defaults and ranges.

Defaults are the effective ones: where a parameter has a ``.cfg`` entry, dynamic_reconfigure's
default and range win over the wrapper's C++ default (navigation issue 212). ``range`` is the
``.cfg`` range values are clamped to (None: the ``.cfg`` declares no bound, or there is no
``.cfg`` entry). ``aliases`` are old names the original still loads (the ROS name wins when both
are given). ``IGNORED`` lists keys the original reads under its namespace that do not change a
decision offline (accepted without a warning). ``NO_EFFECT`` maps keys users still write that the
original reads but then overwrites, or only warns about, to the reason: accepted with a warning,
never applied.

Checked against ros-planning/navigation noetic-devel (BaseLocalPlanner.cfg,
trajectory_planner_ros.cpp). :func:`trajectory_param` declares a parameter of another planner
as TrajectoryParams declares it (revisited-dwa shares most of them).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

from dwatune.params import param, param_infos

_R20 = (0.0, 20.0)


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


def trajectory_param(name: str, **changes: Any) -> Any:
    """Return a fresh field declaring ``name`` as :class:`TrajectoryParams` does (default, unit,
    range, aliases, doc and note), with ``changes`` (the same keywords as
    :func:`~dwatune.params.param`) in place of its own."""
    info = param_infos(TrajectoryParams)[name]
    spec: dict[str, Any] = {
        "default": info.default,
        "unit": info.unit,
        "range": info.range,
        "aliases": info.aliases,
        "doc": info.doc,
        "note": info.note,
    }
    return param(**{**spec, **changes})
