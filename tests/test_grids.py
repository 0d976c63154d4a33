import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.planners.shared.grids import (
    densify_plan,
    goal_distance_grid,
    path_distance_grid,
    propagate_distances,
)
from dwatune.types import Costmap
from tests.reference import grids as ref


def _map(size_x: int = 10, size_y: int = 6) -> Costmap:
    return Costmap(np.zeros((size_y, size_x), dtype=np.uint8), 1.0, 0.0, 0.0)


def test_densify_inserts_points_with_later_yaw() -> None:
    plan = np.array([[0.0, 0.0, 0.0], [0.3, 0.0, 1.0], [0.35, 0.0, 2.0]])
    out = densify_plan(plan, 0.1)
    assert out[:, 0].tolist() == pytest.approx([0.0, 0.1, 0.2, 0.3, 0.35])
    assert out[1:4, 2].tolist() == [1.0, 1.0, 1.0]
    assert out[4, 2] == 2.0


def test_path_grid_bfs_and_obstacle_values() -> None:
    cm = _map()
    cm.data[:, 5] = 254
    cm.data[5, 5] = 0  # a gap at the top row
    plan = np.array([[0.5, 0.5, 0.0], [1.5, 0.5, 0.0]])
    grid, ok = path_distance_grid(cm, plan)
    n = 60
    assert ok
    assert grid[0, 0] == 0.0
    assert grid[0, 1] == 0.0
    assert grid[3, 1] == 3.0
    assert grid[0, 5] == n  # the wall, reached
    assert grid[5, 5] == 9.0  # through the gap: from seed (1, 0), 4 across and 5 up
    assert grid[0, 6] == 15.0  # on through (6, 5) and down
    cm.data[5, 5] = 254
    grid, _ = path_distance_grid(cm, plan)
    assert grid[0, 6] == n + 1  # sealed off: unreachable


def test_within_robot_cells_pass() -> None:
    cm = _map()
    cm.data[:, 5] = 254
    within = np.zeros(cm.data.shape, dtype=bool)
    within[2, 5] = True
    plan = np.array([[0.5, 2.5, 0.0]])
    grid, _ = path_distance_grid(cm, plan, within)
    assert grid[2, 5] == 5.0
    assert grid[2, 6] == 6.0
    plain, _ = path_distance_grid(cm, plan)
    assert plain[2, 6] == 61.0


def test_seed_on_obstacle_still_seeds_and_unknown_stops() -> None:
    cm = _map()
    cm.data[0, 1] = 254
    cm.data[0, 3] = 255
    plan = np.array([[0.5, 0.5, 0.0], [1.5, 0.5, 0.0], [2.5, 0.5, 0.0], [3.5, 0.5, 0.0]])
    plan = np.vstack([plan, [[4.5, 0.5, 0.0]]])
    grid, _ = path_distance_grid(cm, plan)
    assert grid[0, 1] == 0.0  # lethal, but a seed
    assert grid[0, 4] == 4.0  # (4, 0) is no seed: the run stopped at the unknown cell


def test_goal_seed_is_last_of_first_run() -> None:
    cm = _map()
    plan = np.array([[-5.0, 0.5, 0.0], [0.5, 0.5, 0.0], [2.5, 0.5, 0.0], [20.0, 0.5, 0.0]])
    plan = np.vstack([plan, [[7.5, 0.5, 0.0]]])
    grid, ok = goal_distance_grid(cm, plan)
    assert ok
    assert grid[0, 2] == 0.0
    assert grid[0, 7] == 5.0


def test_no_seed_is_all_unreachable() -> None:
    cm = _map()
    grid, ok = goal_distance_grid(cm, np.array([[50.0, 50.0, 0.0]]))
    assert not ok
    assert np.all(grid == 61.0)
    grid, ok = path_distance_grid(cm, np.zeros((0, 3)))
    assert not ok
    assert np.all(grid == 61.0)


def test_propagate_with_values() -> None:
    cm = _map()
    grid = propagate_distances(cm, np.array([0, 9]), np.array([0, 0]), np.array([10.0, 0.5]))
    assert grid[0, 0] == 9.5  # the second seed's 0.5 + 9 beats the first seed's own 10
    assert grid[0, 9] == 0.5


@st.composite
def _case(draw: st.DrawFn) -> tuple[Costmap, np.ndarray, np.ndarray]:
    sx = draw(st.integers(3, 14))
    sy = draw(st.integers(3, 14))
    rng = np.random.default_rng(draw(st.integers(0, 2**31)))
    values = np.array([0, 50, 253, 254, 255], dtype=np.uint8)
    data = rng.choice(values, size=(sy, sx), p=[0.6, 0.1, 0.1, 0.1, 0.1]).astype(np.uint8)
    cm = Costmap(data, 0.1, 0.0, 0.0)
    k = draw(st.integers(0, 6))
    plan = np.column_stack(
        [rng.uniform(-0.3, sx * 0.1 + 0.3, k), rng.uniform(-0.3, sy * 0.1 + 0.3, k), np.zeros(k)]
    )
    within = rng.random((sy, sx)) < 0.2
    return cm, plan, within


@pytest.mark.kernels
@settings(max_examples=120, deadline=None)
@given(case=_case(), use_within=st.booleans())
def test_grids_match_reference(case: tuple, use_within: bool) -> None:
    cm, plan, within = case
    w = within if use_within else None
    dense = densify_plan(plan, cm.resolution)
    want_dense = ref.densify(plan, cm.resolution)
    assert dense.tolist() == [list(p) for p in want_dense]
    seeds = ref.seeds(cm.data, cm.resolution, cm.origin_x, cm.origin_y, want_dense)
    grid, ok = path_distance_grid(cm, dense, w)
    assert ok == bool(seeds)
    np.testing.assert_array_equal(grid, ref.bfs(cm.data, seeds, w))
    goal, ok = goal_distance_grid(cm, dense, w)
    np.testing.assert_array_equal(goal, ref.bfs(cm.data, seeds[-1:], w))


@pytest.mark.kernels
@settings(max_examples=120, deadline=None)
@given(case=_case(), data=st.data())
def test_dijkstra_matches_reference(case: tuple, data: st.DataObject) -> None:
    cm, _, within = case
    k = data.draw(st.integers(0, 5))
    mx = np.array(data.draw(st.lists(st.integers(0, cm.size_x - 1), min_size=k, max_size=k)))
    my = np.array(data.draw(st.lists(st.integers(0, cm.size_y - 1), min_size=k, max_size=k)))
    vals = np.array(data.draw(st.lists(st.floats(0.0, 20.0), min_size=k, max_size=k)))
    grid = propagate_distances(cm, mx.astype(np.int64), my.astype(np.int64), vals, within)
    want = ref.dijkstra(cm.data, list(zip(mx.tolist(), my.tolist(), strict=True)), vals, within)
    np.testing.assert_array_equal(grid, want)
    zeros = np.zeros(k)
    bfs = propagate_distances(cm, mx.astype(np.int64), my.astype(np.int64), zeros, within)
    cells = list(zip(mx.tolist(), my.tolist(), strict=True))
    np.testing.assert_array_equal(bfs, ref.bfs(cm.data, cells, within))
