import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.costmap.inflation import Inflation, cell_distance, inflate, inflation_cost
from dwatune.errors import ProfileError
from tests.reference import costmap as ref

RES, INSCRIBED, RADIUS, K = 0.05, 0.2, 0.55, 10.0


def _expected(d_cells: float) -> int:
    """The cost d cells from the lethal cell, by hand: 0 beyond 11 cells (0.55 m)."""
    if d_cells > 11:
        return 0
    if d_cells == 0:
        return 254
    if d_cells * RES <= INSCRIBED:
        return 253
    return math.floor(252 * math.exp(-K * (d_cells * RES - INSCRIBED)))


def _grid(cells: list[tuple[int, int]], fill: int = 0, shape: tuple[int, int] = (31, 31)):
    g = np.full(shape, fill, dtype=np.uint8)
    for x, y in cells:
        g[y, x] = 254
    return g


def test_cost_function_values() -> None:
    assert inflation_cost(0.0, INSCRIBED, K) == 254
    assert inflation_cost(0.05, INSCRIBED, K) == 253
    assert inflation_cost(0.2, INSCRIBED, K) == 253  # at the inscribed radius: still 253
    assert inflation_cost(0.25, INSCRIBED, K) == 152  # 252 e^-0.5 = 152.8
    assert inflation_cost(0.55, INSCRIBED, K) == 7  # 252 e^-3.5 = 7.6
    assert inflation_cost(0.25, INSCRIBED, 0.0) == 252
    assert cell_distance(0.55, 0.05) == 11
    assert cell_distance(0.56, 0.05) == 12
    assert cell_distance(-1.0, 0.05) == 0


def test_single_lethal_cell() -> None:
    out = inflate(_grid([(15, 15)]), RES, INSCRIBED, RADIUS, K)
    assert out[15, 15:28].tolist() == [254, 253, 253, 253, 253, 152, 92, 56, 34, 20, 12, 7, 0]
    assert out[15 + 4, 15 + 3] == 152  # 5 cells away on the diagonal (3, 4)
    assert out[15 + 8, 15 + 7] == 9  # 10.63 cells: 252 e^-3.315 = 9.2
    assert out[15 + 8, 15 + 8] == 0  # 11.3 cells: beyond the radius
    ys, xs = np.mgrid[0:31, 0:31]
    d = np.sqrt((xs - 15.0) ** 2 + (ys - 15.0) ** 2)
    expected = np.vectorize(_expected)(d)
    np.testing.assert_array_equal(out, expected)


def test_two_inflations_meet_at_the_nearer_source() -> None:
    out = inflate(_grid([(10, 15), (18, 15)]), RES, INSCRIBED, RADIUS, K)
    assert out[15, 14] == 253  # 4 cells from both
    assert out[18, 14] == 152  # 5 cells from both, on the diagonals (4, 3)
    assert out[15, 12] == 253  # 2 from the first, 6 from the second
    ys, xs = np.mgrid[0:31, 0:31]
    d = np.minimum(np.hypot(xs - 10.0, ys - 15.0), np.hypot(xs - 18.0, ys - 15.0))
    np.testing.assert_array_equal(out, np.vectorize(_expected)(d))


def test_unknown_cells_take_only_inscribed_costs() -> None:
    out = inflate(_grid([(15, 15)], fill=255), RES, INSCRIBED, RADIUS, K)
    assert out[15, 15] == 254
    assert out[15, 16:20].tolist() == [253, 253, 253, 253]  # 253 overwrites unknown
    assert out[15, 20:28].tolist() == [255] * 8  # 152 and below do not
    assert out[15, 27] == 255


def test_an_unknown_cell_beside_an_obstacle() -> None:
    g = _grid([(15, 15)])
    g[15, 16] = 255  # inside the inscribed radius: becomes 253
    g[15, 21] = 255  # 6 cells away: the cost (92) does not overwrite it
    g[15, 22] = 255
    out = inflate(g, RES, INSCRIBED, RADIUS, K)
    assert out[15, 16] == 253
    assert out[15, 21] == 255
    assert out[15, 22] == 255
    assert out[15, 23] == 34  # the inflation passes through unknown cells


