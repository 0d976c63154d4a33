"""The move_base parameter layout: which key of which file sets which parameter.

A profile file is what ``rosparam load`` would put under ``move_base``: the planner's namespace
block, ``local_costmap`` (or the costmap keys at the top level, as ``costmap_common_params.yaml``
is loaded into the costmap's namespace), the layer plugin blocks and their observation sources,
and move_base's own ``controller_frequency``. :class:`Walker` turns each layer into
:class:`Assignment` records; :func:`pick` chooses the value that wins for each parameter:

- among files (and a tick file's own mapping), the most specific key wins, as costmap_2d's
  ``searchParam`` and the layers' own namespaces read them (an observation source's block over
  the obstacle layer's over the costmap's; the ROS name over an old alias; the planner
  namespace's ``controller_frequency`` over the root's), then the later file;
- a ``--set`` wins over every file; of two ``--set``, the later.
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from dwatune._profile_values import Layer, coerce, footprint, kinds
from dwatune.costmap.params import CostmapParams
from dwatune.errors import ProfileError
from dwatune.params import param_infos

CF = "controller_frequency"
SIMULATION = "dwatune"
_INFLATION_KEYS = frozenset({"inflation_radius", "cost_scaling_factor"})
_OBSTACLE_KEYS = frozenset(
    {"obstacle_range", "raytrace_range", "track_unknown_space", "max_obstacle_height"}
)
_SOURCE_KEYS = frozenset(
    {
        "marking",
        "clearing",
        "obstacle_range",
        "raytrace_range",
        "inf_is_valid",
        "min_obstacle_height",
        "max_obstacle_height",
    }
)


@dataclass(frozen=True, slots=True)
class Assignment:
    """One value a layer gives one parameter (``target``: ``planner.X``, ``costmap.X``, ``cf``)."""

    target: str
    value: Any
    layer: Layer
    key: str
    rank: int
    order: tuple[int, int]

    @property
    def where(self) -> str:
        """How messages name this value's origin."""
        return self.layer.where(self.key)


@dataclass(slots=True)
class Context:
    """What the files say about the costmap's layers: which blocks are read, and as what."""

    inflation: str | None = "inflation_layer"
    obstacle: str | None = "obstacle_layer"
    blocks: set[str] = field(default_factory=lambda: {"static_layer"})
    source: str | None = None
    other_sources: set[str] = field(default_factory=set)
    sources_at_costmap_level: bool = False


def pick(assignments: list[Assignment]) -> dict[str, Assignment]:
    """The winning assignment of every target (see the module docstring)."""
    best: dict[str, Assignment] = {}
    for a in assignments:
        cur = best.get(a.target)
        if cur is None:
            best[a.target] = a
        elif a.layer.override or cur.layer.override:
            if a.layer.override and (not cur.layer.override or a.order > cur.order):
                best[a.target] = a
        elif (a.rank, a.order) > (cur.rank, cur.order):
            best[a.target] = a
    return best


def _plugins(value: Any, layer: Layer, key: str) -> list[tuple[str, str]]:
    ok = isinstance(value, list) and all(
        isinstance(p, Mapping) and "name" in p and "type" in p for p in value
    )
    if not ok:
        msg = f"{layer.where(key)}: expected a list of {{name: ..., type: ...}}, found {value!r}"
        raise ProfileError(msg)
    return [(str(p["name"]), str(p["type"])) for p in value]


def _sources(value: Any, layer: Layer, key: str) -> list[str]:
    if not isinstance(value, str):
        msg = f"{layer.where(key)}: expected a space-separated string of sources, found {value!r}"
        raise ProfileError(msg)
    return value.split()


