"""The door-run samples: deterministic, small, and what MANIFEST.md says they are."""

from __future__ import annotations

import hashlib
import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from rosbags.highlevel import AnyReader
from typer.testing import CliRunner

from dwatune.cli.app import app
from dwatune.geometry import compose, interpolate_pose, wrap_angle, yaw_from_quaternion
from dwatune.samples import DEFAULT_SEED, footprint_clearance, make_door_samples, ray_cast
from dwatune.samples.door_run import GOAL, START_NS, simulate_door_run
from dwatune.samples.world import DOOR_X, DOOR_Y, FOOTPRINT, LASER_MOUNT

S = 1_000_000_000
RECORDINGS = ("door_ridgeback.bag", "door_ridgeback_ros2", "door_ridgeback.mcap")


def sha256s(folder: Path) -> dict[str, str]:
    return {
        p.relative_to(folder).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
        for p in sorted(folder.rglob("*"))
        if p.is_file()
    }


def stamp(msg: Any) -> int:
    return int(msg.header.stamp.sec) * S + int(msg.header.stamp.nanosec)


def planar(p: Any, q: Any) -> np.ndarray:
    return np.array([p.x, p.y, float(yaw_from_quaternion(q.x, q.y, q.z, q.w))])


@pytest.fixture(scope="module")
def out(tmp_path_factory: pytest.TempPathFactory) -> Path:
    folder = tmp_path_factory.mktemp("samples")
    make_door_samples(folder)
    return folder


@pytest.fixture(scope="module", params=RECORDINGS)
def messages(request: pytest.FixtureRequest, out: Path) -> dict[str, list[tuple[int, Any]]]:
    """Every message of one recording by topic, as (receive time, decoded message)."""
    msgs: dict[str, list[tuple[int, Any]]] = {}
    with AnyReader([out / request.param]) as reader:
        for conn, t, raw in reader.messages():
            msgs.setdefault(conn.topic, []).append((t, reader.deserialize(raw, conn.msgtype)))
    return msgs


def map_poses(msgs: dict[str, list[tuple[int, Any]]]) -> tuple[np.ndarray, np.ndarray]:
    """Stamps and map poses of base_link at each odometry message, through /tf's map -> odom."""
    tfs = [x for _, m in msgs["/tf"] for x in m.transforms if x.child_frame_id == "odom"]
    corr = [(stamp(x), planar(x.transform.translation, x.transform.rotation)) for x in tfs]
    corr_t = np.array([t for t, _ in corr])
    stamps, poses = [], []
    for _, odom in msgs["/odom"]:
        t = stamp(odom)
        m2o = corr[int(np.argmin(np.abs(corr_t - t)))][1]
        stamps.append(t)
        poses.append(compose(m2o, planar(odom.pose.pose.position, odom.pose.pose.orientation)))
    return np.array(stamps), np.array(poses)


def test_regenerating_gives_identical_files_and_a_true_manifest(out: Path, tmp_path: Path) -> None:
    result = CliRunner().invoke(app, ["make-sample", "--out", str(tmp_path)])
    assert result.exit_code == 0, result.output
    assert "door_ridgeback.bag" in result.output
    first, second = sha256s(out), sha256s(tmp_path)
    assert first == second
    assert sorted(first) == [
        "MANIFEST.md",
        "door_ridgeback.bag",
        "door_ridgeback.mcap",
        "door_ridgeback_ros2/door_ridgeback_ros2.mcap",
        "door_ridgeback_ros2/metadata.yaml",
    ]
    manifest = (out / "MANIFEST.md").read_text()
    assert "dwatune make-sample --out recordings" in manifest
    for name, digest in first.items():
        if name != "MANIFEST.md":
            assert f"| {name} | {(out / name).stat().st_size} | {digest} |" in manifest


def test_recordings_are_small(out: Path) -> None:
    for name in RECORDINGS:
        path = out / name
        size = (
            sum(p.stat().st_size for p in path.iterdir()) if path.is_dir() else path.stat().st_size
        )
        assert 50_000 < size < 400_000, name


def test_the_robot_drives_through_the_door_to_the_goal(
    messages: dict[str, list[tuple[int, Any]]],
) -> None:
    _, poses = map_poses(messages)
    assert poses[0, 0] < DOOR_X - 2.0
    crossing = poses[int(np.argmin(np.abs(poses[:, 0] - DOOR_X)))]
    half_width = FOOTPRINT[1] / 2
    assert DOOR_Y[0] + half_width < crossing[1] < DOOR_Y[1] - half_width
    assert abs(crossing[2]) < math.radians(5)
    assert np.hypot(*(poses[-1, :2] - GOAL[:2])) < 0.05
    assert abs(wrap_angle(poses[-1, 2] - GOAL[2])) < 0.05
    twists = np.array([(m.twist.twist.linear.x, m.twist.twist.linear.y, m.twist.twist.angular.z)
                       for _, m in messages["/odom"]])  # fmt: skip
    assert np.hypot(twists[:, 0], twists[:, 1]).max() == pytest.approx(0.5, abs=0.01)
    assert np.abs(twists[:, 1]).max() > 0.15  # holonomic: it strafes
    assert np.abs(twists[:, 2]).max() > 0.5  # and turns while driving


def test_the_footprint_never_touches_a_wall() -> None:
    run = simulate_door_run(np.random.default_rng(DEFAULT_SEED))
    assert footprint_clearance(run.map_pose) > 0.05


