import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.footprint import Footprint
from dwatune.planners.shared.footprint_cost import footprint_cells, footprint_cost, footprint_costs
from dwatune.planners.shared.raster import _block_max_kernel
from dwatune.planners.trajectory.footprint import (
    BLOCK_SHIFT,
    _footprint_cost_scratch_kernel,
    _reach_max_kernel,
)
from dwatune.types import Costmap
from tests.reference import footprint_cost as ref

SQUARE = np.array([[-0.2, -0.2], [-0.2, 0.2], [0.2, 0.2], [0.2, -0.2]])


def _map(fill: int = 0, size: int = 20) -> Costmap:
    """20 x 20 cells of 0.1 m from (0, 0): the square at (1.05, 1.05) spans cells 8..12."""
    return Costmap(np.full((size, size), fill, dtype=np.uint8), 0.1, 0.0, 0.0)


def test_free_map_costs_zero() -> None:
    assert footprint_cost(_map(), SQUARE, 1.05, 1.05, 0.0) == 0.0


def test_interior_and_centre_not_checked() -> None:
    cm = _map()
    cm.data[9:12, 9:12] = 254  # strictly inside the outline (cells 8 and 12 are the outline)
    assert footprint_cost(cm, SQUARE, 1.05, 1.05, 0.0) == 0.0


def test_lethal_on_outline_rejects() -> None:
    cm = _map()
    cm.data[8, 10] = 254
    assert footprint_cost(cm, SQUARE, 1.05, 1.05, 0.0) == -1.0


def test_unknown_on_outline_gives_minus_two() -> None:
    cm = _map()
    cm.data[12, 9] = 255
    assert footprint_cost(cm, SQUARE, 1.05, 1.05, 0.0) == -2.0


def test_inscribed_on_outline_does_not_reject() -> None:
    cm = _map()
    cm.data[8, 10] = 253
    cm.data[12, 12] = 100
    assert footprint_cost(cm, SQUARE, 1.05, 1.05, 0.0) == 253.0


def test_off_map() -> None:
    cm = _map()
    assert footprint_cost(cm, SQUARE, -0.5, 1.0, 0.0) == -3.0  # centre off
    assert footprint_cost(cm, SQUARE, 0.1, 1.0, 0.0) == -3.0  # a vertex off


def test_point_footprint_checks_the_centre_cell() -> None:
    cm = _map()
    point = np.zeros((1, 2))
    cm.data[10, 10] = 253
    assert footprint_cost(cm, point, 1.05, 1.05, 0.0) == -1.0
    cm.data[10, 10] = 255
    assert footprint_cost(cm, point, 1.05, 1.05, 0.0) == -2.0
    cm.data[10, 10] = 17
    assert footprint_cost(cm, point, 1.05, 1.05, 0.0) == 17.0


def test_vectorised_costs_match() -> None:
    cm = _map()
    cm.data[8, 10] = 254
    poses = np.array([[1.05, 1.05, 0.0], [1.55, 1.55, 0.0], [-1.0, 0.0, 0.0]])
    assert footprint_costs(cm, SQUARE, poses).tolist() == [-1.0, 0.0, -3.0]


def test_cells_outline_and_fill() -> None:
    cm = _map()
    outline = {tuple(c) for c in footprint_cells(cm, SQUARE, 1.05, 1.05, 0.0, False)}
    assert len(outline) == 16  # the 5 x 5 ring
    filled = {tuple(c) for c in footprint_cells(cm, SQUARE, 1.05, 1.05, 0.0, True)}
    assert filled == {(x, y) for x in range(8, 13) for y in range(8, 13)}


def test_bad_vertices() -> None:
    with pytest.raises(ValueError, match="vertices"):
        footprint_cost(_map(), np.zeros((3,)), 0.0, 0.0, 0.0)


_poly = st.lists(st.tuples(st.floats(-0.6, 0.6), st.floats(-0.6, 0.6)), min_size=1, max_size=6).map(
    lambda v: np.array(v, dtype=np.float64)
)


@st.composite
def _costmaps(draw: st.DrawFn) -> Costmap:
    sx = draw(st.integers(8, 20))
    sy = draw(st.integers(8, 20))
    seed = draw(st.integers(0, 2**31))
    rng = np.random.default_rng(seed)
    values = np.array([0, 10, 100, 252, 253, 254, 255], dtype=np.uint8)
    data = rng.choice(values, size=(sy, sx), p=[0.5, 0.15, 0.15, 0.05, 0.05, 0.05, 0.05])
    res = draw(st.sampled_from([0.05, 0.1, 0.125]))
    return Costmap(data.astype(np.uint8), res, draw(st.floats(-1.0, 1.0)), draw(st.floats(-1, 1)))


_pose = st.tuples(st.floats(-1.5, 3.0), st.floats(-1.5, 3.0), st.floats(-7.0, 7.0))


