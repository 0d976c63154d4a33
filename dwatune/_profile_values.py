"""Reading profile layers and checking their values: YAML files, ``--set`` overrides, types.

A value is checked against its field's annotation the way roscpp's ``getParam`` reads it: an
integer where a double is expected is fine, a double where an integer is expected is rounded
(half up), and anything else (a string for a number, a number for a bool) is a
:class:`~dwatune.errors.ProfileError` naming where the value came from.
"""

from __future__ import annotations

import math
import re
import types
import typing
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from dwatune.errors import ProfileError

_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


@dataclass(frozen=True, slots=True)
class Layer:
    """One source of parameters: its label for provenance, its move_base-layout mapping.

    ``override`` layers (``--set``) win over every file whatever the key's nesting, and a key
    they name that nothing reads is an error rather than a warning.
    """

    source: str
    doc: Mapping[str, Any]
    override: bool = False
    label: str = ""

    def where(self, key: str) -> str:
        """How an error names ``key`` of this layer: ``file.yaml: key`` or ``--set 'k=v'``."""
        if self.override:
            return f"{self.source} {self.label!r}"
        return f"{self.label or self.source}: {key}"


def read_file(path: Path) -> Layer:
    """Read one profile file. Raises ProfileError naming the file (and line for YAML errors)."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        msg = f"profile {path}: no such file"
        raise ProfileError(msg) from None
    except (OSError, UnicodeDecodeError) as err:
        msg = f"profile {path}: cannot be read ({getattr(err, 'strerror', None) or err})"
        raise ProfileError(msg) from err
    try:
        doc = yaml.safe_load(text)
    except yaml.YAMLError as err:
        mark = getattr(err, "problem_mark", None)
        line = f" line {mark.line + 1}" if mark is not None else ""
        problem = getattr(err, "problem", None) or str(err).splitlines()[0]
        msg = f"profile {path}{line}: not valid YAML ({problem})"
        raise ProfileError(msg) from err
    return Layer(f"file {path}", mapping(doc, f"profile {path}"), label=str(path))


def mapping(doc: Any, what: str) -> dict[str, Any]:
    """``doc`` as a mapping with string keys (None is empty); ProfileError if it is not one."""
    if doc is None:
        return {}
    if not isinstance(doc, Mapping):
        msg = (
            f"{what}: the top level must be a mapping in move_base layout "
            f"(TrajectoryPlannerROS: ..., local_costmap: ...), found {type(doc).__name__}"
        )
        raise ProfileError(msg)
    return {str(k): v for k, v in doc.items()}


def parse_set(text: str) -> Layer:
    """Parse ``KEY=VALUE`` (dotted KEY, VALUE a YAML scalar or list) into an override layer."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    example = "e.g. TrajectoryPlannerROS.sim_time=2.0 or local_costmap.inflation_radius=0.3"
    if not sep or not key:
        msg = f"--set {text!r}: expected KEY=VALUE ({example})"
        raise ProfileError(msg)
    parts = key.split(".")
    if not all(_NAME.fullmatch(p) for p in parts):
        msg = f"--set {text!r}: KEY must be dot-separated parameter names ({example})"
        raise ProfileError(msg)
    if not raw.strip():
        msg = f"--set {text!r}: no VALUE after '='"
        raise ProfileError(msg)
    try:
        value = yaml.safe_load(raw)
    except yaml.YAMLError as err:
        problem = getattr(err, "problem", None) or "cannot be parsed"
        msg = f"--set {text!r}: VALUE is not a YAML scalar or list ({problem})"
        raise ProfileError(msg) from err
    if isinstance(value, Mapping) or value is None:
        msg = f"--set {text!r}: VALUE must be a number, a bool, a string or a list"
        raise ProfileError(msg)
    return override(key, value, text, "--set")


