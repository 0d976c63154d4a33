"""The fast decoders against rosbags, the reference: same numbers and strings, or None.

Messages are generated with hypothesis, serialized by rosbags in ROS 2 CDR and ROS 1, and
decoded both ways. Malformed bytes (prefixes, corrupted length fields, other encapsulations,
random bytes) must give None or a result, never an exception.
"""

from __future__ import annotations

import string
import struct
from collections.abc import Callable
from typing import Any

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from dwatune.recording.fastdecode import (
    FAST_DECODERS,
    STANDARD_DIGESTS,
    decode_laser_scan,
    decode_odometry,
    decode_path,
    decode_tf,
)

ROS2 = get_typestore(Stores.ROS2_HUMBLE)
ROS1 = get_typestore(Stores.ROS1_NOETIC)
ROS1.register(
    get_types_from_msg("geometry_msgs/TransformStamped[] transforms", "tf2_msgs/msg/TFMessage")
)
ODOM, SCAN, PATH, TF = (
    "nav_msgs/msg/Odometry",
    "sensor_msgs/msg/LaserScan",
    "nav_msgs/msg/Path",
    "tf2_msgs/msg/TFMessage",
)
SETTINGS = settings(max_examples=100, deadline=None, suppress_health_check=[HealthCheck.too_slow])
ENCODINGS = pytest.mark.parametrize("ros1", [False, True], ids=["cdr", "ros1"])

frames = st.text(max_size=12)  # includes '' and non-ASCII characters
nanosecs = st.integers(0, 999_999_999)
# rosbags serializes a ROS 1 Time's secs as int32, so it cannot produce secs >= 2**31.
stamps_cdr = st.tuples(st.integers(-(2**31), 2**31 - 1), nanosecs)
stamps_ros1 = st.tuples(st.integers(0, 2**31 - 1), nanosecs)
doubles = st.floats(allow_nan=False, allow_infinity=False)
floats32 = st.floats(allow_nan=False, allow_infinity=False, width=32)
ranges32 = st.lists(st.floats(width=32), max_size=200)  # incl. inf and nan


def _store(ros1: bool) -> Any:
    return ROS1 if ros1 else ROS2


def _serialize(msg: object, typename: str, ros1: bool) -> bytes:
    store = _store(ros1)
    raw = store.serialize_ros1(msg, typename) if ros1 else store.serialize_cdr(msg, typename)
    return bytes(raw)


def _deserialize(raw: bytes, typename: str, ros1: bool) -> Any:
    store = _store(ros1)
    return store.deserialize_ros1(raw, typename) if ros1 else store.deserialize_cdr(raw, typename)


def _header(ros1: bool, stamp: tuple[int, int], frame: str) -> Any:
    types = _store(ros1).types
    time = types["builtin_interfaces/msg/Time"](sec=stamp[0], nanosec=stamp[1])
    if ros1:
        return types["std_msgs/msg/Header"](seq=7, stamp=time, frame_id=frame)
    return types["std_msgs/msg/Header"](stamp=time, frame_id=frame)


def _pose(ros1: bool, v: list[float]) -> Any:
    types = _store(ros1).types
    return types["geometry_msgs/msg/Pose"](
        position=types["geometry_msgs/msg/Point"](x=v[0], y=v[1], z=v[2]),
        orientation=types["geometry_msgs/msg/Quaternion"](x=v[3], y=v[4], z=v[5], w=v[6]),
    )


def _ns(stamp: Any) -> int:
    return int(stamp.sec) * 1_000_000_000 + int(stamp.nanosec)


def _bits(value: float) -> bytes:
    """Exact comparison of floats: distinguishes -0.0 from 0.0."""
    return struct.pack("<d", value)


def _same_array(got: Any, expected: Any, dtype: type) -> None:
    expected = np.asarray(expected, dtype=dtype)
    assert isinstance(got, np.ndarray)
    assert got.dtype == expected.dtype
    assert got.shape == expected.shape
    assert got.tobytes() == expected.tobytes()  # bitwise: -0.0, inf and nan included


