"""Loading the C++ oracle files of tests/data (see cpp-decisions.README.md) for the library.

Each tick or chain carries its parameter set under the ROS names; it goes through
``resolve_profile`` under the wrapper's namespace exactly as written (deprecated names
included), with the Ridgeback footprint padded by 0.01 m and a 20 Hz controller.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np

from dwatune.footprint import Footprint
from dwatune.planners.base import PlannerConfig
from dwatune.planners.dwa import DWAPlanner
from dwatune.planners.dwa.params import DWAParams
from dwatune.planners.trajectory import TrajectoryPlanner
from dwatune.planners.trajectory.params import TrajectoryParams
from dwatune.profiles import resolve_profile
from dwatune.types import Costmap

DATA = Path(__file__).parent / "data"
RIDGEBACK = [[-0.48, -0.3965], [-0.48, 0.3965], [0.48, 0.3965], [0.48, -0.3965]]
_PLANNERS: dict[str, tuple[type[Any], type[Any], str]] = {
    "tp": (TrajectoryParams, TrajectoryPlanner, "TrajectoryPlannerROS"),
    "dwa": (DWAParams, DWAPlanner, "DWAPlannerROS"),
}


def load(name: str) -> tuple[np.ndarray, list[dict[str, Any]]]:
    """The ``grids`` and the decoded ``meta`` list of ``tests/data/<name>``."""
    archive = np.load(DATA / name)
    return archive["grids"], json.loads(str(archive["meta"]))


def planner(meta: dict[str, Any]) -> Any:
    """A fresh planner of the tick's kind with its whole parameter set resolved as ROS does."""
    params_cls, planner_cls, namespace = _PLANNERS[meta["planner"]]
    profile = resolve_profile(params_cls, inline={namespace: meta["params"]})
    # Every value lies inside the .cfg ranges, so nothing is clamped. Some dwa chains set
    # latch_xy_goal_tolerance under DWAPlannerROS, where dwa_local_planner never reads it (its
    # LatchedStopRotateController reads move_base's root); the chains agree with it unread.
    for warning in profile.warnings:
        assert "DWAPlannerROS.latch_xy_goal_tolerance has no effect" in warning, warning
    footprint = Footprint.build(RIDGEBACK, padding=0.01)
    return planner_cls(PlannerConfig(profile.params, footprint, controller_frequency=20.0))


def costmap(grid: np.ndarray, meta: dict[str, Any]) -> Costmap:
    """The tick's 120 x 120 costmap, origin (-3, -3)."""
    return Costmap(np.ascontiguousarray(grid), meta["res"], -3.0, -3.0)


def plan(points: list[list[float]]) -> np.ndarray:
    """The oracle's ``[x, y]`` plan as ``[x, y, yaw]`` with yaw 0.

    The oracle's plan poses carry the identity orientation: the goal-approach chains (rotate to
    goal, goal reached) agree only with a goal yaw of 0.
    """
    xy = np.array(points, dtype=np.float64)
    return np.column_stack([xy, np.zeros(len(xy))])
