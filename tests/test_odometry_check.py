"""Implausible odometry (the twist against the poses' velocity) and held recorded commands."""

import logging
import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from typer.testing import CliRunner

from dwatune.cli.app import app
from dwatune.recording import describe, open_recording
from dwatune.recording.odometry import check_twist, percentile, pose_velocity
from dwatune.recording.ticks import _held_many
from dwatune.recording.writer import RecordingWriter

S = 1_000_000_000
T0 = 100 * S
V, W = 0.4, 0.5  # a circle of radius 0.8 m


def circle(t: float) -> tuple[float, float, float]:
    r = V / W
    return (r * math.sin(W * t), r * (1 - math.cos(W * t)), W * t)


def write_circle(path, *, odom_frame_twist=False, cmd_every=1, duration_s=6.0):
    """A robot driving the circle, odometry 20 Hz; its twist in the child frame (right) or in
    the odom frame (the fault); a command every ``cmd_every`` odometry messages."""
    with RecordingWriter(path, "mcap") as w:
        for k in range(round(duration_s * 20) + 1):
            t = k / 20
            stamp = T0 + round(t * S)
            pose = circle(t)
            twist = (V, 0.0, W)
            if odom_frame_twist:
                twist = (V * math.cos(pose[2]), V * math.sin(pose[2]), W)
            w.odometry("/odom", stamp, stamp_ns=stamp, frame_id="odom",
                       child_frame_id="base_link", pose=pose, twist=twist)  # fmt: skip
            if k % cmd_every == 0:
                w.twist("/cmd_vel", stamp + 1000, (V, 0.0, W))
    return path


def test_pose_velocity_of_a_circle_is_the_robot_frame_velocity():
    t = np.arange(0.0, 5.0, 0.02)
    pose = np.array([circle(x) for x in t])
    v = pose_velocity(T0 + np.round(t * S).astype(np.int64), pose)
    # differences over 0.1 s: the chord, so vx a hair under V
    assert v[10:, 0] == pytest.approx(V, rel=2e-3)
    assert v[10:, 1] == pytest.approx(0.0, abs=1e-9)
    assert v[10:, 2] == pytest.approx(W)
    assert np.isfinite(v).all()  # the first ones from a later message


def test_a_twist_in_the_odom_frame_is_named_by_axis_and_size():
    t = np.arange(0.0, 6.0, 0.05)
    pose = np.array([circle(x) for x in t])
    ns = T0 + np.round(t * S).astype(np.int64)
    right = np.tile([V, 0.0, W], (t.shape[0], 1))
    assert check_twist(ns, pose, right) == []
    wrong = np.column_stack([V * np.cos(pose[:, 2]), V * np.sin(pose[:, 2]), np.full_like(t, W)])
    found = check_twist(ns, pose, wrong)
    assert {d.axis for d in found} == {"vx", "vy"}
    vy = next(d for d in found if d.axis == "vy")
    assert vy.odom_frame
    assert 0.3 < vy.error <= 0.4
    line = vy.describe("/odom")
    assert "twist vy disagrees" in line
    assert "m/s" in line
    assert "--velocity-from poses" in line


def test_info_and_replay_ticks_warn_and_can_use_the_poses(tmp_path, caplog):
    path = write_circle(tmp_path / "odomframe.mcap", odom_frame_twist=True)
    hints = describe([path]).replay
    assert any("/odom: twist vy disagrees" in h for h in hints)
    assert not any("disagrees" in h for h in describe([write_circle(tmp_path / "ok.mcap")]).replay)
    rec = open_recording([path])
    with caplog.at_level(logging.WARNING):
        frames = list(rec.ticks(10.0, plan="odom-future", require_scans=False))
    assert "twist vy disagrees" in caplog.text
    assert max(abs(f.velocity[1]) for f in frames) > 0.3
    frames = list(rec.ticks(10.0, plan="odom-future", require_scans=False, velocity_from="poses"))
    speeds = np.array([f.velocity for f in frames])
    assert speeds[:, 0] == pytest.approx(V, rel=5e-3)
    assert np.abs(speeds[:, 1]).max() < 1e-6


def test_held_many_takes_the_nearest_else_the_last_while_held():
    times = np.array([0, 100, 1000], dtype=np.int64)
    at = np.array([-5, 40, 60, 300, 600, 990, 1400, 1700], dtype=np.int64)
    assert _held_many(times, at, 50, 0) == [0, 0, 1, -1, -1, 2, -1, -1]
    assert _held_many(times, at, 50, 500) == [0, 0, 1, 1, 1, 2, 2, -1]


def test_cmd_hold_counts_sparse_commands_and_the_replay_says_how_many(tmp_path):
    # commands at 2 Hz, 1 us after a tick: "nearest within one tick" pairs that tick and the one
    # before (0.1 s - 1 us away), 17 of 41
    path = write_circle(tmp_path / "sparse.mcap", cmd_every=10, duration_s=4.0)
    rec = open_recording([path])
    held = [f.cmd is not None for f in rec.ticks(10.0, plan="odom-future", require_scans=False)]
    assert sum(held) == 17
    held = [
        f.cmd is not None
        for f in rec.ticks(10.0, plan="odom-future", require_scans=False, cmd_hold_s=0.5)
    ]
    assert all(held)
    assert (
        CliRunner()
        .invoke(
            app,
            [
                "replay",
                str(path),
                "--planner",
                "dwa",
                "--plan",
                "odom-future",
                "--cmd-hold",
                "-1",
                "--out",
                str(tmp_path / "r"),
            ],
        )
        .exit_code
        == 2
    )


@given(
    st.lists(st.floats(0, 1e6, allow_nan=False), min_size=1, max_size=600),
    st.sampled_from([0.0, 10.0, 50.0, 90.0, 99.0, 100.0]),
)
def test_percentile_is_numpys(values, q):
    a = np.asarray(values)
    assert percentile(a, q) == float(np.percentile(a, q))
