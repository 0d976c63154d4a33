"""``DWAPlannerROS``'s parameters, with the original's names, defaults and ranges.

Defaults are the effective ones: where a parameter has a ``.cfg`` entry, dynamic_reconfigure's
default and range win over the wrapper's C++ default (navigation issue 212). ``range`` is the
``.cfg`` range values are clamped to (None: the ``.cfg`` declares no bound, or there is no
``.cfg`` entry). ``aliases`` are old names the original still loads (the ROS name wins when both
are given). ``IGNORED`` lists keys the original reads under its namespace that do not change a
decision offline (accepted without a warning). ``NO_EFFECT`` maps keys users still write that the
original reads but then overwrites, or only warns about, to the reason: accepted with a warning,
never applied.

Checked against ros-planning/navigation noetic-devel (DWAPlanner.cfg, local_planner_limits,
dwa_planner_ros.cpp, nav_core/parameter_magic.h).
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
