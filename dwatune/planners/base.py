"""What every planner is: the protocol, its configuration, and the registry of planners.

A planner is a class with a ``name``, a ``Params`` dataclass (fields made with
:func:`dwatune.params.param`, ``NAMESPACE`` naming its ROS namespace), a constructor taking a
:class:`PlannerConfig`, and ``plan(PlannerInput) -> Decision``. State between ticks lives in the
instance; ``get_state``/``set_state`` carry it across ``dwatune tick`` runs as JSON.

Built-ins register through the entry-point group ``dwatune.planners`` exactly as plugins do;
``package.module:ClassName`` loads a class directly. A planner may also ``describe`` what it
searched (:class:`DescribesWindow`, :mod:`dwatune.planners.description`) for ``plot-window``.
One that may call ``PlannerInput.reset_costmap`` says so with ``resets_costmap = True`` (a
prepared replay then builds its costmaps for it, since a reset changes the ones after it).
"""

from __future__ import annotations

import difflib
import importlib
import inspect
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Any, ClassVar, Generic, Protocol, TypeVar, cast, runtime_checkable

from dwatune.errors import PlannerError
from dwatune.footprint import Footprint
from dwatune.planners.description import WindowDescription
from dwatune.types import Decision, PlannerInput

GROUP = "dwatune.planners"

P = TypeVar("P")


@dataclass(frozen=True, slots=True)
class PlannerConfig(Generic[P]):
    """A planner's resolved parameters, the padded footprint and the control rate (Hz)."""

    params: P
    footprint: Footprint
    controller_frequency: float = 20.0

    @property
    def sim_period(self) -> float:
        """h = 1 / controller_frequency: the time one command lasts."""
        return 1.0 / self.controller_frequency


@runtime_checkable
class Planner(Protocol):
    """One planning cycle at a time; a fresh instance per (configuration, recording)."""

    name: ClassVar[str]
    Params: ClassVar[type[Any]]

    def plan(self, inp: PlannerInput) -> Decision:
        """Return the decision for one tick, updating the state kept between ticks."""
        ...

    def get_state(self) -> dict[str, Any]:
        """Return the state between ticks as JSON-serialisable values."""
        ...

    def set_state(self, state: dict[str, Any]) -> None:
        """Restore a state returned by :meth:`get_state`."""
        ...


def build_planner(
    cls: type[Planner], config: PlannerConfig[Any], keep_rollouts: bool = False
) -> Planner:
    """Return a fresh ``cls(config)``; ``keep_rollouts`` asks it to keep every rollout, where it
    has rollouts (a planner without that keyword is built without it)."""
    wants = keep_rollouts and "keep_rollouts" in inspect.signature(cls).parameters
    try:
        return cls(config, keep_rollouts=True) if wants else cls(config)  # type: ignore[call-arg]
    except TypeError as err:
        msg = f"planner {cls.__name__} cannot be built from a PlannerConfig ({err})"
        raise PlannerError(msg) from err


def available() -> dict[str, str]:
    """Return every registered planner name with its ``module:Class`` target."""
    return {ep.name: ep.value for ep in entry_points(group=GROUP)}


def _check(cls: Any, where: str) -> type[Planner]:
    missing = [
        a for a in ("name", "Params", "plan", "get_state", "set_state") if not hasattr(cls, a)
    ]
    if not isinstance(cls, type) or missing:
        msg = f"{where} is not a dwatune planner class (missing {', '.join(missing) or 'a class'})"
        raise PlannerError(msg)
    if not hasattr(getattr(cls, "Params"), "NAMESPACE"):  # noqa: B009 - cls is narrowed to type
        msg = f"{where}: its Params class has no NAMESPACE (the ROS parameter namespace)"
        raise PlannerError(msg)
    return cast("type[Planner]", cls)


def load_planner(name: str) -> type[Planner]:
    """Return the planner class registered as ``name``, or loaded from ``module:Class``.

    Raises PlannerError listing the registered planners (and the nearest name) when unknown.
    """
    if ":" in name:
        module_name, _, attr = name.partition(":")
        try:
            module = importlib.import_module(module_name)
        except ImportError as err:
            msg = f"planner {name!r}: cannot import module {module_name!r} ({err})"
            raise PlannerError(msg) from err
        if not hasattr(module, attr):
            msg = f"planner {name!r}: module {module_name!r} has no {attr!r}"
            raise PlannerError(msg)
        return _check(getattr(module, attr), name)
    registered = {ep.name: ep for ep in entry_points(group=GROUP)}
    if name not in registered:
        near = difflib.get_close_matches(name, list(registered), n=1)
        hint = f" (did you mean {near[0]!r}?)" if near else ""
        listing = ", ".join(sorted(registered)) or "none (is dwatune installed?)"
        msg = f"unknown planner {name!r}{hint}; available: {listing}, or package.module:Class"
        raise PlannerError(msg)
    return _check(registered[name].load(), f"planner {name!r}")


@runtime_checkable
class DescribesWindow(Protocol):
    """The protocol's optional part: a planner that says what it searched, for ``plot-window``
    (a planner without it gets a figure of its samples alone)."""

    def describe(
        self, inp: PlannerInput | None = None, decision: Decision | None = None
    ) -> WindowDescription:
        """Return the velocity sets of the tick ``inp`` that gave ``decision`` (both None:
        the configured search space and plane alone, with no window)."""
        ...


def describe(
    planner: Any, inp: PlannerInput | None = None, decision: Decision | None = None
) -> WindowDescription | None:
    """Return ``planner``'s description of a tick (see :class:`DescribesWindow`), or None for a
    planner without ``describe``; PlannerError when it fails or returns something else."""
    # getattr, not isinstance: a runtime protocol check is cached per class.
    method = getattr(planner, "describe", None)
    if not callable(method):
        return None
    name = getattr(planner, "name", type(planner).__name__)
    try:
        desc = method(inp, decision)
    except (TypeError, ValueError, KeyError, IndexError, AttributeError) as err:
        msg = f"planner {name!r}: describe() failed ({type(err).__name__}: {err})"
        raise PlannerError(msg) from err
    if not isinstance(desc, WindowDescription):
        msg = (
            f"planner {name!r}: describe() returned {type(desc).__name__}, not a WindowDescription"
        )
        raise PlannerError(msg)
    return desc
