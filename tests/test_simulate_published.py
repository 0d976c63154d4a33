"""The simulator's decoded messages: its one-time tf walks and yaw decoding against the tf
buffer and the per-pose decoding they stand for, bit for bit."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.errors import TransformError
from dwatune.simulate.config import LaserSpec
from dwatune.simulate.record import MAP, Published, decoded_poses, decoded_yaw

# Angles where the wraps and the quaternion round trip are delicate, and plain ones.
YAWS = st.one_of(
    st.sampled_from([0.0, -0.0, math.pi, -math.pi, math.pi / 2, 3.0, -3.0, 1e-17, -1e-17]),
    st.floats(-7.0, 7.0, allow_nan=False),
)
COORDS = st.one_of(st.sampled_from([0.0, -0.0]), st.floats(-50.0, 50.0, allow_nan=False))
POSES = st.tuples(COORDS, COORDS, YAWS)


def _bits(a: np.ndarray) -> bytes:
    return np.ascontiguousarray(a, dtype=np.float64).tobytes()


@settings(max_examples=150, deadline=None)
@given(
    mount=POSES,
    events=st.lists(
        st.tuples(st.integers(1, 120_000_000), st.booleans(), POSES), min_size=1, max_size=6
    ),
    asks=st.lists(st.integers(-300_000_000, 500_000_000), min_size=1, max_size=5),
)
def test_lookups_are_the_tf_buffers(mount, events, asks) -> None:
    pub = Published(LaserSpec(pose=mount))
    static = next(e for e in pub.tf().edges if e.static)
    assert _bits(static.poses[0]) == _bits(decoded_poses(mount)[0])
    t = 1_000_000_000
    for gap, correction, pose in events:
        t += gap
        if correction:
            pub.map_to_odom(t, np.array(pose))
        else:
            pub.odometry(t, np.array(pose), np.zeros(3))
            assert _bits(pub.odom_pose) == _bits(decoded_poses(pose)[0])
        for ask in asks:
            for source in (MAP, pub.laser.frame_id):
                try:
                    want = pub.tf().lookup("odom", source, t + ask)
                except TransformError as err:
                    with pytest.raises(TransformError, match=str(err)[:40]):
                        pub.lookup(source, t + ask)
                    continue
                assert _bits(pub.lookup(source, t + ask)) == _bits(want)


@settings(max_examples=150, deadline=None)
@given(poses=st.lists(POSES, min_size=1, max_size=12), repeat=st.integers(1, 4))
def test_decoding_many_yaws_once_each_is_decoding_each(poses, repeat) -> None:
    p = np.array(poses * repeat, dtype=np.float64)
    each = np.array([decoded_poses(q)[0] for q in p])
    assert _bits(decoded_poses(p)) == _bits(each)
    assert _bits(decoded_yaw(p[:, 2])) == _bits(each[:, 2])
