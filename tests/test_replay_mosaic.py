"""The obstacle mosaic of a replay (obstacles.npz) against its cell-by-cell definition."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.replay.mosaic import FILE, ObstacleMosaic
from dwatune.types import Cost, Costmap
from tests.reference.mosaic import mosaic_grid

_COSTS = st.sampled_from([0, 100, int(Cost.INSCRIBED), int(Cost.LETHAL), int(Cost.UNKNOWN)])


@st.composite
def costmaps(draw: st.DrawFn) -> list[Costmap]:
    """A few small costmaps at shifting origins (some at another resolution), some repeated."""
    out: list[Costmap] = []
    for _ in range(draw(st.integers(0, 6))):
        if out and draw(st.booleans()):
            out.append(out[-1])  # the same costmap again, as ticks between updates see it
            continue
        ny, nx = draw(st.integers(1, 7)), draw(st.integers(1, 7))
        data = np.array(draw(st.lists(_COSTS, min_size=nx * ny, max_size=nx * ny)), np.uint8)
        res = draw(st.sampled_from([0.05, 0.05, 0.1]))
        ox = draw(st.floats(-3.0, 3.0, allow_nan=False))
        oy = draw(st.floats(-3.0, 3.0, allow_nan=False))
        out.append(Costmap(data.reshape(ny, nx), res, ox, oy))
    return out


@settings(max_examples=150, deadline=None)
@given(costmaps(), st.integers(1, 40))
def test_mosaic_is_the_greatest_cost_of_each_cell_seen(maps: list[Costmap], merge_at: int) -> None:
    mosaic = ObstacleMosaic()
    mosaic.MERGE_AT = merge_at  # merge part-way, as a long replay does
    for cm in maps:
        mosaic.add_costmap(cm)
    got, want = mosaic.grid(), mosaic_grid(maps)
    if want is None:
        assert got is None
        return
    assert got is not None
    np.testing.assert_array_equal(got[0], want[0])
    assert got[1:] == want[1:]


def test_mosaic_writes_its_grid(tmp_path: Path) -> None:
    data = np.zeros((4, 5), np.uint8)
    data[1, 2], data[3, 4] = Cost.LETHAL, Cost.INSCRIBED
    mosaic = ObstacleMosaic()
    mosaic.add_costmap(Costmap(data, 0.05, -1.0, 2.0))
    mosaic.write(tmp_path)
    with np.load(tmp_path / FILE) as npz:
        np.testing.assert_array_equal(npz["data"], [[254, 0, 0], [0, 0, 0], [0, 0, 253]])
        assert float(npz["resolution"]) == 0.05
        np.testing.assert_allclose(npz["origin"], [-0.9, 2.05])


def test_mosaic_of_no_obstacle_writes_nothing(tmp_path: Path) -> None:
    mosaic = ObstacleMosaic()
    mosaic.add_costmap(Costmap(np.full((3, 3), 100, np.uint8), 0.05, 0.0, 0.0))
    mosaic.write(tmp_path)
    assert not (tmp_path / FILE).exists()