def test_existing_costs_keep_the_larger() -> None:
    g = _grid([(15, 15)])
    g[15, 21] = 200
    g[15, 22] = 10
    out = inflate(g, RES, INSCRIBED, RADIUS, K)
    assert out[15, 21] == 200
    assert out[15, 22] == 56


def test_no_radius_no_inflation() -> None:
    g = _grid([(15, 15)])
    np.testing.assert_array_equal(inflate(g, RES, INSCRIBED, 0.0, K), g)
    one = inflate(g, RES, INSCRIBED, 0.01, K)  # rounds up to one cell
    assert one[15, 14:17].tolist() == [253, 254, 253]
    assert one[14, 14] == 0  # sqrt(2) > 1 cell


def test_input_not_modified_and_bad_parameters() -> None:
    g = _grid([(3, 3)], shape=(8, 8))
    before = g.copy()
    inflate(g, RES, INSCRIBED, RADIUS, K)
    np.testing.assert_array_equal(g, before)
    with pytest.raises(ProfileError, match="cost_scaling_factor"):
        inflate(g, RES, INSCRIBED, RADIUS, -1.0)
    with pytest.raises(ProfileError, match="resolution"):
        inflate(g, 0.0, INSCRIBED, RADIUS, K)
    with pytest.raises(ProfileError, match="inflation_radius"):
        inflate(g, RES, INSCRIBED, math.nan, K)


def test_box_limits_the_sources() -> None:
    g = _grid([(2, 2), (28, 28)])
    layer = Inflation(RES, INSCRIBED, RADIUS, K)
    layer.apply(g, 0, 0, 10, 10)  # (28, 28) is 18 cells outside: not a source
    assert g[2, 3] == 253
    assert g[28, 27] == 0
    assert g[2, 14] == 0


@st.composite
def _cases(draw: st.DrawFn):
    sy = draw(st.integers(1, 16))
    sx = draw(st.integers(1, 16))
    cells = draw(
        st.lists(st.sampled_from([0, 0, 0, 0, 254, 255, 253, 100, 1]), min_size=sx * sy,
                 max_size=sx * sy)
    )  # fmt: skip
    grid = np.array(cells, dtype=np.uint8).reshape(sy, sx)
    res = draw(st.sampled_from([0.025, 0.05, 0.1]))
    inscribed = draw(st.floats(0.0, 0.4))
    radius = draw(st.floats(0.0, 0.5))
    k = draw(st.floats(0.0, 20.0))
    x0 = draw(st.integers(0, sx))
    y0 = draw(st.integers(0, sy))
    box = (x0, y0, draw(st.integers(x0, sx)), draw(st.integers(y0, sy)))
    return grid, res, inscribed, radius, k, box


@pytest.mark.kernels
@settings(max_examples=150, deadline=None)
@given(_cases())
def test_kernel_matches_reference(case) -> None:
    grid, res, inscribed, radius, k, box = case
    out = grid.copy()
    Inflation(res, inscribed, radius, k).apply(out, *box)
    np.testing.assert_array_equal(out, ref.inflate(grid, res, inscribed, radius, k, box))


@pytest.mark.kernels
def test_kernel_matches_reference_on_random_maps() -> None:
    rng = np.random.default_rng(7)
    for _ in range(25):
        sy, sx = (int(v) for v in rng.integers(5, 30, 2))
        u = rng.random((sy, sx))
        grid = np.where(u < 0.04, 254, np.where(u < 0.1, 255, 0)).astype(np.uint8)
        out = inflate(grid, 0.05, 0.12, 0.4, 6.0)
        np.testing.assert_array_equal(out, ref.inflate(grid, 0.05, 0.12, 0.4, 6.0))
