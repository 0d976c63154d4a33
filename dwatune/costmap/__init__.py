"""The local costmap: rolling obstacle layer from scans, costmap_2d inflation, recorded grids."""

from dwatune.costmap.inflation import Inflation, inflate, inflation_cost
from dwatune.costmap.local import LocalCostmap
from dwatune.costmap.obstacle import ObstacleLayer, scan_cloud
from dwatune.costmap.params import CostmapParams
from dwatune.costmap.recorded import (
    RecordedCostmaps,
    cost_to_occupancy,
    grid_to_costmap,
    occupancy_to_cost,
)

__all__ = [
    "CostmapParams",
    "Inflation",
    "LocalCostmap",
    "ObstacleLayer",
    "RecordedCostmaps",
    "cost_to_occupancy",
    "grid_to_costmap",
    "inflate",
    "inflation_cost",
    "occupancy_to_cost",
    "scan_cloud",
]
