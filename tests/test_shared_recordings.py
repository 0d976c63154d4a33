"""Recordings from other people's robots (../shared/recordings), when this checkout has them.

They are not part of the project: each test skips, saying so, where they are absent.
"""

import os
from pathlib import Path

import pytest

from dwatune.recording import describe, open_recording

SHARED = Path(
    os.environ.get(
        "DWATUNE_SHARED_RECORDINGS",
        Path(__file__).resolve().parents[2] / "shared" / "recordings",
    )
)


def shared(name: str) -> Path:
    path = SHARED / name
    if not path.exists():
        pytest.skip(f"{path} absent: set DWATUNE_SHARED_RECORDINGS to the shared recordings")
    return path


@pytest.mark.parametrize("name", ["neato_obstacle_avoider_ros2", "neato_state_machine_ros2"])
def test_neato_bags_skip_custom_types_and_replay_on_odom_future(name):
    info = describe([shared(name)])
    undecodable = {t.name for t in info.topics if not t.decodes}
    assert undecodable == {"/accel", "/bump"}
    assert info.roles["odom"] == "/odom"
    assert info.roles["scans"] == ["/scan"]
    assert info.roles["cmd"] == "/cmd_vel"
    assert info.roles["plan"] is None
    assert any("--plan odom-future" in h for h in info.replay)
    rec = open_recording([shared(name)])
    frames = list(rec.ticks(10.0, plan="odom-future"))
    assert len(frames) > 300
    assert sum(f.cmd is not None for f in frames) > 100
    assert all(f.scans for f in frames)


def test_turtlebot_bag_with_plans_no_scans_and_two_clocks():
    info = describe([shared("turtlebot3_sim_plans_ros1.bag")])
    assert info.roles["plan"] == "/plan"
    assert info.roles["odom"] is None
    assert info.roles["scans"] == []
    # the plans are stamped in simulation time, /velocity in wall time: never mixed
    assert info.clock["reference"] == "/plan"
    assert info.clock["other_time_base"] == ["/location", "/velocity"]
    # Gazebo did not run at real time: the plan's stamp - receive drifts by several seconds
    assert info.clock["drift_s"] < -5.0
