"""The local costmap's parameters (costmap_2d names and defaults, planners.md section 8)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from dwatune.params import param


@dataclass(frozen=True, slots=True)
class CostmapParams:
    """``local_costmap`` (or the common keys at top level), the obstacle and inflation layers.

    ``footprint`` is a list of ``[x, y]`` or None, in which case ``robot_radius`` is used.
    """

    NAMESPACE: ClassVar[str] = "local_costmap"

    width: float = param(10.0, unit="m")
    height: float = param(10.0, unit="m")
    resolution: float = param(0.05, unit="m")
    footprint: tuple[tuple[float, float], ...] | None = param(None, unit="m")
    robot_radius: float = param(0.46, unit="m")
    footprint_padding: float = param(0.01, unit="m")
    obstacle_range: float = param(2.5, unit="m")
    raytrace_range: float = param(3.0, unit="m")
    marking: bool = param(True)
    clearing: bool = param(False, note="most configurations set it true")
    inf_is_valid: bool = param(False)
    track_unknown_space: bool = param(False)
    min_obstacle_height: float = param(0.0, unit="m", note="scans are planar: informational")
    max_obstacle_height: float = param(2.0, unit="m", note="scans are planar: informational")
    inflation_radius: float = param(0.55, unit="m")
    cost_scaling_factor: float = param(10.0, unit="1/m")
    update_frequency: float = param(5.0, unit="Hz")
