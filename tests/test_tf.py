import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from dwatune.errors import TransformError
from dwatune.recording.tf import Edge, TfBuffer, TfRows
from tests.reference import se2

S = 1_000_000_000


def edge(parent, child, times, poses, static=False):
    return Edge(parent, child, static, np.asarray(times, np.int64), np.asarray(poses, float))


def tree():
    """map -> odom (moving), odom -> base_link (moving), base_link -> laser (static)."""
    return TfBuffer(
        [
            edge("map", "odom", [0, S, 2 * S], [[0, 0, 0], [1.0, 0.0, 0.2], [1.0, 1.0, 0.4]]),
            edge("odom", "base_link", [0, 2 * S], [[2.0, 0, math.pi / 2], [4.0, 0, math.pi / 2]]),
            edge("base_link", "laser", [0], [[0.3, 0.0, math.pi]], static=True),
        ],
        tolerance_ns=S // 10,
    )


def test_lookup_through_chain_matches_matrices():
    tf = tree()
    t = S // 2  # halfway on both moving edges' first segments
    map_odom = se2.matrix(0.5, 0.0, 0.1)
    odom_base = se2.matrix(2.5, 0.0, math.pi / 2)
    base_laser = se2.matrix(0.3, 0.0, math.pi)
    want = se2.pose(map_odom @ odom_base @ base_laser)
    got = tf.lookup("map", "laser", t)
    assert np.allclose(got[:2], want[:2])
    assert se2.angle_diff(got[2], want[2]) < 1e-12
    # the other direction is the inverse, across the common ancestor
    back = tf.lookup("laser", "map", t)
    assert np.allclose(se2.matrix(*back) @ se2.matrix(*got), np.eye(3), atol=1e-12)


def test_lookup_between_siblings_uses_common_ancestor():
    tf = TfBuffer(
        [
            edge("base_link", "front", [0], [[0.5, 0, 0]], static=True),
            edge("base_link", "rear", [0], [[-0.5, 0, math.pi]], static=True),
        ]
    )
    got = tf.lookup("front", "rear", 123)
    assert np.allclose(got, [-1.0, 0.0, -math.pi]) or np.allclose(got, [-1.0, 0.0, math.pi])


def test_tolerance_allows_small_extrapolation_only():
    tf = tree()
    end = tf.lookup("map", "odom", 2 * S + S // 20)
    assert np.allclose(end, [1.0, 1.0, 0.4])
    with pytest.raises(TransformError, match=r"'odom'.*'map'.*known only from 0.000 to 2.000"):
        tf.lookup("odom", "map", 3 * S)
    with pytest.raises(TransformError, match="known only"):
        tf.lookup("map", "odom", -S)


def test_unconnected_frames_name_both():
    tf = tree()
    with pytest.raises(TransformError, match=r"from 'camera' to 'odom'.*not connected"):
        tf.lookup("odom", "camera", 0)


def test_static_default_fills_missing_frame_only():
    tf = tree().with_defaults(
        {("base_link", "camera"): (0.1, 0.2, 0.0), ("base_link", "laser"): (9.0, 9.0, 0.0)}
    )
    cam = tf.lookup("base_link", "camera", 5 * S)
    assert np.allclose(cam, [0.1, 0.2, 0.0])
    laser = tf.lookup("base_link", "laser", 0)
    assert np.allclose(laser[:2], [0.3, 0.0])  # recorded transform wins over the default


def rows(times, parent, child, poses, static=False):
    """One block of rows from frame names."""
    frames = tuple(dict.fromkeys([*parent, *child]))
    code = {f: i for i, f in enumerate(frames)}
    return TfRows(
        frames,
        np.asarray(times, np.int64),
        np.asarray([code[f] for f in parent], np.int32),
        np.asarray([code[f] for f in child], np.int32),
        np.asarray(poses, float).reshape(-1, 3),
        static,
    )


def test_from_rows_keeps_most_frequent_parent_and_sorts():
    times = np.array([3, 1, 2, 5], np.int64) * S
    block = rows(
        times,
        ["odom", "odom", "odom", "other"],
        ["base", "base", "base", "base"],
        [[3, 0, 0], [1, 0, 0], [2, 0, 0], [9, 9, 9]],
    )
    buf = TfBuffer.from_rows([block])
    assert buf.parents == {"base": "odom"}
    assert np.allclose(buf.lookup("odom", "base", int(1.5 * S))[:2], [1.5, 0])


@settings(max_examples=50)
@given(
    st.lists(
        st.tuples(st.floats(-5, 5), st.floats(-5, 5), st.floats(-3, 3)), min_size=2, max_size=6
    ),
    st.floats(0, 1),
)
def test_interpolation_matches_reference(samples, frac):
    times = np.arange(len(samples), dtype=np.int64) * S
    tf = TfBuffer([edge("a", "b", times, samples)])
    t = int(frac * times[-1])
    i = min(int(t // S), len(samples) - 2)
    want = se2.interpolate(samples[i], samples[i + 1], (t - i * S) / S)
    got = tf.lookup("a", "b", t)
    assert np.allclose(got[:2], want[:2], atol=1e-9)
    assert se2.angle_diff(got[2], want[2]) < 1e-9


@settings(max_examples=60, deadline=None)
@given(st.lists(st.integers(-S, 3 * S), min_size=1, max_size=40))
def test_lookup_many_matches_scalar_lookup(times):
    tf = tree()
    t = np.asarray(times, np.int64)
    for target, source in (("map", "laser"), ("laser", "odom"), ("base_link", "map")):
        poses, ok = tf.lookup_many(target, source, t)
        for i, ti in enumerate(times):
            try:
                want = tf.lookup(target, source, ti)
            except TransformError:
                assert not ok[i]
                continue
            assert ok[i]
            assert np.allclose(poses[i, :2], want[:2], atol=1e-9)
            assert se2.angle_diff(poses[i, 2], want[2]) < 1e-9


def test_transform_on_both_tf_and_tf_static_stays_static():
    dynamic = rows([0, S, 2 * S], ["base_link"] * 3, ["laser"] * 3, [[0.3, 0, 0]] * 3)
    static = rows([0], ["base_link"], ["laser"], [[0.3, 0, 0]], static=True)
    buf = TfBuffer.from_rows([dynamic, static])
    assert buf.edges[0].static
    assert np.allclose(buf.lookup("base_link", "laser", 100 * S), [0.3, 0, 0])
