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


@pytest.mark.parametrize("planner", ["trajectory", "dwa", "eband", "revisited-dwa"])
@pytest.mark.parametrize("name", ["neato_obstacle_avoider_ros2", "neato_state_machine_ros2"])
def test_neato_bags_replay_through_every_planner(tmp_path, name, planner):
    from typer.testing import CliRunner

    from dwatune.cli.app import app
    from dwatune.replay import read_run

    out = tmp_path / "run"
    # The first 10 s, and the MCAP only for one planner: all of it is slow to write.
    args = ["replay", str(shared(name)), "--planner", planner, "--plan", "odom-future",
            "--out", str(out), "--quiet", "--to", "10"]  # fmt: skip
    if planner == "dwa":
        args.append("--mcap")
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    run = read_run(out)
    assert len(run.ticks) == run.summary["ticks"]
    assert 190 <= len(run.ticks) <= 201  # 10 s at 20 Hz, from where all inputs exist
    assert run.ticks["rec_vx"].notna().any()  # the recorded /cmd_vel lines up
    assert (out / "replay.mcap").exists() == (planner == "dwa")


def test_neato_replay_reports_collisions_overlaps_and_held_commands(tmp_path):
    """The obstacle avoider through dwa with the Ridgeback's footprint: a footprint far larger
    than the Neato's, so the recorded pose is often in collision, and the summary says so."""
    import numpy as np

    from dwatune.replay import ReplayOptions, run_replay

    path = shared("neato_obstacle_avoider_ros2")
    options = ReplayOptions(plan="odom-future", end_s=15.0)
    result = run_replay([path], "dwa", ["profiles/ridgeback_dwa.yaml"], options=options)
    ticks, summary = result.ticks, result.summary
    assert summary["actual_collisions"] > 0.05 * summary["ticks"]
    assert any("footprint or the costmap settings" in n for n in summary["notes"])
    assert not (ticks["predicted_collision"] & (ticks["status"] == "ok")).any()
    assert not np.isinf(ticks.select_dtypes("number").to_numpy(dtype=float)).any()
    # 88 commands in 32 s, held 0.5 s: most ticks have one (nearest within one tick: a third)
    assert summary["recorded_command_ticks"] > 0.6 * summary["ticks"]
    # the avoider drives on and on: its odom-future plan never ends in reach
    assert summary["goal_reached"] == 0
