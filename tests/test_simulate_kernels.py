"""The simulator's numba kernels against their plain references: navfn and ray casting."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.simulate.navfn import descend, navfn_costs, potential
from dwatune.simulate.raycast import cast_grid
from tests.reference import simulate as ref

pytestmark = pytest.mark.kernels


@st.composite
def grids(draw: st.DrawFn) -> tuple[np.ndarray, tuple[int, int], tuple[int, int]]:
    """A small costmap (values 0..254 and 255) with two free cells inside the border."""
    nx, ny = draw(st.integers(4, 18)), draw(st.integers(4, 18))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    costs = rng.choice([0, 0, 0, 10, 60, 120, 200, 253, 254, 255], size=(ny, nx)).astype(np.uint8)
    a = (draw(st.integers(1, nx - 2)), draw(st.integers(1, ny - 2)))
    b = (draw(st.integers(1, nx - 2)), draw(st.integers(1, ny - 2)))
    costs[a[1], a[0]] = costs[b[1], b[0]] = 0
    return costs, a, b


@settings(max_examples=150, deadline=None)
@given(grids())
def test_navfn_potential_matches_reference(
    case: tuple[np.ndarray, tuple[int, int], tuple[int, int]],
) -> None:
    costs, source, target = case
    cost = navfn_costs(costs)
    got = potential(cost, source, target)
    want = ref.navfn_potential(cost, source, target)
    np.testing.assert_array_equal(got, want)
    assert got[source[1], source[0]] == 0.0


@settings(max_examples=150, deadline=None)
@given(grids())
def test_descend_matches_reference(
    case: tuple[np.ndarray, tuple[int, int], tuple[int, int]],
) -> None:
    costs, source, target = case
    pot = potential(navfn_costs(costs), source, target)
    got = descend(pot, target, source)
    np.testing.assert_array_equal(got, ref.descend(pot, target, source))
    if got.shape[0]:
        assert tuple(got[-1]) == source
        walked = got[:-1]
        values = pot[walked[:, 1], walked[:, 0]]
        assert np.all(np.diff(values) < 0)  # every step goes down the potential
        assert np.all(np.abs(np.diff(walked, axis=0)).max(axis=1, initial=1) == 1)


def test_navfn_costs_follow_set_costmap() -> None:
    costs = np.array([[0, 10, 67, 68], [200, 252, 253, 254], [255, 0, 0, 0]], dtype=np.uint8)
    costs = np.pad(costs, 1)
    got = navfn_costs(costs)[1:-1, 1:-1]
    want = [[50, 80, 251, 253], [253, 253, 254, 254], [253, 50, 50, 50]]
    np.testing.assert_array_equal(got, want)
    assert np.all(navfn_costs(costs)[0] == 254)
    assert navfn_costs(costs, allow_unknown=False)[3, 1] == 254


def test_open_grid_potential_grows_with_distance() -> None:
    cost = navfn_costs(np.zeros((30, 30), dtype=np.uint8))
    pot = potential(cost, (5, 5), (25, 25))
    assert pot[5, 6] == pytest.approx(50.0)
    assert pot[5, 15] == pytest.approx(500.0)
    # The planar-wave update makes the diagonal cheaper than the Manhattan distance.
    assert pot[15, 15] < 2 * 500.0


@st.composite
def scenes(draw: st.DrawFn) -> tuple[np.ndarray, float, np.ndarray, np.ndarray, float]:
    rows, cols = draw(st.integers(1, 14)), draw(st.integers(1, 14))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    occ = rng.random((rows, cols)) < draw(st.floats(0.0, 0.4))
    res = draw(st.sampled_from([0.05, 0.1, 0.37]))
    margin = 2.0 * res
    x = draw(st.floats(-margin, cols * res + margin))
    y = draw(st.floats(-margin, rows * res + margin))
    yaw = draw(st.floats(-math.pi, math.pi))
    angles = np.asarray(draw(st.lists(st.floats(-math.pi, math.pi), min_size=1, max_size=12)))
    return occ, res, np.array([x, y, yaw]), angles, draw(st.floats(0.0, 3.0))


@settings(max_examples=200, deadline=None)
@given(scenes())
def test_cast_grid_matches_reference(
    scene: tuple[np.ndarray, float, np.ndarray, np.ndarray, float],
) -> None:
    occ, res, pose, angles, range_max = scene
    got = cast_grid(occ, res, pose, angles, range_max)
    want = ref.cast(occ, res, pose, angles, range_max)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)


def test_cast_grid_walls() -> None:
    occ = np.zeros((20, 20), dtype=bool)
    occ[:, 15] = True  # a wall at x in [1.5, 1.6)
    r = cast_grid(occ, 0.1, np.array([0.55, 1.05, 0.0]), np.array([0.0, math.pi, math.pi / 4]), 5.0)
    assert r[0] == pytest.approx(0.95)
    assert r[1] == math.inf  # nothing behind, and off the grid there are no obstacles
    assert r[2] == pytest.approx(0.95 * math.sqrt(2.0))
    assert cast_grid(occ, 0.1, np.array([1.55, 1.05, 0.0]), np.zeros(1), 5.0)[0] == 0.0
    assert cast_grid(occ, 0.1, np.array([0.55, 1.05, 0.0]), np.zeros(1), 0.5)[0] == math.inf


def test_cast_grid_rejects_bad_input() -> None:
    with pytest.raises(ValueError, match="pose"):
        cast_grid(np.zeros((2, 2), bool), 0.1, np.array([0.0, 0.0]), np.zeros(1), 1.0)
    with pytest.raises(ValueError, match="resolution"):
        cast_grid(np.zeros((2, 2), bool), 0.0, np.zeros(3), np.zeros(1), 1.0)