def context(layers: list[Layer]) -> Context:
    """Find the layer plugins and the obstacle layer's first observation source."""
    plugins: list[tuple[str, str]] | None = None
    sources: dict[str, list[str]] = {}
    for layer in layers:
        local = layer.doc.get("local_costmap")
        scopes = [(layer.doc, "")]
        if isinstance(local, Mapping):
            scopes.append(({str(k): v for k, v in local.items()}, "local_costmap."))
        for scope, prefix in scopes:
            if "plugins" in scope:
                plugins = _plugins(scope["plugins"], layer, prefix + "plugins")
            if "observation_sources" in scope:
                key = prefix + "observation_sources"
                sources[""] = _sources(scope["observation_sources"], layer, key)
            for name, block in scope.items():
                if isinstance(block, Mapping) and "observation_sources" in block:
                    key = f"{prefix}{name}.observation_sources"
                    sources[name] = _sources(block["observation_sources"], layer, key)
    ctx = Context()
    if plugins is not None:
        ctx.inflation = next((n for n, t in plugins if "InflationLayer" in t), None)
        ctx.obstacle = next(
            (n for n, t in plugins if "ObstacleLayer" in t or "VoxelLayer" in t), None
        )
        ctx.blocks = {n for n, _ in plugins}
    names = sources.get(ctx.obstacle or "") if ctx.obstacle in sources else None
    if names is None and plugins is None and "" in sources:
        names, ctx.sources_at_costmap_level = sources[""], True
    if names:
        ctx.source, ctx.other_sources = names[0], set(names[1:])
    return ctx


def check_namespace(ns: str, layers: list[Layer], planners: Mapping[str, str]) -> None:
    """Refuse files written for another planner: some file sets another planner's namespace
    (``planners`` maps namespace to planner name) and no file sets ``ns``, so every ``ns``
    parameter would silently be its default.

    Raises:
        ProfileError: Naming the file, both namespaces and the planner the file is for.
    """
    files = [layer for layer in layers if not layer.override]
    if any(ns in layer.doc for layer in files):
        return
    for layer in files:
        other = next((key for key in layer.doc if key != ns and key in planners), None)
        if other is not None:
            msg = (
                f"{layer.label or layer.source} sets {other} (--planner {planners[other]}) but "
                f"not {ns}, the namespace this planner reads: every {ns} parameter would be "
                f"its default; give a profile written for this planner"
            )
            raise ProfileError(msg)


