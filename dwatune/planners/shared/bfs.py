"""MapGrid's breadth-first search (computeTargetDistance), expanded only as far as reads need.

The original marks a cell when it first reaches it, and with every seed at 0 a FIFO search gives
each cell its final distance at that moment. So the search may stop as soon as every cell read
so far is marked and go on when a later read needs more: whatever the order of reads, each value
read is the one the complete search gives. A DWAPlanner critic reads a few hundred cells near
the robot, so most of the grid is never searched.

:class:`LazyGrids` holds ``G`` searches over one costmap. Each is padded by one marked cell on
every side, so neighbours need no bounds checks. A reached cell that blocks holds N (its number
of cells, the obstacle value) and is not expanded; a cell never reached reads N + 1.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from dwatune._jit import kernel
from dwatune.types import F64

I64 = NDArray[np.int64]
U8 = NDArray[np.uint8]
BoolGrid = NDArray[np.bool_]

MARKED = np.uint8(1)
STOP = np.uint8(2)
WANTED = np.uint8(4)


@kernel
def _template_kernel(blocked: BoolGrid, out: U8) -> None:
    """``out``: the padded flags of a search over ``blocked`` before any seed (the border
    MARKED, blocking cells STOP)."""
    size_y, size_x = blocked.shape
    width = size_x + 2
    out[:] = MARKED
    for y in range(size_y):
        row = (y + 1) * width + 1
        for x in range(size_x):
            out[row + x] = STOP if blocked[y, x] else 0


@kernel
def _start_kernel(
    template: U8, width: int, seeds_mx: I64, seeds_my: I64, offsets: I64, dist: F64, flags: U8,
    queue: I64, state: I64,
) -> None:  # fmt: skip
    """Search ``g`` on ``template``'s flags (:func:`_template_kernel`, rows ``width`` long)
    from its seeds ``offsets[g]`` .. ``offsets[g + 1]``, none expanded yet."""
    for g in range(offsets.shape[0] - 1):
        flags[g, :] = template
        tail = 0
        for s in range(offsets[g], offsets[g + 1]):
            c = (seeds_my[s] + 1) * width + seeds_mx[s] + 1
            if not flags[g, c] & MARKED:
                flags[g, c] |= MARKED
                dist[g, c] = 0.0
                queue[g, tail] = c
                tail += 1
        state[g, 0] = 0
        state[g, 1] = tail


@kernel
def _init_kernel(
    blocked: BoolGrid, seeds_mx: I64, seeds_my: I64, offsets: I64, dist: F64, flags: U8,
    queue: I64, state: I64,
) -> None:  # fmt: skip
    template = np.empty(flags.shape[1], dtype=np.uint8)
    _template_kernel(blocked, template)
    _start_kernel(
        template, blocked.shape[1] + 2, seeds_mx, seeds_my, offsets, dist, flags, queue, state
    )


@kernel
def _advance_kernel(
    dist: F64, flags: U8, queue: I64, state: I64, g: int, width: int, obstacle: float, wanted: int
) -> None:
    """Expand search ``g`` until ``wanted`` cells flagged WANTED are marked (or to its end).

    Leaves no WANTED cell unmarked unless the search ended, so a later call counts only its own.
    """
    d, f, q = dist[g], flags[g], queue[g]
    head, tail = state[g, 0], state[g, 1]
    while head < tail and wanted != 0:
        c = q[head]
        head += 1
        nv = d[c] + 1.0
        for n in (c - 1, c + 1, c - width, c + width):
            fn = f[n]
            if fn & MARKED:
                continue
            f[n] = fn | MARKED
            if fn:  # wanted or blocking: rare, so tested once on the common path
                if fn & WANTED:
                    wanted -= 1
                if fn & STOP:
                    d[n] = obstacle
                    continue
            d[n] = nv
            q[tail] = n
            tail += 1
    state[g, 0] = head
    state[g, 1] = tail


@kernel
def _want_kernel(flags: U8, g: int, c: int) -> int:
    """Flag padded cell ``c`` of search ``g`` as wanted; 1 if it still has to be reached."""
    f = flags[g, c]
    if f & (MARKED | WANTED):
        return 0
    flags[g, c] = f | WANTED
    return 1


@kernel
def _read_kernel(
    dist: F64, flags: U8, queue: I64, state: I64, g: int, width: int, obstacle: float, mx: int,
    my: int,
) -> float:  # fmt: skip
    """The value of cell ``(mx, my)`` in search ``g``, searching on as far as it needs."""
    c = (my + 1) * width + mx + 1
    if _want_kernel(flags, g, c):
        _advance_kernel(dist, flags, queue, state, g, width, obstacle, 1)
    return dist[g, c] if flags[g, c] & MARKED else obstacle + 1.0


@dataclass(frozen=True, slots=True)
class LazyGrids:
    """``G`` MapGrid searches over one costmap of ``size_y`` x ``size_x`` cells, run on demand.

    Kernels flag the cells they will read WANTED, run ``_advance_kernel`` with their number, then
    read ``dist`` where MARKED (N + 1 elsewhere); :meth:`value` does that for one cell.
    """

    dist: F64
    flags: U8
    queue: I64
    state: I64
    size_x: int
    size_y: int

    @property
    def width(self) -> int:
        """Padded row length."""
        return self.size_x + 2

    @property
    def obstacle(self) -> float:
        """The value of a reached blocking cell (N); N + 1 is unreachable."""
        return float(self.size_x * self.size_y)

    @property
    def shape(self) -> tuple[int, int]:
        """The costmap's shape ``(size_y, size_x)``."""
        return self.size_y, self.size_x

    @classmethod
    def search(cls, blocked: BoolGrid, seeds: Sequence[I64]) -> LazyGrids:
        """One search per array of seed cells ``(S, 2)`` ``(mx, my)`` (all at 0), none run yet.

        ``blocked`` (size_y, size_x) says which cells hold N when reached and are not expanded;
        seeds are never blocked. Seeds must lie on the grid.
        """
        b = np.ascontiguousarray(blocked, dtype=np.bool_)
        if b.ndim != 2:
            msg = f"blocked must be 2-D, got {b.shape}"
            raise ValueError(msg)
        size_y, size_x = b.shape
        cells = [np.ascontiguousarray(s, dtype=np.int64).reshape(-1, 2) for s in seeds]
        for s in cells:
            if not bool(np.all((s >= 0) & (s < np.array([size_x, size_y])))):
                msg = "a seed cell lies outside the costmap"
                raise ValueError(msg)
        g = len(cells)
        if g == 0:
            msg = "at least one search is needed"
            raise ValueError(msg)
        padded = (size_y + 2) * (size_x + 2)
        both = np.concatenate(cells) if cells else np.zeros((0, 2), np.int64)
        offsets = np.cumsum([0] + [s.shape[0] for s in cells]).astype(np.int64)
        grids = cls(
            np.empty((g, padded)),
            np.empty((g, padded), dtype=np.uint8),
            np.empty((g, size_x * size_y), dtype=np.int64),
            np.zeros((g, 2), dtype=np.int64),
            size_x,
            size_y,
        )
        _init_kernel(
            b, np.ascontiguousarray(both[:, 0]), np.ascontiguousarray(both[:, 1]), offsets,
            grids.dist, grids.flags, grids.queue, grids.state,
        )  # fmt: skip
        return grids

    @classmethod
    def complete(cls, grids: Sequence[F64]) -> LazyGrids:
        """Grids whose every value is already known (nothing left to search)."""
        shape = grids[0].shape
        if any(g.shape != shape or g.ndim != 2 for g in grids):
            msg = f"grids must be 2-D of one shape, got {[g.shape for g in grids]}"
            raise ValueError(msg)
        size_y, size_x = shape
        dist = np.zeros((len(grids), size_y + 2, size_x + 2))
        for i, g in enumerate(grids):
            dist[i, 1:-1, 1:-1] = g
        n = len(grids)
        padded = (size_y + 2) * (size_x + 2)
        return cls(
            dist.reshape(n, padded),
            np.full((n, padded), MARKED, dtype=np.uint8),
            np.zeros((n, 1), dtype=np.int64),
            np.zeros((n, 2), dtype=np.int64),
            size_x,
            size_y,
        )

    def value(self, g: int, mx: int, my: int) -> float:
        """The value of cell ``(mx, my)`` in search ``g``, searching on as far as it needs."""
        if not (0 <= g < self.dist.shape[0] and 0 <= mx < self.size_x and 0 <= my < self.size_y):
            msg = f"cell ({mx}, {my}) of search {g}: not in {self.dist.shape[0]} x {self.shape}"
            raise IndexError(msg)
        return float(
            _read_kernel(self.dist, self.flags, self.queue, self.state, g, self.width,
                         self.obstacle, mx, my)
        )  # fmt: skip

    def full(self, g: int) -> F64:
        """Search ``g`` run to its end, as MapGrid's grid ``(size_y, size_x)``."""
        if not 0 <= g < self.dist.shape[0]:
            msg = f"search {g} of {self.dist.shape[0]}"
            raise IndexError(msg)
        _advance_kernel(
            self.dist, self.flags, self.queue, self.state, g, self.width, self.obstacle, -1
        )
        out = np.empty((self.size_y, self.size_x))
        _unpad_kernel(self.dist[g], self.flags[g], self.obstacle + 1.0, out)
        return out


@kernel
def _unpad_kernel(dist: F64, flags: U8, unreached: float, out: F64) -> None:
    size_y, size_x = out.shape
    width = size_x + 2
    for y in range(size_y):
        row = (y + 1) * width + 1
        for x in range(size_x):
            out[y, x] = dist[row + x] if flags[row + x] & MARKED else unreached