def _xyq(p: Any, q: Any) -> list[float]:
    return [p.x, p.y, q.x, q.y, q.z, q.w]


# --- messages, built with rosbags' classes ---------------------------------------------------


def _odometry(
    ros1: bool, stamp: tuple[int, int], frame: str, child: str, v: list[float], cov: Any
) -> bytes:
    """Odometry of pose ``v[:7]`` (point, quaternion) and twist ``v[7:13]`` (linear, angular)."""
    types = _store(ros1).types
    vec3 = types["geometry_msgs/msg/Vector3"]
    msg = types[ODOM](
        header=_header(ros1, stamp, frame),
        child_frame_id=child,
        pose=types["geometry_msgs/msg/PoseWithCovariance"](pose=_pose(ros1, v[:7]), covariance=cov),
        twist=types["geometry_msgs/msg/TwistWithCovariance"](
            twist=types["geometry_msgs/msg/Twist"](
                linear=vec3(x=v[7], y=v[8], z=v[9]), angular=vec3(x=v[10], y=v[11], z=v[12])
            ),
            covariance=cov,
        ),
    )
    return _serialize(msg, ODOM, ros1)


def _scan(
    ros1: bool, stamp: tuple[int, int], frame: str, f: list[float], ranges: Any, intensities: Any
) -> bytes:
    """LaserScan with scalar fields ``f`` in declaration order."""
    msg = _store(ros1).types[SCAN](
        header=_header(ros1, stamp, frame),
        angle_min=f[0],
        angle_max=f[1],
        angle_increment=f[2],
        time_increment=f[3],
        scan_time=f[4],
        range_min=f[5],
        range_max=f[6],
        ranges=np.asarray(ranges, dtype=np.float32),
        intensities=np.asarray(intensities, dtype=np.float32),
    )
    return _serialize(msg, SCAN, ros1)


def _path(ros1: bool, stamp: tuple[int, int], frame: str, poses: list[Any]) -> bytes:
    """Path of ``poses`` given as (stamp, frame_id, 7 numbers)."""
    types = _store(ros1).types
    stamped = [
        types["geometry_msgs/msg/PoseStamped"](header=_header(ros1, *p[:2]), pose=_pose(ros1, p[2]))
        for p in poses
    ]
    return _serialize(types[PATH](header=_header(ros1, stamp, frame), poses=stamped), PATH, ros1)


def _tf(ros1: bool, transforms: list[Any]) -> bytes:
    """TFMessage of ``transforms`` given as (stamp, frame_id, child_frame_id, 7 numbers)."""
    types = _store(ros1).types
    msgs = []
    for stamp, frame, child, v in transforms:
        transform = types["geometry_msgs/msg/Transform"](
            translation=types["geometry_msgs/msg/Vector3"](x=v[0], y=v[1], z=v[2]),
            rotation=types["geometry_msgs/msg/Quaternion"](x=v[3], y=v[4], z=v[5], w=v[6]),
        )
        msgs.append(
            types["geometry_msgs/msg/TransformStamped"](
                header=_header(ros1, stamp, frame), child_frame_id=child, transform=transform
            )
        )
    return _serialize(types[TF](transforms=msgs), TF, ros1)


def _example(typename: str, ros1: bool) -> bytes:
    """A small message of ``typename`` with non-empty strings and sequences."""
    stamp, v = (12, 5), [float(i) for i in range(13)]
    if typename == ODOM:
        return _odometry(ros1, stamp, "map", "base_link", v, np.zeros(36))
    if typename == SCAN:
        return _scan(ros1, stamp, "map", v[:7], [1, 2, 3], [4, 5, 6])
    if typename == PATH:
        return _path(ros1, stamp, "map", [(stamp, "map", v[:7]), (stamp, "map", v[6:])])
    return _tf(ros1, [(stamp, "map", "odom", v[:7]), (stamp, "odom", "base", v[6:])])


# --- hypothesis strategies of serialized messages -------------------------------------------