@pytest.mark.kernels
@settings(max_examples=150, deadline=None)
@given(cm=_costmaps(), vertices=_poly, pose=_pose)
def test_cost_kernel_matches_reference(cm: Costmap, vertices: np.ndarray, pose: tuple) -> None:
    got = footprint_cost(cm, vertices, *pose)
    want = ref.footprint_cost(cm.data, cm.resolution, cm.origin_x, cm.origin_y, vertices, *pose)
    assert got == want


@pytest.mark.kernels
@settings(max_examples=150, deadline=None)
@given(cm=_costmaps(), vertices=_poly, pose=_pose, fill=st.booleans())
def test_cells_kernel_matches_reference(
    cm: Costmap, vertices: np.ndarray, pose: tuple, fill: bool
) -> None:
    got = [tuple(c) for c in footprint_cells(cm, vertices, *pose, fill).tolist()]
    want = ref.footprint_cells(
        cm.data.shape, cm.resolution, cm.origin_x, cm.origin_y, vertices, *pose, fill
    )
    assert got == want


@pytest.mark.kernels
def test_ridgeback_rotated_cells_match_reference() -> None:
    fp = Footprint.build([[-0.48, -0.3965], [-0.48, 0.3965], [0.48, 0.3965], [0.48, -0.3965]])
    cm = Costmap(np.zeros((120, 120), dtype=np.uint8), 0.05, -3.0, -3.0)
    for th in np.linspace(-3.2, 3.2, 17):
        got = [tuple(c) for c in footprint_cells(cm, fp.vertices, 0.013, -0.021, th, True)]
        want = ref.footprint_cells(
            (120, 120), 0.05, -3.0, -3.0, fp.vertices, 0.013, -0.021, th, True
        )
        assert got == want


@pytest.mark.kernels
@settings(max_examples=150, deadline=None)
@given(cm=_costmaps(), vertices=_poly, pose=_pose, floor=st.sampled_from([0.0, 10.0, 100.0, 253.0]))
def test_bounded_cost_is_exact_where_it_matters(
    cm: Costmap, vertices: np.ndarray, pose: tuple, floor: float
) -> None:
    x, y, th = pose
    data = np.ascontiguousarray(cm.data)
    if cm.world_to_cell(x, y) is None:
        return  # the rollout checks the centre first
    block = _block_max_kernel(data, BLOCK_SHIFT)
    got = _footprint_cost_scratch_kernel(
        data, block, BLOCK_SHIFT, cm.resolution, cm.origin_x, cm.origin_y,
        np.ascontiguousarray(vertices[:, 0]), np.ascontiguousarray(vertices[:, 1]),
        x, y, th, math.cos(th), math.sin(th), floor, np.empty((len(vertices), 2), np.int64),
    )  # fmt: skip
    exact = ref.footprint_cost(data, cm.resolution, cm.origin_x, cm.origin_y, vertices, x, y, th)
    if exact < 0 or exact > floor:
        assert got == exact
    else:
        assert 0 <= got <= floor


@st.composite
def _sparse_costmaps(draw: st.DrawFn) -> Costmap:
    """Mostly free maps (lethal cells rare), where the reach shortcut often applies."""
    sx = draw(st.integers(1, 40))
    sy = draw(st.integers(1, 40))
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    values = np.array([0, 10, 100, 252, 253, 254, 255], dtype=np.uint8)
    lethal = draw(st.sampled_from([0.0, 0.002, 0.01, 0.05]))
    p = [0.7 - 2 * lethal, 0.15, 0.1, 0.03, 0.02, lethal, lethal]
    data = rng.choice(values, size=(sy, sx), p=p).astype(np.uint8)
    res = draw(st.sampled_from([0.05, 0.1, 0.125]))
    return Costmap(data, res, draw(st.floats(-1.0, 1.0)), draw(st.floats(-1, 1)))


@pytest.mark.kernels
@settings(max_examples=150, deadline=None)
@given(cm=_sparse_costmaps(), vertices=_poly)
def test_reach_max_matches_reference(cm: Costmap, vertices: np.ndarray) -> None:
    data = np.ascontiguousarray(cm.data)
    got = _reach_max_kernel(
        data, np.ascontiguousarray(vertices[:, 0]), np.ascontiguousarray(vertices[:, 1]),
        cm.resolution,
    )  # fmt: skip
    assert np.array_equal(got, ref.reach_max(data, vertices, cm.resolution))


@pytest.mark.kernels
@settings(max_examples=300, deadline=None)
@given(cm=_sparse_costmaps(), vertices=_poly, pose=_pose)
def test_reach_bounds_the_footprint_cost(cm: Costmap, vertices: np.ndarray, pose: tuple) -> None:
    """Below 254 at the centre's cell, the footprint is on the map, legal and costs at most that."""
    x, y, th = pose
    cell = cm.world_to_cell(x, y)
    if cell is None:
        return
    reach = ref.reach_max(cm.data, vertices, cm.resolution)
    near = int(reach[cell[1], cell[0]])
    exact = ref.footprint_cost(cm.data, cm.resolution, cm.origin_x, cm.origin_y, vertices, x, y, th)
    if near < 254:
        assert 0 <= exact <= near
