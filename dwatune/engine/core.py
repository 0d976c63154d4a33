"""The tick engine: a frame, its costmap, the planner's decision, the row; one tick a step."""

from __future__ import annotations

import dataclasses
import functools
import time
from collections.abc import Iterable, Iterator, Sequence
from dataclasses import dataclass
from typing import Any, Protocol

from dwatune.costmap.clearance import ObstacleDistance
from dwatune.engine.costmaps import CostmapSource
from dwatune.engine.rows import tick_row
from dwatune.planners.base import Planner, build_planner
from dwatune.profiles import Profile
from dwatune.types import Costmap, Decision, Frame, PlannerInput


@dataclass(frozen=True, slots=True)
class TickResult:
    """One tick as the engine saw and decided it (the row, and the objects behind it)."""

    row: dict[str, Any]
    frame: Frame
    input: PlannerInput
    decision: Decision


class TickSink(Protocol):
    """Receives every tick as it is planned (e.g. the MCAP writer)."""

    def add(self, tick: TickResult) -> None:
        """Take one planned tick."""


class Engine:
    """A planner fed tick by tick: :meth:`step` plans one frame, :meth:`run_ticks` a sequence.

    The planner keeps its state across steps, so frames must come in time order. ``start_ns``
    is where the rows' ``time_s`` counts from. ``warm_up`` is a throwaway planner of the same
    configuration: before the first tick it plans once, and the costmap source warms up, so
    that compiling (or loading) the numba kernels is in no tick's timings and in no state of
    the real planner.
    """

    def __init__(
        self,
        planner: Planner,
        costmaps: CostmapSource,
        profile: Profile[Any],
        start_ns: int,
        warm_up: Planner | None = None,
    ) -> None:
        self.planner = planner
        self.costmaps = costmaps
        self.profile = profile
        self.start_ns = start_ns
        self._warm_up = warm_up
        self._period_s = 1.0 / profile.controller_frequency
        self._distance: ObstacleDistance | None = None

    @classmethod
    def build(
        cls,
        planner_cls: type[Planner],
        profile: Profile[Any],
        costmaps: CostmapSource,
        start_ns: int,
        keep_rollouts: bool = False,
    ) -> Engine:
        """An engine with a fresh ``planner_cls`` built from ``profile`` (and its warm-up)."""
        config = profile.config()
        planner = build_planner(planner_cls, config, keep_rollouts)
        return cls(planner, costmaps, profile, start_ns, build_planner(planner_cls, config))

    def step(self, frame: Frame) -> TickResult:
        """Plan ``frame``: its costmap, the planner's decision, and the tick's row."""
        if self._warm_up is not None:
            self.costmaps.warm_up(frame)
        costmap, costmap_s = self.costmaps.at(frame)
        distance = self._distance
        if distance is None or distance.costmap is not costmap:
            distance = self._distance = ObstacleDistance(costmap)
        # The plan's receive time tells plan messages apart (each odom-future plan is new).
        plan, plan_id = (
            (None, None) if frame.plan is None else (frame.plan.poses, frame.plan.time_ns)
        )
        # eband's setPlan retry clears the costmap the engine's source owns (resetLayers).
        resets: list[bool] = []
        reset = functools.partial(_reset, self.costmaps, resets)
        inp = PlannerInput(costmap, frame.pose, frame.velocity, plan, frame.time_ns, plan_id, reset)
        if self._warm_up is not None:
            self._warm_up.plan(dataclasses.replace(inp, reset_costmap=None))
            self._warm_up = None
        t0 = time.perf_counter()
        decision = self.planner.plan(inp)
        plan_s = time.perf_counter() - t0
        fp = self.profile.footprint
        row = tick_row(
            self.start_ns, frame, decision, distance, fp, self._period_s, costmap_s, plan_s
        )
        row["costmap_reset"] = bool(resets)
        return TickResult(row, frame, inp, decision)

    def run_ticks(
        self, frames: Iterable[Frame], sinks: Sequence[TickSink] = ()
    ) -> Iterator[TickResult]:
        """Step through ``frames``, handing each result to every sink, then yielding it."""
        for frame in frames:
            tick = self.step(frame)
            for sink in sinks:
                sink.add(tick)
            yield tick


def _reset(costmaps: CostmapSource, resets: list[bool]) -> Costmap:
    """Clear ``costmaps``' costmap as ``resetLayers`` does, note it in ``resets``."""
    resets.append(True)
    return costmaps.reset()