numbers7 = st.lists(doubles, min_size=7, max_size=7)


def _stamps(ros1: bool) -> st.SearchStrategy[tuple[int, int]]:
    return stamps_ros1 if ros1 else stamps_cdr


@st.composite
def odometries(draw: st.DrawFn, ros1: bool) -> bytes:
    v = draw(st.lists(doubles, min_size=13, max_size=13))
    cov = np.array(draw(st.lists(doubles, min_size=36, max_size=36)))
    return _odometry(ros1, draw(_stamps(ros1)), draw(frames), draw(frames), v, cov)


@st.composite
def scans(draw: st.DrawFn, ros1: bool) -> bytes:
    f = draw(st.lists(floats32, min_size=7, max_size=7))
    stamp, frame = draw(_stamps(ros1)), draw(frames)
    return _scan(ros1, stamp, frame, f, draw(ranges32), draw(ranges32))


@st.composite
def pose_frames(draw: st.DrawFn, count: int) -> list[str]:
    """Frame ids of ``count`` poses: one shared, same byte length, or unrelated."""
    kind = draw(st.sampled_from(["shared", "same_length", "any"]))
    if kind == "shared":
        return [draw(frames)] * count
    if kind == "same_length":
        size = draw(st.integers(0, 10))
        ascii_ids = st.text(string.ascii_letters + "/_", min_size=size, max_size=size)
        return draw(st.lists(ascii_ids, min_size=count, max_size=count))
    return draw(st.lists(frames, min_size=count, max_size=count))


@st.composite
def paths(draw: st.DrawFn, ros1: bool) -> bytes:
    ids = draw(pose_frames(draw(st.integers(0, 50))))
    poses = [(draw(_stamps(ros1)), frame_id, draw(numbers7)) for frame_id in ids]
    return _path(ros1, draw(_stamps(ros1)), draw(frames), poses)


@st.composite
def tf_messages(draw: st.DrawFn, ros1: bool) -> bytes:
    count = draw(st.integers(0, 5))
    transforms = [
        (draw(_stamps(ros1)), draw(frames), draw(frames), draw(numbers7)) for _ in range(count)
    ]
    return _tf(ros1, transforms)


BUILDERS: dict[str, Callable[[bool], st.SearchStrategy[bytes]]] = {
    ODOM: odometries,
    SCAN: scans,
    PATH: paths,
    TF: tf_messages,
}


# --- agreement with rosbags -----------------------------------------------------------------


@ENCODINGS
@SETTINGS
@given(data=st.data())
def test_odometry_matches_rosbags(ros1: bool, data: st.DataObject) -> None:
    raw = data.draw(odometries(ros1))
    ref = _deserialize(raw, ODOM, ros1)
    got = decode_odometry(raw, ros1)
    assert got is not None
    stamp, frame, child, pose, twist = got
    assert stamp == _ns(ref.header.stamp)
    assert (frame, child) == (ref.header.frame_id, ref.child_frame_id)
    _same_array(
        np.asarray(pose), _xyq(ref.pose.pose.position, ref.pose.pose.orientation), np.float64
    )
    t = ref.twist.twist
    _same_array(np.asarray(twist), [t.linear.x, t.linear.y, t.angular.z], np.float64)


@ENCODINGS
@SETTINGS
@given(data=st.data())
def test_laser_scan_matches_rosbags(ros1: bool, data: st.DataObject) -> None:
    raw = data.draw(scans(ros1))
    ref = _deserialize(raw, SCAN, ros1)
    got = decode_laser_scan(raw, ros1)
    assert got is not None
    stamp, frame, angle_min, angle_inc, range_min, range_max, ranges = got
    assert (stamp, frame) == (_ns(ref.header.stamp), ref.header.frame_id)
    expected = [ref.angle_min, ref.angle_increment, ref.range_min, ref.range_max]
    assert [_bits(x) for x in (angle_min, angle_inc, range_min, range_max)] == [
        _bits(x) for x in expected
    ]
    _same_array(ranges, ref.ranges, np.float32)
    assert np.array_equal(ranges, ref.ranges, equal_nan=True)


