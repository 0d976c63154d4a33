"""The sample recordings in recordings/: every format reads, and all three say the same."""

from pathlib import Path

import numpy as np
import pytest

from dwatune.recording import describe, open_recording

RECORDINGS = Path(__file__).resolve().parent.parent / "recordings"
SHIPPED = ["door_ridgeback.bag", "door_ridgeback_ros2", "door_ridgeback.mcap"]


@pytest.mark.parametrize("name", SHIPPED)
def test_info_names_every_role(name):
    info = describe([RECORDINGS / name])
    assert info.roles == {
        "scans": ["/scan"],
        "odom": "/odom",
        "plan": "/plan",
        "cmd": "/cmd_vel",
        "costmap": None,
        "map": "/map",
        "goal": "/move_base_simple/goal",
        "tf": "/tf",
        "tf_static": "/tf_static",
    }
    assert all(t.decodes for t in info.topics)
    assert info.tf_frames["laser"]["parent"] == "base_link"
    assert info.tf_frames["odom"]["parent"] == "map"


def test_the_three_formats_give_the_same_ticks():
    streams = [list(open_recording([RECORDINGS / n]).ticks(20.0)) for n in SHIPPED]
    lengths = {len(s) for s in streams}
    assert len(lengths) == 1
    assert lengths.pop() > 300
    for a, b, c in zip(*streams, strict=True):
        assert a.time_ns == b.time_ns == c.time_ns
        assert np.array_equal(a.pose, b.pose)
        assert np.array_equal(a.pose, c.pose)
        assert np.array_equal(a.scans[0].points, c.scans[0].points)
        assert np.array_equal(a.plan.poses, b.plan.poses)
        assert (a.cmd is None) == (c.cmd is None)
