"""navfn's planner object: its reuse of the last plan gives exactly make_plan's plans."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.simulate.navfn import Navfn, NoPathError, make_plan, navfn_costs
from dwatune.types import Costmap


def _world(seed: int) -> Costmap:
    rng = np.random.default_rng(seed)
    data = rng.choice([0, 0, 0, 0, 30, 120, 253, 254], size=(24, 30)).astype(np.uint8)
    return Costmap(data, 0.1, -1.0, 0.5, "map")


def _plan_or_error(fn, *args) -> np.ndarray | str:  # type: ignore[no-untyped-def]
    try:
        return np.asarray(fn(*args))
    except NoPathError as err:
        return str(err)


@settings(max_examples=60, deadline=None)
@given(
    st.integers(0, 2**32 - 1),
    st.lists(
        st.tuples(st.floats(-0.9, 1.9), st.floats(0.6, 2.8), st.floats(-0.9, 1.9)),
        min_size=1,
        max_size=8,
    ),
)
def test_navfn_plans_equal_make_plan(seed: int, moves: list[tuple[float, float, float]]) -> None:
    costmap = _world(seed)
    navfn = Navfn(costmap)
    goal = np.array([1.7, 2.6, 0.4])
    for x, y, gx in moves:
        # Small moves as well as jumps: the same cell again, a neighbour, anywhere.
        for start in (np.array([x, y, 0.0]), np.array([x + 0.01, y, 0.3])):
            g = np.array([gx, goal[1], goal[2]])
            want = _plan_or_error(make_plan, costmap, start, g)
            got = _plan_or_error(navfn.plan, start, g)
            if isinstance(want, str):
                assert got == want
            else:
                assert isinstance(got, np.ndarray)
                assert np.array_equal(got, want)


def test_navfn_off_the_costmap_names_the_pose_shown() -> None:
    navfn = Navfn(_world(1))
    shown = (np.array([5.0, 6.0, 0.0]), np.array([7.0, 8.0, 0.0]))
    with pytest.raises(NoPathError, match=r"the start \(5, 6\) is off the global costmap"):
        navfn.plan(np.array([-3.0, 0.0, 0.0]), np.array([1.0, 1.0, 0.0]), shown)


def _reference_costs(costs: np.ndarray, allow_unknown: bool) -> np.ndarray:
    """navfn's setCostmap cell by cell, then the outer ring of setupNavFn."""
    out = np.empty_like(costs)
    for idx, v in np.ndenumerate(costs):
        if v < 253:
            out[idx] = min(50 + 3 * int(v), 253)
        elif v == 255 and allow_unknown:
            out[idx] = 253
        else:
            out[idx] = 254
    out[0, :] = out[-1, :] = out[:, 0] = out[:, -1] = 254
    return out


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.booleans())
def test_navfn_costs_match_the_cell_by_cell_reference(seed: int, allow_unknown: bool) -> None:
    rng = np.random.default_rng(seed)
    shape = (int(rng.integers(3, 20)), int(rng.integers(3, 20)))
    costs = rng.integers(0, 256, size=shape).astype(np.uint8)
    np.testing.assert_array_equal(
        navfn_costs(costs, allow_unknown), _reference_costs(costs, allow_unknown)
    )
