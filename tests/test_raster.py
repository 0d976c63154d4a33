"""The shared grid primitives (world to cell, the three Bresenham walks, block maxima) against
plain Python."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.planners.shared.raster import (
    block_max,
    line_cells,
    line_clear,
    line_cost,
    world_to_cell,
)
from dwatune.types import Costmap
from tests.reference import footprint_cost as ref


@st.composite
def _costmaps(draw: st.DrawFn) -> Costmap:
    sx = draw(st.integers(1, 40))
    sy = draw(st.integers(1, 40))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    # mostly low costs, with a few 253, 254 and 255 cells
    data = rng.choice(
        np.array([0, 1, 50, 128, 252, 253, 254, 255], dtype=np.uint8),
        size=(sy, sx),
        p=[0.4, 0.1, 0.1, 0.1, 0.1, 0.1, 0.05, 0.05],
    )
    res = draw(st.sampled_from([0.05, 0.1, 0.25]))
    return Costmap(data, res, draw(st.floats(-3, 3)), draw(st.floats(-3, 3)))


def _cell(cm: Costmap) -> st.SearchStrategy[tuple[int, int]]:
    return st.tuples(st.integers(0, cm.size_x - 1), st.integers(0, cm.size_y - 1))


_coordinate = st.one_of(st.floats(-6, 12), st.just(math.nan))


@pytest.mark.kernels
@settings(max_examples=300, deadline=None)
@given(cm=_costmaps(), x=_coordinate, y=_coordinate)
def test_world_to_cell_matches_reference(cm: Costmap, x: float, y: float) -> None:
    want = ref.world_to_cell(x, y, cm.origin_x, cm.origin_y, cm.resolution, cm.size_x, cm.size_y)
    assert world_to_cell(cm, x, y) == want
    if not (math.isnan(x) or math.isnan(y)):
        assert cm.world_to_cell(x, y) == want


@pytest.mark.kernels
@settings(max_examples=300, deadline=None)
@given(data=st.data())
def test_lines_match_reference(data: st.DataObject) -> None:
    cm = data.draw(_costmaps())
    a = data.draw(_cell(cm))
    b = data.draw(_cell(cm))
    cells = list(ref.bresenham(*a, *b))
    assert [tuple(c) for c in line_cells(a, b).tolist()] == cells
    values = [int(cm.data[y, x]) for x, y in cells]
    want = 0
    for v in values:
        if v >= 254:
            want = -2 if v == 255 else -1
            break
        want = max(want, v)
    assert line_cost(cm, a, b) == want
    assert line_clear(cm, a, b) == all(v < 253 for v in values)


@pytest.mark.kernels
@settings(max_examples=100, deadline=None)
@given(cm=_costmaps(), shift=st.integers(0, 4))
def test_block_max_matches_numpy(cm: Costmap, shift: int) -> None:
    got = block_max(cm.data, shift)
    size = 1 << shift
    rows = -(-cm.size_y // size)
    cols = -(-cm.size_x // size)
    assert got.shape == (rows, cols)
    for j in range(rows):
        for i in range(cols):
            block = cm.data[j * size : (j + 1) * size, i * size : (i + 1) * size]
            assert got[j, i] == block.max()


def test_wrappers_reject_bad_input() -> None:
    cm = Costmap(np.zeros((4, 5), dtype=np.uint8), 0.1, 0.0, 0.0)
    with pytest.raises(ValueError, match=r"cell \(5, 0\) is off the 5 x 4 map"):
        line_cost(cm, (0, 0), (5, 0))
    with pytest.raises(ValueError, match="off the"):
        line_clear(cm, (-1, 0), (0, 0))
    with pytest.raises(ValueError, match="uint8"):
        block_max(np.zeros((4, 4)), 2)  # type: ignore[arg-type]
    with pytest.raises(ValueError, match="shift"):
        block_max(cm.data, -1)