def override(key: str, value: Any, label: str, source: str) -> Layer:
    """An override layer setting dotted ``key`` (checked as names) to ``value``; messages name
    it as ``source 'label'``."""
    parts = key.split(".")
    if not all(_NAME.fullmatch(p) for p in parts):
        msg = f"{source} {label!r}: KEY must be dot-separated parameter names"
        raise ProfileError(msg)
    doc: Any = value
    for part in reversed(parts):
        doc = {part: doc}
    return Layer(source, doc, override=True, label=label)


def kinds(cls: type) -> dict[str, Any]:
    """The resolved annotation of every field of dataclass ``cls``."""
    return typing.get_type_hints(cls)


def _describe(value: Any) -> str:
    text = repr(value)
    return f"{text[:40]}... ({type(value).__name__})" if len(text) > 40 else text


def _number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def coerce(kind: Any, value: Any, where: str, warnings: list[str]) -> Any:
    """Check ``value`` against annotation ``kind``; return it converted. ``where`` names it."""
    if isinstance(kind, types.UnionType) or typing.get_origin(kind) is typing.Union:
        options = [k for k in typing.get_args(kind) if k is not type(None)]
        if value is None:
            return None
        return coerce(options[0], value, where, warnings) if len(options) == 1 else value
    expected = None
    if kind is bool:
        if isinstance(value, bool):
            return value
        expected = "true or false"
    elif kind is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        if isinstance(value, float) and math.isfinite(value):
            rounded = math.floor(value) if value % 1.0 < 0.5 else math.ceil(value)
            if rounded != value:
                warnings.append(f"{where}: {value} for an integer parameter; {rounded} is used")
            return int(rounded)
        expected = "an integer"
    elif kind is float:
        if _number(value) and not (isinstance(value, float) and math.isnan(value)):
            return float(value)
        expected = "a number"
        if isinstance(value, str) and _parses_as_float(value):
            expected += " (YAML reads this as a string: write it with a '.' as in 1.0e-3)"
    elif kind is str:
        if isinstance(value, str):
            return value
        expected = "a string"
    elif typing.get_origin(kind) in (tuple, list):
        if isinstance(value, list | tuple):
            return tuple(tuple(v) if isinstance(v, list) else v for v in value)
        expected = "a list"
    else:
        return value
    msg = f"{where}: expected {expected}, found {_describe(value)}"
    raise ProfileError(msg)


def _parses_as_float(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def footprint(value: Any, where: str) -> tuple[tuple[float, float], ...] | None:
    """A footprint polygon from a list of ``[x, y]`` or the string form move_base accepts."""
    raw = value
    if isinstance(value, str):
        try:
            raw = yaml.safe_load(value)
        except yaml.YAMLError:
            raw = value
    if raw is None or raw == []:
        return None
    try:
        points = tuple((float(p[0]), float(p[1])) for p in raw if len(p) == 2)
    except (TypeError, ValueError, IndexError):
        points = ()
    if (
        len(points) != len(raw)
        or len(points) < 3
        or any(isinstance(c, bool) for p in raw for c in p)
    ):
        msg = f"{where}: expected at least 3 [x, y] points, found {_describe(value)}"
        raise ProfileError(msg)
    if not all(math.isfinite(c) for p in points for c in p):
        msg = f"{where}: the footprint has a non-finite coordinate: {_describe(value)}"
        raise ProfileError(msg)
    return points


def clamp(value: Any, rng: tuple[float, float] | None) -> Any:
    """``value`` clamped to ``rng`` as dynamic_reconfigure clamps (same type as ``value``)."""
    if rng is None or not _number(value):
        return value
    lo, hi = rng
    out = min(max(value, lo), hi)
    return type(value)(out)


def fmt_range(rng: tuple[float, float] | None) -> str:
    """``[lo, hi]`` for display; empty when there is no range."""
    if rng is None:
        return ""
    lo, hi = rng
    top = "inf" if hi >= 2**31 - 1 else f"{hi:g}"
    return f"[{lo:g}, {top}]"
