"""navfn's planner object: its reuse of the last plan gives exactly make_plan's plans."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.simulate.navfn import Navfn, NoPathError, make_plan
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