def test_scans_have_541_beams_over_270_degrees_and_match_the_world(
    messages: dict[str, list[tuple[int, Any]]],
) -> None:
    scans = [m for _, m in messages["/scan"]]
    assert 180 <= len(scans) <= 220
    for scan in scans:
        assert scan.header.frame_id == "laser"
        assert len(scan.ranges) == 541
        assert scan.angle_max - scan.angle_min == pytest.approx(math.radians(270), abs=1e-6)
        assert scan.angle_increment == pytest.approx(math.radians(0.5), abs=1e-7)
        finite = np.isfinite(scan.ranges)
        assert finite.mean() > 0.9
        assert np.all((scan.ranges[finite] >= scan.range_min) & (scan.ranges[finite] <= 10.0))
    # The laser pose from the recorded transforms explains what each scan sees.
    stamps, poses = map_poses(messages)
    for scan in scans[::20]:
        t = stamp(scan)
        i = int(np.searchsorted(stamps, t))
        ratio = (t - stamps[i - 1]) / (stamps[i] - stamps[i - 1])
        laser = compose(interpolate_pose(poses[i - 1], poses[i], ratio), LASER_MOUNT)
        angles = scan.angle_min + scan.angle_increment * np.arange(541)
        expected = ray_cast(laser, angles)
        both = np.isfinite(expected) & np.isfinite(scan.ranges)
        assert both.mean() > 0.9
        assert np.median(np.abs(expected[both] - scan.ranges[both])) < 0.01


def test_topics_rates_frames_and_times(messages: dict[str, list[tuple[int, Any]]]) -> None:
    assert set(messages) == {
        "/odom", "/scan", "/plan", "/cmd_vel", "/tf", "/tf_static", "/map", "/move_base_simple/goal"
    }  # fmt: skip
    duration = (messages["/odom"][-1][0] - messages["/odom"][0][0]) / S
    assert 15.0 < duration < 25.0
    assert len(messages["/odom"]) / duration == pytest.approx(20, abs=0.5)
    assert len(messages["/cmd_vel"]) / duration == pytest.approx(10, abs=0.5)
    assert len(messages["/tf"]) / duration == pytest.approx(30, abs=1)
    assert [len(messages[t]) for t in ("/tf_static", "/map", "/move_base_simple/goal")] == [1] * 3
    for topic in ("/odom", "/scan", "/plan", "/map", "/move_base_simple/goal"):
        for t, msg in messages[topic]:
            assert 0 < t - stamp(msg) < 25_000_000, topic
    assert stamp(messages["/map"][0][1]) == START_NS
    odom = messages["/odom"][0][1]
    assert (odom.header.frame_id, odom.child_frame_id) == ("odom", "base_link")
    static = messages["/tf_static"][0][1].transforms[0]
    assert (static.header.frame_id, static.child_frame_id) == ("base_link", "laser")
    assert static.transform.translation.x == pytest.approx(LASER_MOUNT[0])


def test_map_and_odom_differ_by_a_slow_drift(messages: dict[str, list[tuple[int, Any]]]) -> None:
    corr = np.array([planar(x.transform.translation, x.transform.rotation)
                     for _, m in messages["/tf"] for x in m.transforms
                     if (x.header.frame_id, x.child_frame_id) == ("map", "odom")])  # fmt: skip
    assert len(corr) > 150
    assert np.hypot(*corr[0, :2]) > 0.1  # map != odom
    moved = np.hypot(*(corr[-1, :2] - corr[0, :2]))
    turned = abs(float(wrap_angle(corr[-1, 2] - corr[0, 2])))
    assert 0.02 < moved < 0.1
    assert math.radians(0.5) < turned < math.radians(2)


def test_plan_map_and_goal(messages: dict[str, list[tuple[int, Any]]]) -> None:
    plans = [m for _, m in messages["/plan"]]
    assert 15 <= len(plans) <= 22
    _, poses = map_poses(messages)
    for plan in plans:
        assert plan.header.frame_id == "map"
        pts = np.array([planar(p.pose.position, p.pose.orientation) for p in plan.poses])
        steps = np.hypot(*np.diff(pts[:, :2], axis=0).T)
        assert steps.max() <= 0.1
        np.testing.assert_allclose(pts[-1], GOAL, atol=1e-9)
    first = np.array([planar(p.pose.position, p.pose.orientation) for p in plans[0].poses])
    assert np.hypot(*(first[0, :2] - poses[0, :2])) < 0.01
    grid = messages["/map"][0][1]
    assert grid.header.frame_id == "map"
    assert grid.info.resolution == pytest.approx(0.05)
    cells = np.asarray(grid.data).reshape(grid.info.height, grid.info.width)
    assert set(np.unique(cells)) == {0, 100}
    door = (
        (DOOR_X - grid.info.origin.position.x) / 0.05,
        (3.55 - grid.info.origin.position.y) / 0.05,
    )
    assert cells[int(door[1]), int(door[0])] == 0
    assert cells[int(door[1]) - 12, int(door[0])] == 100  # the wall beside the doorway
    goal = messages["/move_base_simple/goal"][0][1]
    assert goal.header.frame_id == "map"
    np.testing.assert_allclose(planar(goal.pose.position, goal.pose.orientation), GOAL)


def test_out_must_be_a_folder(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("")
    result = CliRunner().invoke(app, ["make-sample", "--out", str(tmp_path / "file")])
    assert result.exit_code == 2
    assert "must be a folder" in result.output
