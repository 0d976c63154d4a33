"""Replay clearance: the kernel against the plain reference, and hand-checked cases."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.ndimage import distance_transform_edt

from dwatune.costmap.clearance import ObstacleDistance, outline_points
from dwatune.footprint import Footprint
from dwatune.types import Costmap
from tests.reference import clearance as ref

SQUARE = Footprint.build([[-0.2, -0.2], [-0.2, 0.2], [0.2, 0.2], [0.2, -0.2]], padding=0.0)


def test_a_wall_ahead_by_hand():
    data = np.zeros((40, 40), dtype=np.uint8)
    data[:, 30] = 254  # cells x in [3.0, 3.1) of a 0.1 m grid from 0
    d = ObstacleDistance(Costmap(data, 0.1, 0.0, 0.0))
    # The square's front edge at x = 2.2 lies in column 22: 8 cells from column 30.
    assert d.along(SQUARE, np.array([[2.0, 2.0, 0.0]])) == pytest.approx(0.8)
    assert d.along(SQUARE, np.array([[2.0, 2.0, 0.0], [2.85, 2.0, 0.0]])) == 0.0
    assert math.isnan(d.along(SQUARE, np.array([[-5.0, -5.0, 0.0]])))
    free = ObstacleDistance(Costmap(np.zeros((5, 5), dtype=np.uint8), 0.1, 0.0, 0.0))
    assert free.along(SQUARE, np.array([[0.25, 0.25, 0.3]])) == math.inf


@pytest.mark.kernels
@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(1, 12))
def test_kernel_matches_reference(seed, n):
    rng = np.random.default_rng(seed)
    data = np.where(rng.random((30, 25)) < 0.05, 254, 0).astype(np.uint8)
    cm = Costmap(data, 0.1, -1.0, -0.5)
    d = ObstacleDistance(cm)
    poses = np.column_stack(
        [rng.uniform(-1.5, 2.0, n), rng.uniform(-1.0, 3.0, n), rng.uniform(-4, 4, n)]
    )
    got = d.along(SQUARE, poses)
    want = ref.along(d.metres, 0.1, -1.0, -0.5, outline_points(SQUARE, 0.025), poses)
    assert got == want or (math.isnan(got) and math.isnan(want))


@pytest.mark.kernels
@settings(max_examples=80, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    shape=st.tuples(st.integers(1, 30), st.integers(1, 30)),
    density=st.sampled_from([0.0, 0.002, 0.02, 0.2, 0.9, 1.0]),
)
def test_distance_grid_is_scipys_exact_transform(seed, shape, density):
    rng = np.random.default_rng(seed)
    data = rng.choice(np.array([0, 100, 253, 255], np.uint8), shape)
    data[rng.random(shape) < density] = 254
    got = ObstacleDistance(Costmap(data, 0.05, 0.0, 0.0)).metres
    if not (data == 254).any():
        assert np.isinf(got).all()
    else:
        want = distance_transform_edt(data != 254) * 0.05
        np.testing.assert_array_equal(got, want)


@pytest.mark.kernels
@settings(max_examples=80, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    shape=st.tuples(st.integers(1, 40), st.integers(1, 40)),
    density=st.sampled_from([0.0, 0.002, 0.02, 0.2, 0.9, 1.0]),
    calls=st.integers(1, 4),
)
def test_band_rows_match_the_whole_transform(seed, shape, density, calls):
    """along() makes only the rows its points meet, kept across calls: every answer is the
    reference's on scipy's whole transform, and metres afterwards is still the whole one."""
    rng = np.random.default_rng(seed)
    data = rng.choice(np.array([0, 100, 253, 255], np.uint8), shape)
    data[rng.random(shape) < density] = 254
    res, ox, oy = 0.05, -0.3, 0.1
    d = ObstacleDistance(Costmap(data, res, ox, oy))
    want_grid = (
        distance_transform_edt(data != 254) * res if (data == 254).any() else np.full(shape, np.inf)
    )
    outline = outline_points(SQUARE, res / 4.0)
    for _ in range(calls):
        n = int(rng.integers(1, 10))
        poses = np.column_stack(
            [
                rng.uniform(ox - 0.3, ox + shape[1] * res + 0.3, n),
                rng.uniform(oy - 0.3, oy + shape[0] * res + 0.3, n),
                rng.uniform(-4, 4, n),
            ]
        )
        got = d.along(SQUARE, poses)
        want = ref.along(want_grid, res, ox, oy, outline, poses)
        assert got == want or (math.isnan(got) and math.isnan(want))
    np.testing.assert_array_equal(d.metres, want_grid)
