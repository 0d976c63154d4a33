import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.planners.shared.plan import prune_plan, transform_plan
from dwatune.types import Costmap
from tests.reference import plan as ref


def _costmap(size: int = 40, res: float = 0.05) -> Costmap:
    return Costmap(np.zeros((size, size), dtype=np.uint8), res, -1.0, -1.0)


def _line(xs: list[float]) -> np.ndarray:
    return np.array([[x, 0.0, 0.0] for x in xs])


def test_window_starts_within_radius_and_keeps_first_point_beyond() -> None:
    cm = _costmap()  # 2 m wide: R = 1 m
    plan = _line([-3.0, -2.0, -0.5, 0.0, 0.5, 1.0, 1.5, 2.0, 3.0])
    out = transform_plan(plan, np.zeros(3), cm)
    assert out[:, 0].tolist() == [-0.5, 0.0, 0.5, 1.0, 1.5]


def test_window_radius_uses_larger_side() -> None:
    cm = Costmap(np.zeros((20, 60), dtype=np.uint8), 0.05, 0.0, 0.0)  # 3 m x 1 m: R = 1.5
    out = transform_plan(_line([1.4, 1.6, 1.7]), np.zeros(3), cm)
    assert out[:, 0].tolist() == [1.4, 1.6]


def test_window_empty_when_no_point_near() -> None:
    out = transform_plan(_line([5.0, 6.0]), np.zeros(3), _costmap())
    assert out.shape == (0, 3)


def test_window_to_the_end() -> None:
    out = transform_plan(_line([0.0, 0.2]), np.zeros(3), _costmap())
    assert out.shape == (2, 3)


def test_prune_strictly_below_one_metre() -> None:
    plan = _line([-2.0, -1.0, -0.99, 0.5])
    assert prune_plan(plan, np.zeros(3))[:, 0].tolist() == [-0.99, 0.5]


def test_prune_everything_far() -> None:
    assert prune_plan(_line([3.0, 4.0]), np.zeros(3)).shape == (0, 3)


@pytest.mark.kernels
@settings(max_examples=200, deadline=None)
@given(
    st.lists(
        st.tuples(
            st.floats(-3.0, 3.0) | st.just(math.nan), st.floats(-3.0, 3.0), st.floats(-4.0, 4.0)
        ),
        max_size=30,
    ),
    st.floats(-2.0, 2.0),
    st.floats(-2.0, 2.0),
    st.sampled_from([(40, 0.05), (10, 0.1), (7, 0.3)]),
)
def test_window_kernel_matches_the_numpy_reference(points, px, py, grid) -> None:
    plan = np.array(points, dtype=np.float64).reshape(-1, 3)
    pose = np.array([px, py, 0.3])
    cm = _costmap(*grid)
    np.testing.assert_array_equal(
        transform_plan(plan, pose, cm), ref.transform_plan(plan, pose, cm)
    )
