"""TrajectoryPlanner's per-tick shortcuts against their plain references, on random inputs.

The tick's map searches its path and goal grids only as far as reads need
(:mod:`dwatune.planners.trajectory.grids`): whatever cells are read, in whatever order, each
value is the one the complete MapGrid grid holds (with the footprint's cells within_robot in the
path grid). The footprint's reach is filtered over the rollouts' box alone
(``_reach_box_kernel``): inside the box it is the whole map's. The local plan (window and
pruning) is made in one kernel: it is the plain transform and pruning's.
"""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.planners.shared.plan import prune_plan, transform_plan
from dwatune.planners.trajectory.footprint import _reach_box_kernel
from dwatune.planners.trajectory.grids import searched_map
from dwatune.planners.trajectory.local_plan import local_plan
from dwatune.planners.trajectory.rollout import _grid_kernel
from dwatune.types import Costmap
from tests.reference import footprint_cost as fpref
from tests.reference import grids as gref

pytestmark = pytest.mark.kernels

_vertices = st.lists(
    st.tuples(st.floats(-0.4, 0.4), st.floats(-0.4, 0.4)), min_size=1, max_size=5
).map(lambda v: np.array(v, dtype=np.float64))


@st.composite
def _costmaps(draw: st.DrawFn) -> Costmap:
    sx = draw(st.integers(1, 30))
    sy = draw(st.integers(1, 30))
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    values = np.array([0, 10, 100, 252, 253, 254, 255], dtype=np.uint8)
    blocked = draw(st.sampled_from([0.0, 0.05, 0.2, 0.4]))
    p = [0.7 - blocked, 0.15, 0.1, 0.05, blocked / 2, blocked / 4, blocked / 4]
    data = rng.choice(values, size=(sy, sx), p=p).astype(np.uint8)
    res = draw(st.sampled_from([0.05, 0.1]))
    return Costmap(data, res, draw(st.floats(-1.0, 0.0)), draw(st.floats(-1.0, 0.0)))


@settings(max_examples=120, deadline=None)
@given(
    cm=_costmaps(),
    vertices=_vertices,
    seed=st.integers(0, 2**31),
    points=st.integers(1, 6),
)
def test_searched_grids_read_as_the_complete_grids(
    cm: Costmap, vertices: np.ndarray, seed: int, points: int
) -> None:
    rng = np.random.default_rng(seed)
    size_y, size_x = cm.data.shape
    span_x, span_y = size_x * cm.resolution, size_y * cm.resolution
    # plan points on and off the map, pose anywhere near it
    xy = rng.uniform(-0.3, 1.3, (points, 2)) * [span_x, span_y] + [cm.origin_x, cm.origin_y]
    plan = np.column_stack([xy, rng.uniform(-3, 3, points)])
    pose = (
        float(rng.uniform(0, span_x) + cm.origin_x),
        float(rng.uniform(0, span_y) + cm.origin_y),
        float(rng.uniform(-3, 3)),
    )
    m = searched_map(cm, vertices, plan, *pose)
    cells = fpref.footprint_cells(
        cm.data.shape, cm.resolution, cm.origin_x, cm.origin_y, vertices, *pose, True
    )
    within = np.zeros(cm.data.shape, dtype=bool)
    for cx, cy in cells:
        within[cy, cx] = True
    seeds = gref.seeds(
        cm.data, cm.resolution, cm.origin_x, cm.origin_y, gref.densify(plan, cm.resolution)
    )
    expected = (gref.bfs(cm.data, seeds, within), gref.bfs(cm.data, seeds[-1:], None))
    for _ in range(int(rng.integers(1, 2 * size_x * size_y + 2))):
        g = int(rng.integers(0, 2))
        mx, my = int(rng.integers(0, size_x)), int(rng.integers(0, size_y))
        assert _grid_kernel(m, g, mx, my) == expected[g][my, mx]
    for g in (0, 1):
        got = np.array([[_grid_kernel(m, g, x, y) for x in range(size_x)] for y in range(size_y)])
        np.testing.assert_array_equal(got, expected[g])


@settings(max_examples=150, deadline=None)
@given(cm=_costmaps(), vertices=_vertices, box=st.tuples(*[st.floats(0.0, 1.0)] * 4))
def test_reach_over_a_box_is_the_whole_maps(
    cm: Costmap, vertices: np.ndarray, box: tuple[float, float, float, float]
) -> None:
    size_y, size_x = cm.data.shape
    xa, xb = sorted(int(v * (size_x - 1)) for v in box[:2])
    ya, yb = sorted(int(v * (size_y - 1)) for v in box[2:])
    data = np.ascontiguousarray(cm.data)
    got = _reach_box_kernel(
        data, np.ascontiguousarray(vertices[:, 0]), np.ascontiguousarray(vertices[:, 1]),
        cm.resolution, xa, ya, xb, yb,
    )  # fmt: skip
    whole = fpref.reach_max(data, vertices, cm.resolution)
    np.testing.assert_array_equal(got, whole[ya : yb + 1, xa : xb + 1])


@settings(max_examples=200, deadline=None)
@given(
    cm=_costmaps(),
    points=st.lists(st.tuples(*[st.floats(-4.0, 4.0)] * 3), max_size=12),
    pose=st.tuples(st.floats(-3.0, 3.0), st.floats(-3.0, 3.0)),
    prune=st.booleans(),
)
def test_local_plan_is_the_transform_then_the_pruning(
    cm: Costmap, points: list, pose: tuple[float, float], prune: bool
) -> None:
    plan = np.array(points, dtype=np.float64).reshape(-1, 3)
    robot = np.array([*pose, 0.0])
    expected = transform_plan(plan, robot, cm)
    if prune:
        expected = prune_plan(expected, robot)
    np.testing.assert_array_equal(local_plan(plan, robot, cm, prune), expected)
