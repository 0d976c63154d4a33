"""The built-in planners' parameter classes, for code written before they moved beside their
planners (``dwatune.planners.<planner>.params``): import them from there."""

from dwatune.planners.dwa.params import DWAParams
from dwatune.planners.eband.params import EBandParams
from dwatune.planners.revisited_dwa.params import RevisitedParams
from dwatune.planners.trajectory.params import TrajectoryParams

__all__ = ["DWAParams", "EBandParams", "RevisitedParams", "TrajectoryParams"]
