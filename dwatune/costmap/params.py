"""The local costmap's parameters (costmap_2d names and defaults, planners.md section 8).

Checked against ros-planning/navigation noetic-devel costmap_2d: Costmap2D.cfg (width and height
are int_t, whole metres), InflationPlugin.cfg, ObstaclePlugin.cfg and the per-source parameters
of ObstacleLayer::onInitialize. ``range`` is the ``.cfg`` range dynamic_reconfigure clamps to.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar

from dwatune.params import param


@dataclass(frozen=True, slots=True)
class CostmapParams:
    """``local_costmap`` (or the common keys at top level), the obstacle and inflation layers.

    ``footprint`` is the unpadded polygon as given (a list of ``[x, y]``), or None, in which case
    ``robot_radius`` is used. The observation-source keys (``obstacle_range`` ... ``inf_is_valid``)
    are those of the obstacle layer's first source. ``IGNORED`` lists costmap_2d keys of the
    costmap, its layers and its sources that do not change the local costmap offline.
    """

    NAMESPACE: ClassVar[str] = "local_costmap"
    IGNORED: ClassVar[frozenset[str]] = frozenset(
        {
            # Costmap2DROS and the layered costmap
            "global_frame",
            "robot_base_frame",
            "transform_tolerance",
            "publish_frequency",
            "static_map",
            "rolling_window",
            "always_send_full_costmap",
            "origin_x",
            "origin_y",
            "map_type",
            "map_topic",
            "unknown_cost_value",
            "lethal_cost_threshold",
            "footprint_topic",
            "plugins",
            "observation_sources",
            # obstacle and voxel layers
            "enabled",
            "combination_method",
            "footprint_clearing_enabled",
            "origin_z",
            "z_resolution",
            "z_voxels",
            "unknown_threshold",
            "mark_threshold",
            "publish_voxel_map",
            # inflation layer
            "inflate_unknown",
            # an observation source
            "topic",
            "sensor_frame",
            "data_type",
            "observation_persistence",
            "expected_update_rate",
        }
    )

    width: int = param(
        10, unit="m", range=(0.0, float(2**31 - 1)), note="int_t in costmap_2d: whole metres"
    )
    height: int = param(
        10, unit="m", range=(0.0, float(2**31 - 1)), note="int_t in costmap_2d: whole metres"
    )
    resolution: float = param(0.05, unit="m", range=(0.0, 50.0))
    footprint: tuple[tuple[float, float], ...] | None = param(
        None, unit="m", note="unpadded; when given, robot_radius is not used"
    )
    robot_radius: float = param(0.46, unit="m", range=(0.0, 10.0))
    footprint_padding: float = param(0.01, unit="m")
    obstacle_range: float = param(
        2.5, unit="m", note="per source, else the layer's, else the costmap's (searchParam)"
    )
    raytrace_range: float = param(
        3.0, unit="m", note="per source, else the layer's, else the costmap's (searchParam)"
    )
    marking: bool = param(True)
    clearing: bool = param(False, note="false by default: most configurations set it true")
    inf_is_valid: bool = param(False)
    track_unknown_space: bool = param(False)
    min_obstacle_height: float = param(0.0, unit="m", note="scans are planar: informational")
    max_obstacle_height: float = param(2.0, unit="m", note="scans are planar: informational")
    inflation_radius: float = param(0.55, unit="m", range=(0.0, 50.0))
    cost_scaling_factor: float = param(10.0, unit="1/m", range=(0.0, 100.0))
    update_frequency: float = param(5.0, unit="Hz", range=(0.0, 100.0))
