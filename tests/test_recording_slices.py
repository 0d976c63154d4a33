"""Reading a recording a slice of receive time at a time gives what one read of it gives."""

import logging
import math

import numpy as np
import pytest

import dwatune.recording.load as load
from dwatune.recording import open_recording
from dwatune.recording.streams import TfStream
from dwatune.recording.writer import RecordingWriter
from tests.scenario import SUFFIX

S = 1_000_000_000
T0 = 100 * S
LASER_FIRST, LASER_LATER = (0.2, 0.0, math.pi), (0.25, 0.0, math.pi)


def _write(path, fmt, seconds=20):
    """20 s of a robot whose tf changes over time: ``/map`` with ROS 1's slash for the first
    5 s, a camera frame only from 12 to 13 s (and once under a second parent), the laser on
    /tf_static twice (moved at 15 s) and also on /tf."""
    with RecordingWriter(path, fmt) as w:
        w.tf("/tf_static", T0, [(T0, "base_link", "laser", LASER_FIRST)])
        for k in range(seconds * 10):
            t = T0 + k * S // 10
            s = k / 10
            w.odometry("/odom", t + 1000, stamp_ns=t, frame_id="odom", child_frame_id="base_link",
                       pose=(0.1 * s, 0.0, 0.01 * s), twist=(0.1, 0.0, 0.01))  # fmt: skip
            transforms = [(t, "/map" if s < 5 else "map", "odom", (0.01 * s, 0.0, 0.0))]
            if 12 <= s < 13:
                transforms.append((t, "base_link", "camera", (0.1, 0.0, 0.0)))
            if k % 10 == 5:
                transforms.append((t, "base_link", "laser", (9.0, 9.0, 0.0)))
            w.tf("/tf", t + 2000, transforms)
            if s == 14:
                w.tf("/tf", t + 3000, [(t, "odom", "camera", (0.0, 0.0, 0.0))])
            if s == 15:
                w.tf("/tf_static", t + 3000, [(t, "base_link", "laser", LASER_LATER)])
            w.twist("/cmd_vel", t + 4000, (0.1, 0.0, 0.01 * (k % 7)))
            if k % 2 == 0:
                w.laser_scan("/scan", t + 5000, stamp_ns=t, frame_id="laser", angle_min=-1.0,
                             angle_increment=0.5, range_min=0.1, range_max=10.0,
                             ranges=np.full(5, 2.0 + 0.01 * k))  # fmt: skip
            if k % 10 == 0:
                poses = [(0.1 * s + d, 0.0, 0.0) for d in (0.0, 0.5, 1.0)]
                w.path("/plan", t + 6000, stamp_ns=t, frame_id="map", poses=poses)
    return path


def _open(path, monkeypatch, slice_s):
    monkeypatch.setattr(load, "_SLICE_NS", round(slice_s * S))
    return open_recording([path])


def _same_stream(a, b):
    for name in a.__dataclass_fields__:
        x, y = getattr(a, name), getattr(b, name)
        if isinstance(x, np.ndarray):
            assert x.dtype == y.dtype, name
            assert np.array_equal(x, y), name
        elif isinstance(x, tuple) and x and isinstance(x[0], np.ndarray):
            assert len(x) == len(y), name
            assert all(np.array_equal(u, v) for u, v in zip(x, y, strict=True)), name
        else:
            assert x == y, name


@pytest.mark.parametrize("fmt", ["mcap", "ros1"])
def test_slices_read_as_one(tmp_path, monkeypatch, caplog, fmt):
    path = _write(tmp_path / f"changing{SUFFIX[fmt]}", fmt)
    caplog.set_level(logging.WARNING, logger="dwatune.recording.tf")
    whole = _open(path, monkeypatch, 1e6)
    assert caplog.messages == ["tf: frame camera also has parent odom; keeping base_link"]
    caplog.clear()
    sliced = _open(path, monkeypatch, 3.0)  # 7 slices: the camera is in one of them only
    assert caplog.messages == ["tf: frame camera also has parent odom; keeping base_link"]
    _same_stream(whole.clock, sliced.clock)
    for a, b in [(whole.odom, sliced.odom), (whole.cmd, sliced.cmd), (whole.plan, sliced.plan),
                 *zip(whole.scans, sliced.scans, strict=True)]:  # fmt: skip
        assert np.array_equal(a.t, b.t)
        _same_stream(a.stream, b.stream)
    # most rows first: tf's map -> odom before the odometry's odom -> base_link (200 rows each)
    assert [(e.parent, e.child, e.static) for e in sliced.tf.edges] == [
        ("map", "odom", False), ("odom", "base_link", False), ("base_link", "laser", True),
        ("base_link", "camera", False),
    ]  # fmt: skip
    for a, b in zip(whole.tf.edges, sliced.tf.edges, strict=True):
        assert (a.parent, a.child, a.static) == (b.parent, b.child, b.static)
        assert np.array_equal(a.times, b.times)
        assert np.array_equal(a.poses, b.poses)
    camera = next(e for e in sliced.tf.edges if e.child == "camera")
    assert camera.times.tolist() == [T0 + k * S // 10 for k in range(120, 130)]
    laser = sliced.tf.lookup("base_link", "laser", T0)  # the latest static value at all times
    assert laser[:2] == pytest.approx(LASER_LATER[:2])
    frames = list(whole.ticks(10.0))
    assert len(frames) == len(list(sliced.ticks(10.0))) > 100
    for a, b in zip(frames, sliced.ticks(10.0), strict=True):
        assert np.array_equal(a.pose, b.pose)
        assert np.array_equal(a.plan.poses, b.plan.poses)
        assert np.array_equal(a.scans[0].points, b.scans[0].points)


def _tf_part(frames, parent, child, first_receive):
    n = len(parent)
    return TfStream(
        False,
        np.arange(first_receive, first_receive + n, dtype=np.int64),
        np.zeros(n, np.int64),
        tuple(frames),
        np.asarray(parent, np.int32),
        np.asarray(child, np.int32),
        np.arange(3 * n, dtype=float).reshape(n, 3),
    )


def test_concat_merges_the_frame_tables_of_the_parts():
    parts = [
        _tf_part(["map", "odom"], [0, 0], [1, 1], 0),
        _tf_part(["odom", "base_link", "map"], [0, 2], [1, 0], 2),
        _tf_part(["x"], [], [], 4),
        _tf_part(["camera", "base_link"], [1], [0], 4),
    ]
    names = [
        [(p.frames[a], p.frames[b]) for a, b in zip(p.parent, p.child, strict=True)] for p in parts
    ]
    poses = np.concatenate([p.pose for p in parts])
    joined = load._concat(parts)
    assert parts == []  # let go of, part by part
    assert joined.frames == ("map", "odom", "base_link", "x", "camera")
    codes = zip(joined.parent, joined.child, strict=True)
    got = [(joined.frames[a], joined.frames[b]) for a, b in codes]
    assert got == [pair for part in names for pair in part]
    assert joined.parent.dtype == joined.child.dtype == np.int32
    assert joined.receive.tolist() == [0, 1, 2, 3, 4]
    assert np.array_equal(joined.pose, poses)


def test_tf_stream_checks_its_codes():
    with pytest.raises(ValueError, match="indices into the 1 frames"):
        _tf_part(["map"], [0], [1], 0)
    with pytest.raises(ValueError, match="must hold 2 transforms"):
        TfStream(False, np.zeros(2, np.int64), np.zeros(2, np.int64), ("a",),
                 np.zeros(1, np.int32), np.zeros(2, np.int32), np.zeros((2, 3)))  # fmt: skip
