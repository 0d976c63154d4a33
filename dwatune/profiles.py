"""Parameter profiles: move_base YAML files and overrides resolved into typed parameters.

``resolve_profile(DWAParams, [a.yaml, b.yaml], ["DWAPlannerROS.sim_time=2.0"])`` merges, lowest
to highest: the defaults (the originals' effective ones, planners.md section 1), each file in
order, a tick file's own mapping, then each ``--set``. Values are type-checked, clamped to the
``.cfg`` ranges as dynamic_reconfigure does (one warning each), old names map to the ROS name,
and every value remembers where it came from (``dwatune profile show``). A key of the planner's
own namespace that nothing reads is an error suggesting the nearest name; keys of other
move_base parts are ignored with one summary warning.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Generic, TypeVar

from dwatune._profile_layout import CF, Assignment, Walker, check_namespace, context, pick
from dwatune._profile_values import (
    Layer,
    clamp,
    fmt_range,
    mapping,
    override,
    parse_set,
    read_file,
)
from dwatune.costmap.params import CostmapParams
from dwatune.errors import PlannerError, ProfileError
from dwatune.footprint import Footprint
from dwatune.params import ParamInfo, param_infos
from dwatune.planners.base import PlannerConfig, available, load_planner
from dwatune.planners.dwa.params import DWAParams
from dwatune.planners.eband.params import EBandParams
from dwatune.planners.revisited_dwa.params import RevisitedParams
from dwatune.planners.trajectory.params import TrajectoryParams

P = TypeVar("P")

#: The built-in planners' parameter classes, so that their parameters can be shown without
#: importing the planners themselves.
BUILTIN_PARAMS: dict[str, type[Any]] = {
    "trajectory": TrajectoryParams,
    "dwa": DWAParams,
    "eband": EBandParams,
    "revisited-dwa": RevisitedParams,
}

#: How the warning of a profile resolved from no file at all begins.
NO_PROFILE = "no --profile"
DEFAULT_CONTROLLER_FREQUENCY = 20.0
_CF_NOTE = (
    "move_base's control rate; h = 1 / it. The planner namespace's value wins over the root's"
    " (the planners find it with searchParam)"
)


@dataclass(frozen=True, slots=True)
class ResolvedParam:
    """One resolved parameter: qualified name, value, where it came from, and what it means.

    ``source`` is ``default``, ``file <path>``, the tick file's name or ``--set``; ``key`` is
    the key as written there (an old alias, a layer block's key), empty for a default.
    """

    name: str
    value: Any
    source: str
    unit: str = ""
    range: tuple[float, float] | None = None
    note: str = ""
    key: str = ""

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready: the range as text, tuples as lists."""
        return {
            "name": self.name,
            "value": _plain(self.value),
            "source": self.source,
            "key": self.key,
            "unit": self.unit,
            "range": fmt_range(self.range),
            "note": self.note,
        }


@dataclass(frozen=True, slots=True, eq=False)
class Profile(Generic[P]):
    """A resolved profile: the planner's parameters, the local costmap's, the padded footprint.

    ``entries`` explain every value (planner namespace, ``local_costmap``,
    ``controller_frequency``); ``warnings`` are one line each. ``layers`` are the sources it was
    resolved from (files as read), so that :meth:`with_values` reads no file again.
    """

    params: P
    costmap: CostmapParams
    footprint: Footprint
    controller_frequency: float
    entries: tuple[ResolvedParam, ...]
    warnings: tuple[str, ...]
    layers: tuple[Layer, ...] = field(default=(), repr=False)

    def with_values(self, values: Mapping[str, Any], source: str = "override") -> Profile[P]:
        """This profile with typed overrides on top, checked exactly as ``--set`` is.

        ``values`` maps dotted names to values (``{"DWAPlannerROS.sim_time": 2.5,
        "local_costmap.inflation_radius": 0.3, "controller_frequency": 10}``); they win over
        every layer, later keys over earlier. Out-of-range values are clamped with a warning;
        ``source`` is their provenance in :attr:`entries`. No file is read again.

        Raises:
            ProfileError: A key nothing reads (with the nearest name), or a value of the wrong
                type, named as ``source 'key=value'``.
        """
        added = [override(k, v, f"{k}={v}", source) for k, v in values.items()]
        layers = [*self.layers, *added]
        return _build(type(self.params), layers, defaults=on_defaults(self) is not None)

    def costmap_key(self) -> CostmapParams:
        """What the local costmap is built from (its parameters, footprint included): two
        profiles with equal keys build the same costmaps from the same scans."""
        return self.costmap

    def config(self) -> PlannerConfig[P]:
        """What a planner is built from."""
        return PlannerConfig(self.params, self.footprint, self.controller_frequency)

    def entry(self, name: str) -> ResolvedParam:
        """The entry of qualified ``name`` (``DWAPlannerROS.sim_time``, ``local_costmap.width``)."""
        for e in self.entries:
            if e.name == name:
                return e
        raise KeyError(name)

    def footprint_dict(self) -> dict[str, Any]:
        """The padded footprint and its radii, JSON-ready."""
        fp = self.footprint
        return {
            "vertices": fp.vertices.tolist(),
            "padding": self.costmap.footprint_padding,
            "from": "footprint" if self.costmap.footprint is not None else "robot_radius",
            "inscribed_radius": fp.inscribed_radius,
            "circumscribed_radius": fp.circumscribed_radius,
        }

    def as_dict(self) -> dict[str, Any]:
        """The whole profile, JSON-ready (what ``profile show --json`` prints)."""
        return {
            "namespace": getattr(type(self.params), "NAMESPACE", ""),
            "parameters": [e.as_dict() for e in self.entries],
            "footprint": self.footprint_dict(),
            "controller_frequency": self.controller_frequency,
            "warnings": list(self.warnings),
        }


def _plain(value: Any) -> Any:
    if isinstance(value, tuple | list):
        return [_plain(v) for v in value]
    return value


def params_class(planner: str) -> type[Any]:
    """The Params class of ``planner``: built-ins without importing them, else via the registry.

    Raises PlannerError for an unknown name or a class that cannot be loaded.
    """
    if planner in BUILTIN_PARAMS:
        return BUILTIN_PARAMS[planner]
    cls = load_planner(planner).Params
    if not hasattr(cls, "__dataclass_fields__"):
        msg = f"planner {planner!r}: its Params class is not a dataclass"
        raise PlannerError(msg)
    return cls


def planner_table() -> list[dict[str, str]]:
    """Every registered planner (and the built-ins): name, target, namespace, description.

    A plugin that cannot be loaded is listed with the reason in its description.
    """
    targets = dict(available())
    for name in BUILTIN_PARAMS:
        targets.setdefault(name, "(built in, not registered)")
    rows = []
    for name in sorted(targets):
        try:
            cls = params_class(name)
        except PlannerError as err:
            rows.append(
                {"name": name, "target": targets[name], "namespace": "?", "about": str(err)}
            )
            continue
        ns = str(getattr(cls, "NAMESPACE", "?"))
        doc = (cls.__doc__ or "").strip().splitlines()
        about = doc[0].strip().replace("``", "") if doc else ""
        about = about.removeprefix(f"{ns}: ")
        rows.append({"name": name, "target": targets[name], "namespace": ns, "about": about})
    return rows


def resolve_profile(
    params_cls: type[P],
    files: Sequence[Path | str] = (),
    sets: Sequence[str] = (),
    inline: Mapping[str, Any] | None = None,
    inline_name: str = "tick file",
) -> Profile[P]:
    """Resolve defaults < ``files`` in order < ``inline`` < ``sets`` into a :class:`Profile`.

    ``inline`` is a mapping in the same move_base layout as a file (a tick file's ``params``);
    ``sets`` are ``KEY=VALUE`` with a dotted KEY (``DWAPlannerROS.sim_time=2.0``,
    ``local_costmap.inflation_radius=0.3``, ``controller_frequency=10``). Raises ProfileError
    (one line, naming the file or ``--set`` and the key) for anything malformed, and for files
    that set another built-in planner's namespace and none of them this one's. With neither
    files nor ``inline`` the profile is the defaults, and its first warning (starting with
    :data:`NO_PROFILE`) says so.
    """
    if not hasattr(params_cls, "NAMESPACE"):
        msg = f"{params_cls.__name__} has no NAMESPACE (the ROS parameter namespace)"
        raise PlannerError(msg)
    layers = [read_file(Path(f)) for f in files]
    if inline is not None:
        layers.append(Layer(inline_name, mapping(inline, inline_name), label=inline_name))
    # ``--set`` strings are parsed here; what they say is checked as with_values' values are.
    layers.extend(parse_set(s) for s in sets)
    return _build(params_cls, layers, defaults=not files and inline is None)


def _build(params_cls: type[P], layers: list[Layer], defaults: bool) -> Profile[P]:
    """The profile of ``layers``; ``defaults``: no file or inline layer (only ``--set``)."""
    ns = str(params_cls.NAMESPACE)  # type: ignore[attr-defined]
    others = {str(c.NAMESPACE): name for name, c in BUILTIN_PARAMS.items() if c is not params_cls}
    check_namespace(ns, layers, others)
    walker = Walker(params_cls, context(layers))
    chosen = pick([a for i, layer in enumerate(layers) for a in walker.walk(layer, i)])
    warnings = walker.warnings
    values, entries = _resolve(param_infos(params_cls), "planner", ns, chosen, warnings)
    cvalues, centries = _resolve(
        walker.costmap_fields, "costmap", "local_costmap", chosen, warnings
    )
    params = params_cls(**values)
    costmap = CostmapParams(**cvalues)
    cf, cf_entry = _controller_frequency(chosen.get(CF), warnings)
    fp = _footprint(costmap, chosen)
    entries = _with_notes(ns, entries, params, costmap)
    if walker.ignored:
        warnings.append(_summary(ns, walker.ignored))
    if defaults:
        warnings.insert(0, _defaults_warning(ns, params, costmap))
    all_entries = (*entries, *centries, cf_entry)
    return Profile(params, costmap, fp, cf, all_entries, tuple(warnings), tuple(layers))


def _resolve(
    infos: dict[str, ParamInfo],
    prefix: str,
    ns: str,
    chosen: dict[str, Assignment],
    warnings: list[str],
) -> tuple[dict[str, Any], list[ResolvedParam]]:
    values: dict[str, Any] = {}
    entries = []
    for name, info in infos.items():
        a = chosen.get(f"{prefix}.{name}")
        value, source, key = info.default, "default", ""
        if a is not None:
            value, source, key = clamp(a.value, info.range), a.layer.source, a.key
            if value != a.value:
                warnings.append(
                    f"{a.where}: {a.value} is outside the .cfg range {fmt_range(info.range)}; "
                    f"clamped to {value} as dynamic_reconfigure does"
                )
        values[name] = value
        entries.append(
            ResolvedParam(f"{ns}.{name}", value, source, info.unit, info.range, info.note, key)
        )
    return values, entries


def _controller_frequency(a: Assignment | None, warnings: list[str]) -> tuple[float, ResolvedParam]:
    if a is None:
        value, source, key = DEFAULT_CONTROLLER_FREQUENCY, "default", ""
    else:
        value, source, key = float(a.value), a.layer.source, a.key
        if not (math.isfinite(value) and value > 0.0):
            warnings.append(
                f"{a.where}: {a.value} is not a positive rate; the planners assume 20 Hz"
            )
            value = DEFAULT_CONTROLLER_FREQUENCY
    return value, ResolvedParam(CF, value, source, "Hz", None, _CF_NOTE, key)


def _footprint(costmap: CostmapParams, chosen: dict[str, Assignment]) -> Footprint:
    try:
        return Footprint.build(costmap.footprint, costmap.robot_radius, costmap.footprint_padding)
    except ProfileError as err:
        a = chosen.get("costmap.footprint") or chosen.get("costmap.robot_radius")
        where = a.where if a is not None else "local_costmap"
        msg = f"{where}: {err}"
        raise ProfileError(msg) from err


#: TrajectoryPlanner at one sample: its step (max - min) / (samples - 1) is infinite.
_ONE_SAMPLE = {
    "vx_samples": "1 is degenerate: the original's step (max - min) / 0 is infinite, so only"
    " the window's lowest vx is sampled",
    "vtheta_samples": "1 is degenerate: the original's step (max - min) / 0 is infinite, so only"
    " w = 0 moves forward, and an in-place turn is never chosen (its test |w| > step fails)",
}


def _with_notes(
    ns: str, entries: list[ResolvedParam], params: Any, costmap: CostmapParams
) -> list[ResolvedParam]:
    """Add the notes that depend on the resolved values (effective weights, undefined values)."""
    res = costmap.resolution
    scaled = ns == "DWAPlannerROS" or bool(getattr(params, "meter_scoring", False))
    out = []
    for e in entries:
        field = e.name.rsplit(".", 1)[-1]
        extra = ""
        if field in ("path_distance_bias", "goal_distance_bias") and scaled:
            extra = f"effective weight {e.value * res:g} (x resolution {res:g})"
        elif field == "occdist_scale" and ns == "DWAPlannerROS" and e.value == 0:
            extra = "it is 0 here"
        elif field == "max_rotational_vel" and e.value != getattr(params, "max_vel_theta", None):
            extra = f"max_vel_theta is {params.max_vel_theta:g}"
        elif field in _ONE_SAMPLE and ns == "TrajectoryPlannerROS" and e.value == 1:
            extra = _ONE_SAMPLE[field]
        if extra:
            e = ResolvedParam(
                e.name,
                e.value,
                e.source,
                e.unit,
                e.range,
                "; ".join(filter(None, [e.note, extra])),
                e.key,
            )
        out.append(e)
    return out


def _defaults_warning(ns: str, params: Any, costmap: CostmapParams) -> str:
    shown = [f"robot_radius {costmap.robot_radius:g}"]
    for name in ("max_vel_x", "max_vel_lin", "max_vel_y"):
        if isinstance(getattr(params, name, None), float):
            shown.append(f"{name} {getattr(params, name):g}")
    if getattr(params, "holonomic_robot", False) or getattr(params, "max_vel_y", 0.0) > 0.0:
        shown.append("a holonomic window")
    return (
        f"{NO_PROFILE}: {ns} and the local costmap run on their defaults ({', '.join(shown)}),"
        " not on this robot's parameters; give its file with --profile (profiles/ has examples)"
    )


def on_defaults(profile: Profile[Any]) -> str | None:
    """The warning that ``profile`` was resolved from no file (defaults only), else None."""
    return next((w for w in profile.warnings if w.startswith(NO_PROFILE)), None)


def _summary(ns: str, ignored: list[tuple[str, str]]) -> str:
    keys = list(dict.fromkeys(key for _, key in ignored))
    files = list(dict.fromkeys(Path(label).name for label, _ in ignored))
    shown = ", ".join(keys[:12]) + (f" and {len(keys) - 12} more" if len(keys) > 12 else "")
    return (
        f"ignored {len(keys)} key(s) that neither {ns} nor the local costmap reads"
        f" (other move_base parts): {shown} (in {', '.join(files)})"
    )
