"""Revisited DWA's goal distance along the plan (planners.md section 6 step 7, figure 5.12)."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.planners.revisited_dwa.goal import along_plan_goal_grid, along_plan_seeds
from dwatune.planners.shared.grids import densify_plan, goal_distance_grid
from dwatune.types import Costmap
from tests.reference import grids as ref_grids
from tests.reference import revisited as ref

# --- goal distance along the plan --------------------------------------------------------------


def free_map(nx: int, ny: int, res: float = 0.05) -> Costmap:
    return Costmap(np.zeros((ny, nx), dtype=np.uint8), res, 0.0, 0.0)


def polyline(*corners: tuple[float, float], step: float = 0.05) -> np.ndarray:
    """Points every ``step`` along the corners' polyline (yaw 0)."""
    pts = [np.array(corners[0], dtype=float)]
    for a, b in itertools.pairwise(corners):
        a_, b_ = np.array(a, dtype=float), np.array(b, dtype=float)
        n = round(float(np.hypot(*(b_ - a_))) / step)
        pts += [a_ + (b_ - a_) * (k / n) for k in range(1, n + 1)]
    xy = np.array(pts)
    return np.column_stack([xy, np.zeros(len(xy))])


@pytest.mark.kernels
@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1))
def test_along_plan_grid_matches_reference(seed: int) -> None:
    rng = np.random.default_rng(seed)
    ny, nx = int(rng.integers(4, 14)), int(rng.integers(4, 14))
    data = rng.choice(np.array([0, 50, 253, 254, 255], dtype=np.uint8), size=(ny, nx),
                      p=[0.6, 0.15, 0.08, 0.1, 0.07])  # fmt: skip
    cm = Costmap(data, 0.1, -0.2, 0.3)
    plan = np.column_stack(
        [rng.uniform(-0.5, 1.6, 6), rng.uniform(0.0, 1.9, 6), rng.uniform(-3, 3, 6)]
    )
    dense = densify_plan(plan, cm.resolution)
    mx, my, values = along_plan_seeds(cm, dense)
    cells, want = ref.along_plan_seeds(data, 0.1, -0.2, 0.3, dense)
    assert list(zip(mx.tolist(), my.tolist(), strict=True)) == cells
    assert values.tolist() == want
    grid, seeded = along_plan_goal_grid(cm, dense)
    assert seeded == bool(cells)
    np.testing.assert_array_equal(grid, ref_grids.dijkstra(data, cells, want))


def test_plan_cells_cost_their_distance_to_go() -> None:
    cm = free_map(40, 20)
    # Along y = 0.525 (row 10), x from 0.135 to 1.635: 31 cells, 0.05 m apart (off the cell
    # centres so that points densification may insert never share a cell with a lower value).
    plan = polyline((0.135, 0.525), (1.635, 0.525))
    grid, seeded = along_plan_goal_grid(cm, densify_plan(plan, cm.resolution))
    assert seeded
    row = grid[10, 2:33]
    np.testing.assert_allclose(row, np.arange(30, -1, -1), atol=1e-9)
    # Off the plan: the distance to go from the nearest plan cell plus the way there.
    assert grid[13, 2] == pytest.approx(33.0)
    assert grid[10, 0] == pytest.approx(32.0)
    assert grid[10, 39] == pytest.approx(7.0)  # beyond the local goal


def pockets(grid: np.ndarray) -> list[list[int]]:
    """The reachable cells (my, mx) from which no non-increasing 4-connected walk goes lower."""
    ny, nx = grid.shape
    pad = np.pad(grid, 1, constant_values=np.inf)
    shifts = ((0, 1), (2, 1), (1, 0), (1, 2))
    ok = np.full(grid.shape, False)
    for dy, dx in shifts:
        ok |= pad[dy : dy + ny, dx : dx + nx] < grid
    while True:  # plateaus: a cell is fine if an equal neighbour is
        okp = np.pad(ok, 1, constant_values=False)
        more = ok.copy()
        for dy, dx in shifts:
            more |= (pad[dy : dy + ny, dx : dx + nx] == grid) & okp[dy : dy + ny, dx : dx + nx]
        if np.array_equal(more, ok):
            break
        ok = more
    return np.argwhere((grid < nx * ny) & ~ok).tolist()


@pytest.mark.parametrize("legs", ["straight", "diagonal"])
def test_local_goal_behind_a_wall_makes_no_pocket(legs: str) -> None:
    """Figure 5.12: a U-shaped plan around a wall; the local goal lies behind it."""
    data = np.zeros((100, 100), dtype=np.uint8)
    data[0:70, 50] = 254  # a wall at x = 2.5 m from y = 0 to 3.5 m
    cm = Costmap(data, 0.05, 0.0, 0.0)
    # Hugging the wall, so that the plan is a shortest way (else the grid takes the shortcut).
    if legs == "straight":
        corners = ((1.035, 1.035), (1.035, 3.535), (4.035, 3.535), (4.035, 1.035))
    else:
        corners = ((1.035, 1.035), (2.485, 3.535), (2.585, 3.535), (4.035, 1.035))
    plan = densify_plan(polyline(*corners), cm.resolution)
    grid, _ = along_plan_goal_grid(cm, plan)
    mx, my, want = along_plan_seeds(cm, plan)
    cell_min: dict[tuple[int, int], float] = {}
    for c, v in zip(zip(my.tolist(), mx.tolist(), strict=True), want.tolist(), strict=True):
        cell_min[c] = min(v, cell_min.get(c, math.inf))
    on_plan = grid[my, mx]
    to_go = np.array([cell_min[c] for c in zip(my.tolist(), mx.tolist(), strict=True)])
    # Lengths along the plan are not whole cells: a neighbour may be up to a cell cheaper.
    assert np.all((on_plan <= to_go + 1e-9) & (on_plan >= to_go - 1.0))
    moved = np.flatnonzero((np.diff(mx) != 0) | (np.diff(my) != 0))
    assert np.all(np.diff(on_plan)[moved] < 0)  # strictly decreasing along the plan
    goal = [int(my[-1]), int(mx[-1])]
    if legs == "straight":
        assert pockets(grid) == [goal]
    else:
        # Lengths are Euclidean, steps 4-connected: where the plan steps diagonally its cell is
        # a shallow (under one cell) pocket; off the plan, and in front of the wall, none.
        plan_cells = {(int(a), int(b)) for a, b in zip(my, mx, strict=True)}
        found = pockets(grid)
        assert goal in found
        assert all((a, b) in plan_cells for a, b in found)
    # The original's grid counts unit steps from the local goal alone: on diagonal legs the
    # plan costs more there than its length, so the plan is no valley to follow.
    single, _ = goal_distance_grid(cm, plan)
    start = (int(my[0]), int(mx[0]))
    if legs == "straight":
        assert single[start] == pytest.approx(grid[start], abs=1.0)
    else:
        assert grid[start] == pytest.approx(want[0], abs=1.0)
        assert single[start] > grid[start] + 30.0
