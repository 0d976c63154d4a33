"""Costmap sources: what the planner sees at a tick, built from scans, recorded, or prepared.

A source answers :meth:`CostmapSource.at` once per tick, in time order, with the costmap and the
seconds it took to make. Consecutive ticks may share one costmap object (no update was due);
the engine relies on that only to skip recomputing the obstacle distances. A planner may
:meth:`CostmapSource.reset` the costmap (eband's setPlan retry); prepared costmaps cannot be.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable, Iterator, Sequence
from typing import Protocol

from dwatune.types import F64, Costmap, Frame, Scan


class CostmapMaker(Protocol):
    """What ``LocalCostmap`` and ``RecordedCostmaps`` both are."""

    def update(self, pose: F64, scans: Sequence[Scan], time_ns: int) -> Costmap:
        """The costmap at ``time_ns`` (times do not decrease)."""

    def reset(self) -> Costmap:
        """Clear the costmap as ``resetLayers`` does; the cleared one is returned by the next
        updates until a new one is due."""


class CostmapSource(Protocol):
    """The costmap of each tick."""

    def at(self, frame: Frame) -> tuple[Costmap, float]:
        """The costmap the planner sees at ``frame``, and the seconds making it took."""

    def warm_up(self, frame: Frame) -> None:
        """Compile (or load) what making a costmap needs, on a throwaway, outside timings."""

    def reset(self) -> Costmap:
        """Clear the current costmap (``resetLayers``, eband's setPlan retry) and return it; the
        following ticks see what the robot's costmap would after that reset."""


class BuiltCostmaps:
    """Costmaps made tick by tick by ``maker``; ``fresh`` (if given) makes a throwaway maker of
    the same kind for :meth:`warm_up`."""

    def __init__(self, maker: CostmapMaker, fresh: Callable[[], CostmapMaker] | None = None):
        self.maker = maker
        self._fresh = fresh

    def at(self, frame: Frame) -> tuple[Costmap, float]:
        """Update the maker with the frame's pose and scans; time it."""
        t0 = time.perf_counter()
        costmap = self.maker.update(frame.pose, frame.scans, frame.time_ns)
        return costmap, time.perf_counter() - t0

    def warm_up(self, frame: Frame) -> None:
        """One update of a throwaway maker, so the kernels compile outside the timings."""
        if self._fresh is not None:
            self._fresh().update(frame.pose, frame.scans, frame.time_ns)

    def reset(self) -> Costmap:
        """Reset the maker (the cleared costmap stays until its next due update)."""
        return self.maker.reset()


class CostmapSequence:
    """Costmaps made before: ``(time_ns, costmap, seconds)`` per tick, handed out in order.

    ``seconds`` is what making the costmap took when it was made, so a row's ``costmap_ms`` is
    the same whether its costmap was made for it or prepared once for many configurations.
    """

    def __init__(self, entries: Iterable[tuple[int, Costmap, float]]) -> None:
        self._entries: Iterator[tuple[int, Costmap, float]] = iter(entries)

    def at(self, frame: Frame) -> tuple[Costmap, float]:
        """The next costmap; it must be the one made for ``frame``'s time.

        Raises:
            RuntimeError: The sequence is exhausted or was made for other ticks (a bug).
        """
        entry = next(self._entries, None)
        if entry is None or entry[0] != frame.time_ns:
            msg = f"prepared costmaps do not match the tick at {frame.time_ns} ns"
            raise RuntimeError(msg)
        return entry[1], entry[2]

    def warm_up(self, frame: Frame) -> None:
        """Nothing to compile: the costmaps exist."""

    def reset(self) -> Costmap:
        """Never: a reset would change the costmaps after it, which were made without it.

        Raises:
            RuntimeError: Always (a planner that resets must get its own built costmaps).
        """
        msg = "prepared costmaps cannot be reset: this planner needs costmaps built for it"
        raise RuntimeError(msg)
