"""The critics of DWAPlanner, in the order SimpleScoredSamplingPlanner runs them (planners.md 4).

Each critic scores every sample that is still alive (every earlier critic accepted it): a value
>= 0 is the critic's raw cost, a negative value rejects the sample with that code.
"""

from dwatune.planners.dwa.critics.map_grid import Aggregation, map_grid_costs
from dwatune.planners.dwa.critics.obstacle import obstacle_costs
from dwatune.planners.dwa.critics.oscillation import OscillationCritic
from dwatune.planners.dwa.critics.twirling import twirling_costs

CRITICS = ("oscillation", "obstacle", "goal_front", "alignment", "path", "goal", "twirling")
"""Critic names in scoring order."""

__all__ = [
    "CRITICS",
    "Aggregation",
    "OscillationCritic",
    "map_grid_costs",
    "obstacle_costs",
    "twirling_costs",
]
