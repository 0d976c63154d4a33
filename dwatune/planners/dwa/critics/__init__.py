"""The critics of DWAPlanner, in the order SimpleScoredSamplingPlanner runs them (planners.md 4).

Each critic scores every sample that is still alive (every earlier critic accepted it): a value
>= 0 is the critic's raw cost, a negative value rejects the sample (:mod:`.base` has the
protocol). :data:`DWA_CRITICS` is the planner's list: a new critic is one module and one entry.
The planner runs the list exactly as it is here in one fused kernel (:mod:`..fused`); a changed
list runs critic by critic (:mod:`..scoring`), so a new critic only has to follow the protocol.
"""

from dwatune.planners.dwa.critics.base import Batch, Critic, CriticFactory, CriticLike, Tick
from dwatune.planners.dwa.critics.map_grid import Aggregation, map_grid_costs
from dwatune.planners.dwa.critics.map_grid_critics import (
    AlignmentCritic,
    GoalCritic,
    GoalFrontCritic,
    Grids,
    PathCritic,
)
from dwatune.planners.dwa.critics.obstacle import ObstacleCritic, obstacle_costs
from dwatune.planners.dwa.critics.oscillation import OscillationCritic
from dwatune.planners.dwa.critics.twirling import TwirlingCritic, twirling_costs

DWA_CRITICS: tuple[CriticFactory, ...] = (
    OscillationCritic,
    ObstacleCritic,
    GoalFrontCritic,
    AlignmentCritic,
    PathCritic,
    GoalCritic,
    TwirlingCritic,
)
"""DWAPlanner's critics in scoring order, each built from the profile's DWAParams."""

__all__ = [
    "DWA_CRITICS",
    "Aggregation",
    "AlignmentCritic",
    "Batch",
    "Critic",
    "CriticFactory",
    "CriticLike",
    "GoalCritic",
    "GoalFrontCritic",
    "Grids",
    "ObstacleCritic",
    "OscillationCritic",
    "PathCritic",
    "Tick",
    "TwirlingCritic",
    "map_grid_costs",
    "obstacle_costs",
    "twirling_costs",
]
