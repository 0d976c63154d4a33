"""What a simulation needs that move_base files do not say: the profile's ``dwatune:`` block,
and the move_base keys the supervisor reads.

```yaml
dwatune:
  kinematics: differential         # or holonomic
  acceleration: [20.0, 0.0, 25.0]  # the base's limits (x, y, yaw); default the planner's acc_lim_*
  integration_step: 0.005          # s
  laser:
    pose: [0.0, 0.0, 0.0]          # on base_link
    range_min: 0.1
    range_max: 30.0
    fov_deg: 270.0
    beams: 720
    rate: 10.0                     # Hz
    frame_id: laser
  realism:                         # all off by default
    command_delay: 0.0             # s
    time_constant: 0.0             # s, first-order velocity response
    odometry_noise: 0.0            # relative standard deviation of the measured velocity
    scan_noise: 0.0                # m, standard deviation of each range
    seed: 0
```

Files are merged in order, a later file's key winning. Without ``kinematics`` the planner's
parameters decide: ``holonomic_robot`` where the planner has it (TrajectoryPlannerROS),
else ``differential_drive`` (EBandPlannerROS), else holonomic when ``max_vel_y`` is positive.
move_base's root keys (``oscillation_timeout``, ``oscillation_distance``,
``planner_frequency``, ``controller_patience``, ``recovery_behavior_enabled``,
``clearing_rotation_allowed``, ``conservative_reset_dist``) take move_base's defaults when absent.

The global costmap (:class:`GlobalCostmapSpec`) is the map's own (static) unless its layers have
no static layer: a ``plugins`` list (``global_costmap``'s, else the root's, which move_base
launch files load into both costmaps) without a ``costmap_2d::StaticLayer``, or no list and
``global_costmap/static_map: false``. Then it is marked from the laser alone, as BARN's is
(costmap_2d ignores ``static_map`` once ``plugins`` is set). The recoveries' costmap resets
clear a costmap's obstacle layer only when its name is among clear_costmap_recovery's
``layer_names`` (default ``[obstacles]``; ``conservative_reset:``/``aggressive_reset:`` blocks
may set them); without a ``plugins`` list the layer is costmap_2d's ``obstacle_layer``. The
clearing rotation reads ``acc_lim_theta``, ``max_vel_theta``, ``min_in_place_vel_theta`` and
``yaw_goal_tolerance`` from ``TrajectoryPlannerROS`` whatever the local planner, as
rotate_recovery does (defaults 3.2, 1.0, 0.4, 0.1).
"""

from __future__ import annotations

import difflib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import yaml

from dwatune.errors import ProfileError
from dwatune.simulate.robot import BaseSpec, Kinematics


@dataclass(frozen=True, slots=True)
class LaserSpec:
    """The simulated laser: its pose on base_link and its geometry."""

    pose: tuple[float, float, float] = (0.0, 0.0, 0.0)
    range_min: float = 0.1
    range_max: float = 30.0
    fov_deg: float = 270.0
    beams: int = 720
    rate: float = 10.0
    frame_id: str = "laser"
    scan_noise: float = 0.0

    @property
    def angle_min(self) -> float:
        """The first beam's angle (rad), the scan centred on the laser's x axis."""
        return -math.radians(self.fov_deg) / 2.0

    @property
    def angle_increment(self) -> float:
        """The angle between beams (rad): ``fov / (beams - 1)``, both ends included."""
        return math.radians(self.fov_deg) / max(1, self.beams - 1)


@dataclass(frozen=True, slots=True)
class Supervisor:
    """move_base's parameters the supervisor uses (move_base's defaults)."""

    oscillation_timeout: float = 0.0
    oscillation_distance: float = 0.5
    planner_frequency: float = 0.0
    controller_patience: float = 15.0
    recovery_behavior_enabled: bool = True
    clearing_rotation_allowed: bool = True
    conservative_reset_dist: float = 3.0


@dataclass(frozen=True, slots=True)
class Rotation:
    """rotate_recovery's parameters (its defaults; the rates from ``TrajectoryPlannerROS``)."""

    acc_lim_theta: float = 3.2
    max_vel_theta: float = 1.0
    min_in_place_vel_theta: float = 0.4
    yaw_goal_tolerance: float = 0.1
    sim_granularity: float = 0.017


