"""Declaring planner parameters: ROS name, default, unit, range, old aliases, notes.

A planner's parameters are a frozen dataclass whose fields are made with :func:`param`; the
profile loader reads the metadata to merge YAML files, clamp to ranges as dynamic_reconfigure
does, resolve aliases, and explain every value in ``dwatune profile show``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

_KEY = "dwatune"


@dataclass(frozen=True, slots=True)
class ParamInfo:
    """What the profile loader knows about one parameter.

    ``range`` is the ``.cfg`` range that dynamic_reconfigure clamps to (None: not clamped);
    ``note`` is printed beside the value in ``profile show`` (quirks of the original).
    """

    name: str
    default: Any
    unit: str
    range: tuple[float, float] | None
    aliases: tuple[str, ...]
    doc: str
    note: str


def param(
    default: Any,
    *,
    unit: str = "",
    range: tuple[float, float] | None = None,
    aliases: tuple[str, ...] = (),
    doc: str = "",
    note: str = "",
) -> Any:
    """Return a dataclass field declaring one ROS parameter (see :class:`ParamInfo`)."""
    meta = {_KEY: (unit, range, aliases, doc, note)}
    return dataclasses.field(default=default, metadata=meta)


def param_infos(cls: type) -> dict[str, ParamInfo]:
    """Return the :class:`ParamInfo` of every :func:`param` field of dataclass ``cls``."""
    out: dict[str, ParamInfo] = {}
    for f in dataclasses.fields(cls):
        if _KEY not in f.metadata:
            continue
        unit, rng, aliases, doc, note = f.metadata[_KEY]
        out[f.name] = ParamInfo(f.name, f.default, unit, rng, aliases, doc, note)
    return out