@ENCODINGS
@SETTINGS
@given(data=st.data())
def test_path_matches_rosbags(ros1: bool, data: st.DataObject) -> None:
    raw = data.draw(paths(ros1))
    ref = _deserialize(raw, PATH, ros1)
    got = decode_path(raw, ros1)
    assert got is not None
    stamp, frame, first_frame, poses = got
    assert (stamp, frame) == (_ns(ref.header.stamp), ref.header.frame_id)
    assert first_frame == (ref.poses[0].header.frame_id if ref.poses else "")
    expected = [_xyq(p.pose.position, p.pose.orientation) for p in ref.poses]
    _same_array(poses, np.array(expected).reshape(len(ref.poses), 6), np.float64)


@ENCODINGS
@SETTINGS
@given(data=st.data())
def test_tf_matches_rosbags(ros1: bool, data: st.DataObject) -> None:
    raw = data.draw(tf_messages(ros1))
    ref = _deserialize(raw, TF, ros1)
    got = decode_tf(raw, ros1)
    assert got is not None
    stamps, parents, children, transforms = got
    _same_array(stamps, [_ns(t.header.stamp) for t in ref.transforms], np.int64)
    assert parents == [t.header.frame_id for t in ref.transforms]
    assert children == [t.child_frame_id for t in ref.transforms]
    expected = [_xyq(t.transform.translation, t.transform.rotation) for t in ref.transforms]
    _same_array(transforms, np.array(expected).reshape(len(ref.transforms), 6), np.float64)


def test_registry_names_the_four_types() -> None:
    expected = {ODOM: decode_odometry, SCAN: decode_laser_scan, PATH: decode_path, TF: decode_tf}
    assert expected == FAST_DECODERS


@pytest.mark.parametrize("typename", sorted(BUILDERS))
@ENCODINGS
@settings(max_examples=10, deadline=None)
@given(data=st.data())
def test_memoryview_input_decodes_the_same(typename: str, ros1: bool, data: st.DataObject) -> None:
    raw = data.draw(BUILDERS[typename](ros1))
    decode = FAST_DECODERS[typename]
    assert repr(decode(memoryview(raw), ros1)) == repr(decode(raw, ros1))


def test_ros1_secs_are_unsigned() -> None:
    raw = bytearray(_example(ODOM, ros1=True))
    raw[4:8] = b"\xff\xff\xff\xff"  # Header: seq, then secs
    got = decode_odometry(bytes(raw), ros1=True)
    assert got is not None
    assert got[0] == (2**32 - 1) * 1_000_000_000 + 5


# --- malformed bytes ------------------------------------------------------------------------


@pytest.mark.parametrize("typename", sorted(BUILDERS))
@ENCODINGS
def test_example_decodes_and_every_prefix_is_none(typename: str, ros1: bool) -> None:
    raw = _example(typename, ros1)
    decode = FAST_DECODERS[typename]
    assert decode(raw, ros1) is not None
    for size in range(len(raw)):
        assert decode(raw[:size], ros1) is None, size


@pytest.mark.parametrize("typename", sorted(BUILDERS))
@ENCODINGS
def test_frame_id_not_utf8_is_none(typename: str, ros1: bool) -> None:
    raw = _example(typename, ros1)
    assert raw.count(b"map") == (3 if typename == PATH else 1)
    assert FAST_DECODERS[typename](raw.replace(b"map", b"m\xffp", 1), ros1) is None


def test_cdr_string_without_nul_is_none() -> None:
    raw = _example(ODOM, ros1=False)
    assert raw.count(b"map\0") == 1
    assert decode_odometry(raw.replace(b"map\0", b"mapX"), False) is None