class Walker:
    """Turns layers into assignments for planner ``params_cls`` and the local costmap."""

    def __init__(self, params_cls: type, ctx: Context) -> None:
        self.ns: str = params_cls.NAMESPACE  # type: ignore[attr-defined]
        self.fields = param_infos(params_cls)
        self.kinds = kinds(params_cls)
        self.aliases = {a: n for n, i in self.fields.items() for a in i.aliases}
        self.ignored_keys: frozenset[str] = getattr(params_cls, "IGNORED", frozenset())
        self.no_effect: Mapping[str, str] = getattr(params_cls, "NO_EFFECT", {})
        self.root_keys: frozenset[str] = getattr(params_cls, "ROOT_KEYS", frozenset())
        self.costmap_fields = param_infos(CostmapParams)
        self.costmap_kinds = kinds(CostmapParams)
        self.ctx = ctx
        self.warnings: list[str] = []
        self.ignored: list[tuple[str, str]] = []
        self._out: list[Assignment] = []
        self._layer = Layer("", {})
        self._index = 0

    def walk(self, layer: Layer, index: int) -> list[Assignment]:
        """Every assignment ``layer`` makes; warnings and ignored keys accumulate on ``self``."""
        self._out, self._layer, self._index = [], layer, index
        local = None
        for key, value in layer.doc.items():
            if key == self.ns:
                self._planner(value, key)
            elif key == CF:
                self._emit(CF, value, key, 0)
            elif key in self.root_keys:
                self._emit(f"planner.{key}", value, key, 1)
            elif key == "base_local_planner":
                self._check_planner(value, key)
            elif key == SIMULATION:
                continue  # the simulator's own block (dwatune.simulate.config reads it)
            elif key == "local_costmap":
                local = value
            else:
                self._costmap_key(key, value, "")
        if local is not None:
            if not isinstance(local, Mapping):
                msg = f"{layer.where('local_costmap')}: expected a mapping, found {local!r}"
                raise ProfileError(msg)
            for key, value in local.items():
                self._costmap_key(str(key), value, "local_costmap.")
        return self._out

    def _emit(self, target: str, raw: Any, key: str, rank: int) -> None:
        where = self._layer.where(key)
        if target == CF:
            value = coerce(float, raw, where, self.warnings)
        elif target == "costmap.footprint":
            value = footprint(raw, where)
        elif target.startswith("costmap."):
            value = coerce(self.costmap_kinds[target[8:]], raw, where, self.warnings)
        else:
            value = coerce(self.kinds[target[8:]], raw, where, self.warnings)
        order = (self._index, len(self._out))
        self._out.append(Assignment(target, value, self._layer, key, rank, order))

    def _ignore(self, key: str) -> None:
        if self._layer.override:
            msg = f"{self._layer.where(key)}: {key} is not read by {self.ns}, the local costmap"
            msg += f" or move_base's controller_frequency{self._hint(key)}"
            raise ProfileError(msg)
        self.ignored.append((self._layer.label, key))

    def _hint(self, key: str) -> str:
        if "." not in key and key.endswith("ROS"):
            return f" (the planner replayed reads {self.ns})"
        last = key.rsplit(".", 1)[-1]
        if last in self.fields or last in self.aliases:
            return f" (did you mean {self.ns}.{last}?)"
        near = difflib.get_close_matches(last, list(self.costmap_fields), n=1)
        return f" (did you mean local_costmap.{near[0]}?)" if near else ""

    def _check_planner(self, value: Any, key: str) -> None:
        name = str(value).rsplit("/", 1)[-1]
        if name != self.ns:
            self.warnings.append(
                f"{self._layer.where(key)} is {value!r}, but the planner replayed reads {self.ns}"
            )

    def _planner(self, block: Any, key: str) -> None:
        if block is None:
            return
        if not isinstance(block, Mapping):
            msg = f"{self._layer.where(key)}: expected a mapping of {self.ns} parameters"
            raise ProfileError(msg)
        for name, value in block.items():
            name = str(name)
            dotted = f"{key}.{name}"
            if name in self.no_effect:
                text = f"{self._layer.where(dotted)} has no effect: {self.no_effect[name]}"
                if self._layer.override:
                    raise ProfileError(text)
                self.warnings.append(text)
            elif name in self.fields:
                self._emit(f"planner.{name}", value, dotted, 1)
            elif name in self.aliases:
                self._emit(f"planner.{self.aliases[name]}", value, dotted, 0)
            elif name == CF:
                self._emit(CF, value, dotted, 1)
            elif name not in self.ignored_keys:
                known = [*self.fields, *self.aliases, *self.ignored_keys, *self.no_effect, CF]
                near = difflib.get_close_matches(name, known, n=1, cutoff=0.6)
                hint = f"did you mean {near[0]!r}?" if near else "`dwatune planners` lists them"
                msg = f"{self._layer.where(dotted)}: not a {self.ns} parameter ({hint})"
                raise ProfileError(msg)

    def _costmap_key(self, key: str, value: Any, prefix: str) -> None:
        dotted = prefix + key
        ctx = self.ctx
        if key in self.costmap_fields:
            self._emit(f"costmap.{key}", value, dotted, 0)
        elif key in CostmapParams.IGNORED:
            return
        elif not isinstance(value, Mapping):
            self._ignore(dotted)
        elif key == ctx.inflation:
            self._block(value, dotted, _INFLATION_KEYS, 1)
        elif key == ctx.obstacle:
            self._obstacle(value, dotted)
        elif ctx.sources_at_costmap_level and key == ctx.source:
            self._block(value, dotted, _SOURCE_KEYS, 2)
        elif not (key in ctx.blocks or (ctx.sources_at_costmap_level and key in ctx.other_sources)):
            self._ignore(dotted)

    def _block(
        self, block: Mapping[str, Any], prefix: str, keys: frozenset[str], rank: int
    ) -> None:
        for name, value in block.items():
            name = str(name)
            if name in keys:
                self._emit(f"costmap.{name}", value, f"{prefix}.{name}", rank)
            elif name not in CostmapParams.IGNORED:
                self._ignore(f"{prefix}.{name}")

    def _obstacle(self, block: Mapping[str, Any], prefix: str) -> None:
        ctx = self.ctx
        for name, value in block.items():
            name = str(name)
            nested = not ctx.sources_at_costmap_level and isinstance(value, Mapping)
            if name in _OBSTACLE_KEYS:
                self._emit(f"costmap.{name}", value, f"{prefix}.{name}", 1)
            elif nested and name == ctx.source:
                self._block(value, f"{prefix}.{name}", _SOURCE_KEYS, 2)
            elif not (name in CostmapParams.IGNORED or (nested and name in ctx.other_sources)):
                self._ignore(f"{prefix}.{name}")
