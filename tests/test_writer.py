"""RecordingWriter: each format reads back with rosbags (or mcap's ROS 1 decoder), values intact."""

from __future__ import annotations

import hashlib
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros1.decoder import DecoderFactory
from rosbags.highlevel import AnyReader, AnyReaderError
from rosbags.interfaces import MessageDefinitionFormat, QosDurability
from rosbags.typesys import Stores, get_typestore

from dwatune.errors import RecordingError
from dwatune.geometry import yaw_from_quaternion
from dwatune.recording.writer import FORMATS, RecordingWriter
from tests.scenario import SUFFIX

S = 1_000_000_000
T0 = 1_700_000_000 * S
RANGES = np.array([0.5, 1.25, np.inf, 9.75], dtype=np.float32)
GRID = np.array([[0, 100, -1], [0, 0, 100]], dtype=np.int8)
PLAN = np.array([[0.0, 0.0, 0.0], [0.1, 0.05, 0.3], [0.2, 0.1, -2.5]])
BUMP = b"\x00\x01\x00\x00\x07\x00\x00\x00"  # CDR header + int32 7
BUMP_ROS1 = b"\x07\x00\x00\x00"


def write_all(path: Path, fmt: str, **kwargs: Any) -> Path:
    """Write one or two messages of every kind; return ``path``."""
    with RecordingWriter(path, fmt, **kwargs) as w:  # type: ignore[arg-type]
        for k in range(2):
            w.odometry("/odom", T0 + k * S // 10 + 2_000_000, stamp_ns=T0 + k * S // 10,
                       frame_id="odom", child_frame_id="base_link", pose=(1.0 + k, -2.0, 0.5),
                       twist=(0.3, -0.1, 0.2))  # fmt: skip
        w.laser_scan("/scan", T0 + 5_000_000, stamp_ns=T0 + 1, frame_id="laser", angle_min=-1.0,
                     angle_increment=0.25, range_min=0.05, range_max=10.0,
                     ranges=RANGES)  # fmt: skip
        w.path("/plan", T0 + 6_000_000, stamp_ns=T0, frame_id="map", poses=PLAN)
        w.twist("/cmd_vel", T0 + 7_000_000, (0.4, 0.1, -0.3))
        w.twist_stamped("/cmd_stamped", T0 + 8_000_000, stamp_ns=T0 + 3, frame_id="base_link",
                        twist=(0.2, 0.0, 0.1))  # fmt: skip
        w.pose_stamped("/goal", T0 + 9_000_000, stamp_ns=T0, frame_id="map", pose=(3.0, 4.0, -1.0))
        w.tf("/tf", T0 + 10_000_000, [(T0, "map", "odom", (0.1, 0.2, 0.3)),
                                      (T0 + 7, "odom", "base_link", (1.0, 2.0, 3.0))])  # fmt: skip
        w.tf("/tf_static", T0 + 11_000_000, [(T0, "base_link", "laser", (0.3, 0.0, 0.0))])
        w.occupancy_grid("/map", T0 + 12_000_000, stamp_ns=T0, frame_id="map", resolution=0.05,
                         origin=(-1.0, -2.0, 0.0), data=GRID)  # fmt: skip
        ros1 = fmt in ("ros1", "mcap-ros1")
        w.raw("/bump_known", "neato2_interfaces/msg/Bump", T0 + 13_000_000,
              BUMP_ROS1 if ros1 else BUMP, msgdef="int32 left_front")  # fmt: skip
        if fmt != "ros1":
            w.raw("/bump", "other_interfaces/msg/Bump", T0 + 14_000_000, BUMP)
    return path


def read_all(path: Path, **kwargs: Any) -> tuple[dict[str, Any], dict[str, list[tuple[int, Any]]]]:
    """The connections by topic, and every message by topic as (receive time, decoded message);
    undecodable ones as raw bytes."""
    out: dict[str, list[tuple[int, Any]]] = {}
    with AnyReader([path], **kwargs) as reader:
        conns = {c.topic: c for c in reader.connections}
        for conn, t, raw in reader.messages():
            try:
                msg = reader.deserialize(raw, conn.msgtype)
            except (KeyError, AnyReaderError):
                msg = bytes(raw)
            out.setdefault(conn.topic, []).append((t, msg))
    return conns, out


def stamp(msg: Any) -> int:
    return int(msg.header.stamp.sec) * S + int(msg.header.stamp.nanosec)


def yaw(q: Any) -> float:
    return float(yaw_from_quaternion(q.x, q.y, q.z, q.w))