@pytest.mark.parametrize("typename", sorted(BUILDERS))
def test_cdr_padding_up_to_three_bytes_is_accepted(typename: str) -> None:
    raw = _example(typename, ros1=False)
    decode = FAST_DECODERS[typename]
    for pad in (1, 2, 3):
        assert repr(decode(raw + bytes(pad), False)) == repr(decode(raw, False))
    assert decode(raw + bytes(4), False) is None
    assert decode(_example(typename, ros1=True) + b"\0", True) is None


@pytest.mark.parametrize("typename", sorted(BUILDERS))
def test_other_cdr_encapsulations_are_none(typename: str) -> None:
    raw = _example(typename, ros1=False)
    decode = FAST_DECODERS[typename]
    store_msg = ROS2.deserialize_cdr(raw, typename)
    big_endian = bytes(ROS2.serialize_cdr(store_msg, typename, little_endian=False))
    assert big_endian[:2] == b"\x00\x00"
    assert decode(big_endian, False) is None
    assert decode(b"\x00\x03" + raw[2:], False) is None  # PL_CDR_LE
    assert decode(b"", False) is None


def _u32_fields(typename: str, ros1: bool) -> dict[int, int]:
    """Offset -> value of the length and count fields in ``_example``'s bytes."""
    base = 0 if ros1 else 4
    frame_len_at = base + (12 if ros1 else 8)  # in a Header
    map_len = 3 if ros1 else 4  # "map", NUL-terminated in CDR
    if typename == TF:
        return {base: 2, frame_len_at + 4: map_len}  # count, first frame_id length
    after = frame_len_at + 4 + map_len  # 4-aligned in CDR too
    if typename == SCAN:
        ranges_at = after + 7 * 4
        return {frame_len_at: map_len, ranges_at: 3, ranges_at + 4 + 3 * 4: 3}
    if typename == PATH:
        return {frame_len_at: map_len, after: 2}
    return {frame_len_at: map_len, after: len("base_link") + (not ros1)}


@pytest.mark.parametrize("typename", sorted(BUILDERS))
@ENCODINGS
@pytest.mark.parametrize("value", [0, 1, 2, 64, 2**31, 2**32 - 1])
def test_corrupted_length_fields_are_none(typename: str, ros1: bool, value: int) -> None:
    raw = _example(typename, ros1)
    decode = FAST_DECODERS[typename]
    for offset, original in _u32_fields(typename, ros1).items():
        assert struct.unpack_from("<I", raw, offset)[0] == original
        if value != original:
            corrupt = bytearray(raw)
            struct.pack_into("<I", corrupt, offset, value)
            assert decode(bytes(corrupt), ros1) is None, (offset, value)


@pytest.mark.parametrize("typename", sorted(BUILDERS))
@ENCODINGS
@settings(max_examples=150, deadline=None)
@given(data=st.data())
def test_corrupted_bytes_never_raise(typename: str, ros1: bool, data: st.DataObject) -> None:
    raw = bytearray(_example(typename, ros1))
    for _ in range(data.draw(st.integers(1, 4))):
        raw[data.draw(st.integers(0, len(raw) - 1))] = data.draw(st.integers(0, 255))
    result = FAST_DECODERS[typename](bytes(raw), ros1)
    assert result is None or isinstance(result, tuple)


@pytest.mark.parametrize("typename", sorted(BUILDERS))
@ENCODINGS
@settings(max_examples=100, deadline=None)
@given(raw=st.binary(max_size=300))
def test_random_bytes_never_raise(typename: str, ros1: bool, raw: bytes) -> None:
    if not ros1:
        raw = b"\x00\x01\x00\x00" + raw  # get past the encapsulation check
    result = FAST_DECODERS[typename](raw, ros1)
    assert result is None or isinstance(result, tuple)


@ENCODINGS
def test_standard_digests_are_the_distro_definitions(ros1):
    # the constants a recording's definitions are checked against, without a distro typestore
    version = 1 if ros1 else 2
    for msgtype in FAST_DECODERS:
        _, digest = _store(ros1).generate_msgdef(msgtype, ros_version=version)
        assert STANDARD_DIGESTS[version][msgtype] == digest, msgtype