@dataclass(frozen=True, slots=True)
class GlobalCostmapSpec:
    """move_base's global costmap as the simulation builds it (module docstring): ``sensed``
    when it has no static layer, with its window in odom (costmap_2d's defaults) and rate;
    ``clearable_local`` and ``clearable_global`` say whether the recoveries' resets clear the
    local or the global costmap's obstacle layer (``reset_layers``, rotate_recovery's
    ``layer_names`` for the conservative and the aggressive reset)."""

    sensed: bool = False
    width: float = 10.0
    height: float = 10.0
    resolution: float = 0.05
    origin_x: float = 0.0
    origin_y: float = 0.0
    update_frequency: float = 5.0
    clearable_local: tuple[bool, bool] = (False, False)
    clearable_global: tuple[bool, bool] = (False, False)


@dataclass(frozen=True, slots=True)
class SimConfig:
    """A run's robot, laser, supervisor and random seed; ``laser_set`` says whether a profile's
    ``dwatune:`` block described the laser (else it is the default one)."""

    base: BaseSpec
    laser: LaserSpec
    supervisor: Supervisor = field(default_factory=Supervisor)
    seed: int = 0
    laser_set: bool = False
    global_costmap: GlobalCostmapSpec = field(default_factory=GlobalCostmapSpec)
    rotation: Rotation = field(default_factory=Rotation)


_TOP = ("kinematics", "acceleration", "integration_step", "laser", "realism")
_LASER = ("pose", "range_min", "range_max", "fov_deg", "beams", "rate", "frame_id")
_REALISM = ("command_delay", "time_constant", "odometry_noise", "scan_noise", "seed")


def _kw(key: str, value: Any) -> dict[str, Any]:
    """A keyword argument for :func:`dataclasses.replace` (the key is checked beforehand)."""
    return {key: value}


def _check_keys(block: Mapping[str, Any], known: Sequence[str], where: str) -> None:
    for key in block:
        if key not in known:
            near = difflib.get_close_matches(str(key), list(known), n=1)
            hint = f" (did you mean {near[0]!r}?)" if near else f" (known: {', '.join(known)})"
            msg = f"{where}.{key}: not a dwatune simulation key{hint}"
            raise ProfileError(msg)


def _number(value: Any, where: str, minimum: float = 0.0) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        msg = f"{where}: expected a number, found {value!r}"
        raise ProfileError(msg)
    if value < minimum:
        msg = f"{where}: expected a number >= {minimum:g}, found {value!r}"
        raise ProfileError(msg)
    return float(value)


def _triple(value: Any, where: str) -> tuple[float, float, float]:
    if not (isinstance(value, list) and len(value) == 3):
        msg = f"{where}: expected [x, y, yaw], found {value!r}"
        raise ProfileError(msg)
    a, b, c = (_number(v, where, -math.inf) for v in value)
    return a, b, c


def _mapping(value: Any, where: str) -> Mapping[str, Any]:
    if not isinstance(value, Mapping):
        msg = f"{where}: expected a mapping, found {value!r}"
        raise ProfileError(msg)
    return value


def _documents(files: Sequence[Path | str]) -> list[tuple[str, Mapping[str, Any]]]:
    docs = []
    for f in files:
        try:
            doc = yaml.safe_load(Path(f).read_text(encoding="utf-8"))
        except (OSError, yaml.YAMLError) as err:
            msg = f"{f}: cannot read the profile ({str(err).splitlines()[0]})"
            raise ProfileError(msg) from err
        if isinstance(doc, Mapping):
            docs.append((str(f), doc))
    return docs


def _inferred_kinematics(params: Any) -> Kinematics:
    if hasattr(params, "holonomic_robot"):
        holonomic = bool(params.holonomic_robot)
    elif hasattr(params, "differential_drive"):
        holonomic = not params.differential_drive
    else:
        holonomic = float(getattr(params, "max_vel_y", 0.0)) > 0.0
    return "holonomic" if holonomic else "differential"