def check_values(msgs: dict[str, list[tuple[int, Any]]]) -> None:
    (t0, _), (t1, odom1) = msgs["/odom"]
    assert (t0, t1) == (T0 + 2_000_000, T0 + S // 10 + 2_000_000)
    assert stamp(odom1) == T0 + S // 10
    assert (odom1.header.frame_id, odom1.child_frame_id) == ("odom", "base_link")
    p = odom1.pose.pose
    assert (p.position.x, p.position.y, yaw(p.orientation)) == pytest.approx((2.0, -2.0, 0.5))
    v = odom1.twist.twist
    assert (v.linear.x, v.linear.y, v.angular.z) == pytest.approx((0.3, -0.1, 0.2))

    scan = msgs["/scan"][0][1]
    assert stamp(scan) == T0 + 1
    assert scan.header.frame_id == "laser"
    np.testing.assert_array_equal(scan.ranges, RANGES)
    assert scan.angle_max == pytest.approx(-1.0 + 3 * 0.25)
    assert (scan.range_min, scan.range_max) == pytest.approx((0.05, 10.0))

    plan = msgs["/plan"][0][1]
    assert plan.header.frame_id == "map"
    assert len(plan.poses) == 3
    got = [(q.pose.position.x, q.pose.position.y, yaw(q.pose.orientation)) for q in plan.poses]
    np.testing.assert_allclose(got, PLAN, atol=1e-12)
    assert {(q.header.frame_id, stamp(q)) for q in plan.poses} == {("map", T0)}

    cmd = msgs["/cmd_vel"][0][1]
    assert (cmd.linear.x, cmd.linear.y, cmd.angular.z) == pytest.approx((0.4, 0.1, -0.3))
    stamped = msgs["/cmd_stamped"][0][1]
    assert stamp(stamped) == T0 + 3
    assert stamped.twist.angular.z == pytest.approx(0.1)
    goal = msgs["/goal"][0][1].pose
    assert (goal.position.x, goal.position.y, yaw(goal.orientation)) == pytest.approx((3, 4, -1))

    tfs = msgs["/tf"][0][1].transforms
    assert [(x.header.frame_id, x.child_frame_id, stamp(x)) for x in tfs] == [
        ("map", "odom", T0),
        ("odom", "base_link", T0 + 7),
    ]
    tr = tfs[1].transform
    assert (tr.translation.x, tr.translation.y, yaw(tr.rotation)) == pytest.approx((1, 2, 3))
    assert msgs["/tf_static"][0][1].transforms[0].child_frame_id == "laser"

    grid = msgs["/map"][0][1]
    assert (grid.info.width, grid.info.height, grid.info.resolution) == (3, 2, pytest.approx(0.05))
    assert (grid.info.origin.position.x, grid.info.origin.position.y) == (-1.0, -2.0)
    np.testing.assert_array_equal(np.asarray(grid.data).reshape(2, 3), GRID)
    assert msgs["/bump_known"][0][1].left_front == 7


@pytest.mark.parametrize("fmt", [f for f in FORMATS if f != "mcap-ros1"])
def test_every_format_reads_back_with_anyreader(tmp_path: Path, fmt: str) -> None:
    path = write_all(tmp_path / f"rec{SUFFIX[fmt]}", fmt)
    conns, msgs = read_all(path)
    check_values(msgs)
    assert conns["/odom"].msgtype == "nav_msgs/msg/Odometry"
    assert conns["/tf"].msgtype == "tf2_msgs/msg/TFMessage"
    if fmt != "ros1":
        # A type without a definition is recorded as such; its bytes come back untouched.
        assert conns["/bump"].msgdef.format == MessageDefinitionFormat.NONE
        assert msgs["/bump"] == [(T0 + 14_000_000, BUMP)]
    if fmt.startswith("ros2"):
        qos = {t: c.ext.offered_qos_profiles[0].durability for t, c in conns.items()}
        assert qos["/tf_static"] == QosDurability.TRANSIENT_LOCAL
        assert qos["/odom"] == QosDurability.VOLATILE
    if fmt == "ros1":
        assert conns["/tf_static"].ext.latching == 1
        assert [m.header.seq for _, m in msgs["/odom"]] == [0, 1]


def test_ros1_profile_mcap_reads_back_with_mcap_ros1_decoder(tmp_path: Path) -> None:
    path = write_all(tmp_path / "rec.mcap", "mcap-ros1")
    factory = DecoderFactory()
    msgs: dict[str, list[tuple[int, Any]]] = {}
    with path.open("rb") as f:
        reader = make_reader(f)
        assert reader.get_header().profile == "ros1"
        for schema, channel, message in reader.iter_messages():
            assert channel.message_encoding == "ros1"
            decoder = factory.decoder_for(channel.message_encoding, schema)
            if decoder is None:  # the type without a definition
                assert schema is not None
                assert (schema.encoding, schema.data) == ("", b"")
                msgs.setdefault(channel.topic, []).append((message.log_time, message.data))
                continue
            assert schema is not None
            assert schema.encoding == "ros1msg"
            assert "/msg/" not in schema.name
            msgs.setdefault(channel.topic, []).append((message.log_time, decoder(message.data)))
    odom = msgs["/odom"][1][1]
    assert (odom.header.stamp.secs, odom.header.stamp.nsecs) == (T0 // S, S // 10)
    assert odom.header.seq == 1
    assert odom.pose.pose.position.x == pytest.approx(2.0)
    np.testing.assert_array_equal(np.asarray(msgs["/scan"][0][1].ranges, np.float32), RANGES)
    assert [t.child_frame_id for t in msgs["/tf"][0][1].transforms] == ["odom", "base_link"]
    assert list(msgs["/map"][0][1].data) == GRID.reshape(-1).tolist()
    assert msgs["/bump_known"][0][1].left_front == 7
    assert msgs["/bump"] == [(T0 + 14_000_000, BUMP)]


@pytest.mark.parametrize("fmt", ["ros2-sqlite3", "ros2-mcap"])
def test_without_definitions_readers_fall_back_to_a_distro_typestore(
    tmp_path: Path, fmt: str
) -> None:
    path = write_all(tmp_path / "bare", fmt, with_definitions=False)
    with pytest.raises(AnyReaderError, match="no type definitions"), AnyReader([path]):
        pass
    conns, msgs = read_all(path, default_typestore=get_typestore(Stores.ROS2_HUMBLE))
    assert {c.msgdef.format for c in conns.values()} == {MessageDefinitionFormat.NONE}
    odom = msgs["/odom"][0][1]
    assert odom.pose.pose.position.x == pytest.approx(1.0)
    assert math.isinf(msgs["/scan"][0][1].ranges[2])
    # Neither custom type is in the distro's store: both stay undecoded bytes.
    assert msgs["/bump"] == [(T0 + 14_000_000, BUMP)]
    assert msgs["/bump_known"] == [(T0 + 13_000_000, BUMP)]


@pytest.mark.parametrize("fmt", FORMATS)
def test_same_input_gives_identical_bytes(tmp_path: Path, fmt: str) -> None:
    digests = []
    for run in ("one", "two"):
        (tmp_path / run).mkdir()
        path = write_all(tmp_path / run / f"rec{SUFFIX[fmt]}", fmt)
        files = sorted(path.iterdir()) if path.is_dir() else [path]
        digests.append({f.name: hashlib.sha256(f.read_bytes()).hexdigest() for f in files})
    assert digests[0] == digests[1]
    assert len(digests[0]) == (2 if fmt.startswith("ros2") else 1)


def test_bad_input_is_a_recording_error(tmp_path: Path) -> None:
    existing = tmp_path / "old.mcap"
    existing.write_bytes(b"")
    with pytest.raises(RecordingError, match="exists already"):
        RecordingWriter(existing, "mcap")
    with pytest.raises(RecordingError, match="unknown recording format"):
        RecordingWriter(tmp_path / "x", "ros3")  # type: ignore[arg-type]
    with pytest.raises(RecordingError, match="without definitions"):
        RecordingWriter(tmp_path / "x.bag", "ros1", with_definitions=False)
    with RecordingWriter(tmp_path / "y.bag", "ros1") as w:
        with pytest.raises(RecordingError, match="needs the definition"):
            w.raw("/bump", "other_interfaces/msg/Bump", T0, BUMP_ROS1)
        w.twist("/cmd_vel", T0, (0, 0, 0))
        with pytest.raises(RecordingError, match="has type geometry_msgs/msg/Twist"):
            w.pose_stamped("/cmd_vel", T0, stamp_ns=T0, frame_id="map", pose=(0, 0, 0))
        with pytest.raises(RecordingError, match="3 finite numbers"):
            w.twist("/cmd_vel", T0, (0, 0))
        with pytest.raises(RecordingError, match=r"\(N, 3\)"):
            w.path("/plan", T0, stamp_ns=T0, frame_id="map", poses=[1, 2, 3])
        with pytest.raises(RecordingError, match="int8"):
            w.occupancy_grid("/map", T0, stamp_ns=T0, frame_id="map", resolution=0.05,
                             origin=(0, 0, 0), data=[[0, 300]])  # fmt: skip


def test_an_exception_inside_the_block_still_closes_the_file(tmp_path: Path) -> None:
    path = tmp_path / "partial.mcap"
    w = RecordingWriter(path, "mcap")

    def fail() -> None:
        with w:
            w.twist("/cmd_vel", T0, (0.1, 0.0, 0.0))
            raise ValueError("boom")

    with pytest.raises(ValueError, match="boom"):
        fail()
    with pytest.raises(RecordingError, match="closed"):
        w.twist("/cmd_vel", T0, (0.1, 0.0, 0.0))
    _, msgs = read_all(path)
    assert msgs["/cmd_vel"][0][1].linear.x == pytest.approx(0.1)
