import math

import numpy as np
from hypothesis import given
from hypothesis import strategies as st

from dwatune.geometry import (
    compose,
    interpolate_pose,
    inverse,
    transform_points,
    wrap_angle,
    yaw_from_quaternion,
)
from tests.reference import se2

coord = st.floats(-50, 50, allow_nan=False)
angle = st.floats(-10, 10, allow_nan=False)
poses = st.tuples(coord, coord, angle)


@given(poses, poses)
def test_compose_matches_matrix_product(a, b):
    got = compose(a, b)
    want = se2.pose(se2.matrix(*a) @ se2.matrix(*b))
    assert np.allclose(got[:2], want[:2], atol=1e-9)
    assert se2.angle_diff(got[2], want[2]) < 1e-9


@given(poses)
def test_inverse_undoes_compose(a):
    ident = compose(a, inverse(a))
    assert np.allclose(ident[:2], 0.0, atol=1e-9)
    assert se2.angle_diff(ident[2], 0.0) < 1e-9


@given(poses, coord, coord)
def test_transform_points_matches_matrix(a, px, py):
    got = transform_points(a, [[px, py]])[0]
    want = se2.matrix(*a) @ np.array([px, py, 1.0])
    assert np.allclose(got, want[:2], atol=1e-9)


@given(st.floats(-100, 100, allow_nan=False))
def test_wrap_angle_range_and_equivalence(a):
    w = float(wrap_angle(a))
    assert -math.pi <= w < math.pi
    assert se2.angle_diff(w, a) < 1e-9


@given(angle)
def test_yaw_from_quaternion_about_z(yaw):
    got = float(yaw_from_quaternion(0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)))
    assert se2.angle_diff(got, yaw) < 1e-9


@given(poses, poses, st.floats(0, 1))
def test_interpolate_pose_matches_reference(a, b, r):
    got = interpolate_pose(a, b, r)
    want = se2.interpolate(a, b, r)
    assert np.allclose(got[:2], want[:2], atol=1e-9)
    assert se2.angle_diff(got[2], want[2]) < 1e-9


def test_interpolate_crosses_pi_the_short_way():
    mid = interpolate_pose([0, 0, math.pi - 0.1], [0, 0, -math.pi + 0.1], 0.5)
    assert se2.angle_diff(mid[2], math.pi) < 1e-12


wide = st.floats(-1e6, 1e6, allow_nan=False)
any_pose = st.tuples(wide, wide, st.floats(-1e3, 1e3, allow_nan=False))


@given(any_pose, any_pose)
def test_single_pose_path_equals_the_broadcasting_path_bit_for_bit(a, b):
    pa, pb = np.array(a), np.array(b)
    assert np.array_equal(compose(pa, pb), compose(pa[None], pb[None])[0])
    assert np.array_equal(inverse(pa), inverse(pa[None])[0])
    assert compose(pa, pb).shape == inverse(pa).shape == (3,)