def _acceleration(params: Any) -> tuple[float, float, float]:
    ax = float(getattr(params, "acc_lim_x", 2.5))
    ay = float(getattr(params, "acc_lim_y", ax))
    aw = float(getattr(params, "acc_lim_theta", getattr(params, "acc_lim_th", 3.2)))
    return ax, ay, aw


def _merged(docs: Sequence[tuple[str, Mapping[str, Any]]], key: str) -> dict[str, Any]:
    """The ``key`` blocks of the files merged in order (a later file's key winning)."""
    out: dict[str, Any] = {}
    for name, doc in docs:
        if key in doc:
            out.update(_mapping(doc[key], f"{name}: {key}"))
    return out


def _plugins(value: Any, where: str) -> list[tuple[str, str]]:
    """A costmap's ``plugins`` list as ``(name, type)`` pairs."""
    if not isinstance(value, list) or not all(
        isinstance(p, Mapping) and isinstance(p.get("name"), str) and isinstance(p.get("type"), str)
        for p in value
    ):
        msg = f"{where}: expected a list of {{name, type}} entries, found {value!r}"
        raise ProfileError(msg)
    return [(str(p["name"]), str(p["type"])) for p in value]


def _obstacle_layers(plugins: list[tuple[str, str]] | None) -> set[str]:
    """The names of a costmap's obstacle layers (costmap_2d's own without a ``plugins`` list)."""
    if plugins is None:
        return {"obstacle_layer"}
    return {n for n, t in plugins if t.endswith(("::ObstacleLayer", "::VoxelLayer"))}


def _reset_layers(docs: Sequence[tuple[str, Mapping[str, Any]]], reset: str) -> set[str]:
    names = _merged(docs, reset).get("layer_names", ["obstacles"])
    if not isinstance(names, list) or not all(isinstance(n, str) for n in names):
        msg = f"{reset}/layer_names: expected a list of layer names, found {names!r}"
        raise ProfileError(msg)
    return set(names)


def global_costmap_spec(docs: Sequence[tuple[str, Mapping[str, Any]]]) -> GlobalCostmapSpec:
    """The global costmap of profile documents ``docs`` (module docstring)."""
    g = _merged(docs, "global_costmap")
    root: list[tuple[str, str]] | None = None
    for name, doc in docs:
        if "plugins" in doc:
            root = _plugins(doc["plugins"], f"{name}: plugins")
    gp = _plugins(g["plugins"], "global_costmap/plugins") if "plugins" in g else root
    if gp is not None:
        sensed = not any(t.endswith("::StaticLayer") for _, t in gp)
    else:
        static = g.get("static_map", True)
        if not isinstance(static, bool):
            msg = f"global_costmap/static_map: expected true or false, found {static!r}"
            raise ProfileError(msg)
        sensed = not static
    lb = _merged(docs, "local_costmap")
    lp = _plugins(lb["plugins"], "local_costmap/plugins") if "plugins" in lb else root
    resets = (_reset_layers(docs, "conservative_reset"), _reset_layers(docs, "aggressive_reset"))
    local, glob = _obstacle_layers(lp), _obstacle_layers(gp)
    spec = GlobalCostmapSpec(
        sensed=sensed,
        clearable_local=(bool(local & resets[0]), bool(local & resets[1])),
        clearable_global=(bool(glob & resets[0]), bool(glob & resets[1])),
    )
    for key in ("width", "height", "resolution", "origin_x", "origin_y", "update_frequency"):
        if key in g:
            low = -math.inf if key.startswith("origin") else 1e-9
            spec = replace(spec, **_kw(key, _number(g[key], f"global_costmap/{key}", low)))
    return spec


_ROTATION_KEYS = {
    "acc_lim_theta": ("acc_lim_theta", "acc_lim_th"),
    "max_vel_theta": ("max_vel_theta", "max_rotational_vel"),
    "min_in_place_vel_theta": ("min_in_place_vel_theta", "min_in_place_rotational_vel"),
    "yaw_goal_tolerance": ("yaw_goal_tolerance",),
}


