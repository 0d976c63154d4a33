"""The on-demand MapGrid search against the plain breadth-first search, on random grids.

Whatever cells are read, in whatever order, from whichever of several searches, each value is
the complete search's; a search run to its end is MapGrid's whole grid.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.planners.shared.bfs import LazyGrids
from tests.reference.grids import bfs

pytestmark = pytest.mark.kernels


def _scene(rng: np.random.Generator) -> tuple[np.ndarray, list[np.ndarray]]:
    size_y, size_x = (int(v) for v in rng.integers(1, 14, 2))
    data = np.where(rng.random((size_y, size_x)) < rng.uniform(0.0, 0.5), 254, 0).astype(np.uint8)
    data[rng.random((size_y, size_x)) < 0.05] = 253
    seeds = []
    for _ in range(int(rng.integers(1, 4))):
        k = int(rng.integers(0, 5))
        seeds.append(np.stack([rng.integers(0, size_x, k), rng.integers(0, size_y, k)], axis=1))
    return data, seeds


def _read(grids: LazyGrids, g: int, mx: int, my: int) -> float:
    return grids.value(g, mx, my)


@settings(max_examples=60, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_reads_in_any_order_give_the_complete_search(seed: int) -> None:
    rng = np.random.default_rng(seed)
    data, seeds = _scene(rng)
    grids = LazyGrids.search(data >= 253, seeds)
    expected = [bfs(data, [tuple(c) for c in s.tolist()]) for s in seeds]
    size_y, size_x = data.shape
    for _ in range(int(rng.integers(1, 3 * size_x * size_y))):
        g = int(rng.integers(0, len(seeds)))
        mx, my = int(rng.integers(0, size_x)), int(rng.integers(0, size_y))
        assert _read(grids, g, mx, my) == expected[g][my, mx]
    for g, want in enumerate(expected):
        np.testing.assert_array_equal(grids.full(g), want)


def test_a_read_searches_only_as_far_as_it_needs() -> None:
    data = np.zeros((50, 50), dtype=np.uint8)
    grids = LazyGrids.search(data >= 253, [np.array([[0, 0]])])
    assert _read(grids, 0, 1, 0) == 1.0
    head, tail = grids.state[0]
    assert head == 1  # the seed alone was expanded
    assert tail == 3
    assert _read(grids, 0, 49, 49) == 98.0
    np.testing.assert_array_equal(grids.full(0), bfs(data, [(0, 0)]))


def test_no_seed_and_a_seed_on_an_obstacle() -> None:
    data = np.full((3, 4), 254, dtype=np.uint8)
    grids = LazyGrids.search(data >= 253, [np.zeros((0, 2), np.int64), np.array([[1, 1]])])
    n = 12.0
    assert (grids.full(0) == n + 1).all()
    got = grids.full(1)
    assert got[1, 1] == 0.0  # a seed is never blocked
    assert got[0, 1] == got[1, 0] == got[1, 2] == got[2, 1] == n
    assert got[0, 0] == n + 1


def test_complete_grids_read_as_given_and_bad_input() -> None:
    g = np.arange(6.0).reshape(2, 3)
    grids = LazyGrids.complete([g, 2 * g])
    assert _read(grids, 1, 2, 1) == 10.0
    np.testing.assert_array_equal(grids.full(0), g)
    with pytest.raises(ValueError, match="outside"):
        LazyGrids.search(np.zeros((2, 2), bool), [np.array([[2, 0]])])
    with pytest.raises(IndexError):
        grids.full(2)
    with pytest.raises(IndexError):
        grids.value(0, 3, 0)
