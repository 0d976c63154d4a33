"""The simulator's numba kernels against their plain references: navfn, ray casting, the base."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.geometry import compose
from dwatune.simulate.navfn import descend, navfn_costs, potential
from dwatune.simulate.raycast import GridCaster, cast_grid
from dwatune.simulate.robot import Base, BaseSpec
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
    # Poses off the cell edges: on an edge, which cell a ray starts in is a floating-point tie
    # the two implementations may break differently (test_cast_grid_walls covers edges).
    inside = st.floats(0.02, 0.98)
    x = (draw(st.integers(-2, cols + 1)) + draw(inside)) * res
    y = (draw(st.integers(-2, rows + 1)) + draw(inside)) * res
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


@st.composite
def open_scenes(draw: st.DrawFn) -> tuple[np.ndarray, float, np.ndarray, np.ndarray, float]:
    """Larger grids with few obstacle cells (BARN-like open space), where the rays jump."""
    rows, cols = draw(st.integers(1, 45)), draw(st.integers(1, 45))
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    occ = rng.random((rows, cols)) < draw(st.sampled_from([0.0, 0.002, 0.01, 0.03, 0.1]))
    res = draw(st.sampled_from([0.05, 0.1, 0.37]))
    inside = st.floats(0.02, 0.98)
    x = (draw(st.integers(-3, cols + 2)) + draw(inside)) * res
    y = (draw(st.integers(-3, rows + 2)) + draw(inside)) * res
    yaw = draw(st.floats(-math.pi, math.pi))
    angles = np.asarray(draw(st.lists(st.floats(-math.pi, math.pi), min_size=1, max_size=8)))
    return occ, res, np.array([x, y, yaw]), angles, draw(st.floats(0.0, 30.0))


@settings(max_examples=200, deadline=None)
@given(st.one_of(scenes(), open_scenes()))
def test_grid_caster_matches_reference(
    scene: tuple[np.ndarray, float, np.ndarray, np.ndarray, float],
) -> None:
    occ, res, pose, angles, range_max = scene
    got = GridCaster(occ, res).cast(pose, angles, range_max)
    want = ref.cast(occ, res, pose, angles, range_max)
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-9)


def test_grid_caster_walls_and_axis_rays() -> None:
    occ = np.zeros((40, 60), dtype=bool)
    occ[:, 45] = True  # a wall at x in [4.5, 4.6), far enough for jumps before it
    caster = GridCaster(occ, 0.1)
    angles = np.array([0.0, math.pi, math.pi / 4, math.pi / 2, -math.pi / 2])
    r = caster.cast(np.array([0.55, 1.05, 0.0]), angles, 30.0)
    np.testing.assert_allclose(r, cast_grid(occ, 0.1, np.array([0.55, 1.05, 0.0]), angles, 30.0))
    assert r[0] == pytest.approx(3.95)
    assert r[1] == r[3] == r[4] == math.inf
    assert caster.cast(np.array([4.55, 1.05, 0.0]), np.zeros(1), 5.0)[0] == 0.0
    empty = GridCaster(np.zeros((5, 5), dtype=bool), 0.1)
    assert empty.cast(np.array([0.25, 0.25, 0.3]), np.zeros(3), 30.0).tolist() == [math.inf] * 3
    with pytest.raises(ValueError, match="pose"):
        caster.cast(np.zeros(2), np.zeros(1), 1.0)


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


@pytest.mark.parametrize("seed", range(12))
def test_base_advance_matches_reference(seed: int) -> None:
    rng = np.random.default_rng(seed)
    acc = rng.uniform(0.5, 5.0, 3)
    tau = float(rng.choice([0.0, 0.05, 0.3]))
    spec = BaseSpec("holonomic", (acc[0], acc[1], acc[2]), 0.005, 0.0, tau)
    start = rng.uniform(-3.0, 3.0, 3)
    base = Base(spec, start, np.random.default_rng(0))
    pose, vel = start.copy(), np.zeros(3)
    for _ in range(5):
        cmd = rng.uniform(-1.5, 1.5, 3)
        steps = int(rng.integers(1, 40))
        base.command(cmd)
        got = base.advance(steps)
        want, vel = ref.base_steps(pose, vel, cmd, acc, 0.005, tau, steps)
        pose = want[-1]
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-12)
        np.testing.assert_allclose(base.velocity, vel, rtol=0, atol=1e-12)
        np.testing.assert_allclose(base.measured, vel, rtol=0, atol=1e-12)
    # Exact odometry: the odom pose is the true motion seen from the start.
    np.testing.assert_allclose(compose(start, base.odom), base.pose, atol=1e-9)


def test_cast_grid_on_the_far_edge() -> None:
    # A pose exactly on the grid's far edge sees nothing when it looks out, the border cell
    # when it looks in (the floor lands one cell outside the grid there).
    occ = np.ones((1, 5), dtype=bool)
    r = cast_grid(occ, 0.1, np.array([0.5, 0.05, 0.0]), np.array([0.0, math.pi]), 1.0)
    assert r[0] == math.inf
    assert r[1] == pytest.approx(0.0)