def rotation_spec(docs: Sequence[tuple[str, Mapping[str, Any]]]) -> Rotation:
    """rotate_recovery's parameters: its own ``sim_granularity`` (``rotate_recovery:``), the
    rates and tolerance from ``TrajectoryPlannerROS`` (its deprecated names too)."""
    blp = _merged(docs, "TrajectoryPlannerROS")
    rot = Rotation()
    for key, names in _ROTATION_KEYS.items():
        for n in names:
            if n in blp:
                rot = replace(rot, **_kw(key, _number(blp[n], f"TrajectoryPlannerROS/{n}")))
                break
    own = _merged(docs, "rotate_recovery")
    if "sim_granularity" in own:
        g = _number(own["sim_granularity"], "rotate_recovery/sim_granularity", 1e-6)
        rot = replace(rot, sim_granularity=g)
    return rot


def sim_config(files: Sequence[Path | str], params: Any) -> SimConfig:
    """The simulation settings of profile ``files`` for a planner with ``params``.

    Raises ProfileError (naming the file and key) for an unknown key or a bad value.
    """
    base = BaseSpec(kinematics=_inferred_kinematics(params), acceleration=_acceleration(params))
    laser = LaserSpec()
    sup = Supervisor()
    seed = 0
    laser_set = False
    sup_fields = {f.name for f in fields(Supervisor)}
    docs = _documents(files)
    for name, doc in docs:
        for key in sup_fields & set(doc):
            where = f"{name}: {key}"
            value = doc[key]
            if key.endswith(("_enabled", "_allowed")):
                if not isinstance(value, bool):
                    msg = f"{where}: expected true or false, found {value!r}"
                    raise ProfileError(msg)
                sup = replace(sup, **_kw(key, value))
            else:
                sup = replace(sup, **_kw(key, _number(value, where)))
        if "dwatune" not in doc:
            continue
        block = _mapping(doc["dwatune"], f"{name}: dwatune")
        where = f"{name}: dwatune"
        _check_keys(block, _TOP, where)
        if "kinematics" in block:
            kin = block["kinematics"]
            if kin not in ("holonomic", "differential"):
                msg = f"{where}.kinematics: expected holonomic or differential, found {kin!r}"
                raise ProfileError(msg)
            base = replace(base, kinematics=kin)
        if "acceleration" in block:
            acc = _triple(block["acceleration"], f"{where}.acceleration")
            if min(acc) < 0.0:
                msg = f"{where}.acceleration: limits must be >= 0, found {list(acc)}"
                raise ProfileError(msg)
            base = replace(base, acceleration=acc)
        if "integration_step" in block:
            step = _number(block["integration_step"], f"{where}.integration_step", 1e-4)
            base = replace(base, step_s=step)
        if "laser" in block:
            lb = _mapping(block["laser"], f"{where}.laser")
            _check_keys(lb, _LASER, f"{where}.laser")
            laser_set = True
            for key, value in lb.items():
                w = f"{where}.laser.{key}"
                if key == "pose":
                    laser = replace(laser, pose=_triple(value, w))
                elif key == "frame_id":
                    laser = replace(laser, frame_id=str(value))
                elif key == "beams":
                    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                        msg = f"{w}: expected a whole number >= 1, found {value!r}"
                        raise ProfileError(msg)
                    laser = replace(laser, beams=value)
                else:
                    laser = replace(
                        laser, **_kw(key, _number(value, w, 1e-9 if key == "rate" else 0.0))
                    )
        if "realism" in block:
            rb = _mapping(block["realism"], f"{where}.realism")
            _check_keys(rb, _REALISM, f"{where}.realism")
            for key, value in rb.items():
                w = f"{where}.realism.{key}"
                if key == "seed":
                    if isinstance(value, bool) or not isinstance(value, int):
                        msg = f"{w}: expected a whole number, found {value!r}"
                        raise ProfileError(msg)
                    seed = value
                elif key == "scan_noise":
                    laser = replace(laser, scan_noise=_number(value, w))
                else:
                    base = replace(base, **_kw(key, _number(value, w)))
    if laser.range_max <= laser.range_min:
        msg = f"dwatune.laser: range_max ({laser.range_max}) must exceed range_min"
        msg += f" ({laser.range_min})"
        raise ProfileError(msg)
    return SimConfig(
        base, laser, sup, seed, laser_set, global_costmap_spec(docs), rotation_spec(docs)
    )
