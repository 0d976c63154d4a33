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


@pytest.mark.parametrize("planner", ["trajectory", "dwa", "eband", "revisited-dwa"])
@pytest.mark.parametrize("name", SHIPPED)
def test_every_planner_replays_every_shipped_recording(tmp_path, name, planner):
    import json

    import pandas as pd
    from typer.testing import CliRunner

    from dwatune.cli.app import app

    out = tmp_path / "run"
    profile = RECORDINGS.parent / "profiles" / f"ridgeback_{planner}.yaml"
    # The door passage (4 to 9 s) keeps this quick; the MCAP output once per recording.
    args = ["replay", str(RECORDINGS / name), "--planner", planner, "--profile", str(profile),
            "--from", "4", "--to", "9", "--out", str(out), "--quiet"]  # fmt: skip
    if planner == "dwa":
        args.append("--mcap")
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    ticks = pd.read_parquet(out / "ticks.parquet")
    assert len(ticks) == 101
    assert ticks["tick"].is_monotonic_increasing
    assert json.loads((out / "summary.json").read_text())["ticks"] == 101
    assert (out / "manifest.json").exists()
    assert (out / "replay.mcap").exists() == (planner == "dwa")
    assert not ticks["actual_collision"].any()  # the recorded robot drove through the door
