"""What a replay reports: the recorded pose in collision, no infinite values, odom-future plans of
a loop drive, held recorded commands."""

import math
import warnings

import numpy as np
import pytest
from typer.testing import CliRunner

from dwatune.cli.app import app
from dwatune.recording.writer import RecordingWriter
from dwatune.replay import ReplayOptions, read_run, run_replay
from tests import scenes

runner = CliRunner()
DWA = "profiles/ridgeback_dwa.yaml"


@pytest.fixture(scope="module")
def corridor(tmp_path_factory):
    return scenes.write_scene(tmp_path_factory.mktemp("scene") / "corridor.mcap", speed=0.3)


def test_a_footprint_too_wide_for_the_corridor_is_reported_with_the_hint(corridor, tmp_path):
    wide = tmp_path / "wide.yaml"
    wide.write_text("footprint: [[-0.3, -1.1], [-0.3, 1.1], [0.3, 1.1], [0.3, -1.1]]\n")
    out = tmp_path / "run"
    result = runner.invoke(app, ["replay", str(corridor), "--planner", "dwa", "--profile", DWA,
                                 "--profile", str(wide), "--out", str(out)])  # fmt: skip
    assert result.exit_code == 0, result.output
    summary = read_run(out).summary
    n = summary["actual_collisions"]
    # once the walls beside the robot are in the costmap, every pose is in collision
    assert summary["ticks"] == 61
    assert n >= 20
    assert summary["actual_collision_share"] == n / 61
    text = " ".join(result.output.split())
    assert f"recorded pose in collision {n}," in text
    assert (
        f"note: the recorded pose is in collision on {n} of 61 ticks ({100 * n / 61:.1f} %)" in text
    )
    assert "footprint or the costmap settings" in text
    # every tick had a recorded command (20 Hz commands, 20 Hz ticks)
    assert "recorded command on 61 of 61 ticks (each held 0.5 s)" in text


def test_a_few_ticks_in_collision_give_no_hint():
    from dwatune.replay.summary import _notes

    out = {"ticks": 100, "actual_collisions": 4, "actual_collision_share": 0.04}
    assert _notes({**out, "footprint_overlaps": 0}) == []
    notes = _notes({**out, "actual_collisions": 5, "actual_collision_share": 0.05,
                    "footprint_overlaps": 2})  # fmt: skip
    assert len(notes) == 2
    assert notes[1].startswith("footprint overlaps 2: ")


def test_no_infinite_value_and_no_numpy_warning_on_stop_and_rotate_ticks(corridor):
    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        result = run_replay([corridor], "dwa", [DWA], options=ReplayOptions(plan="odom-future"))
    ticks = result.ticks
    # the plan ends at the recording's last pose: the last ticks stop and turn to its yaw
    assert (ticks["mode"] != "sampling").sum() >= 3
    numeric = ticks.select_dtypes("number")
    assert np.isfinite(numeric.to_numpy(dtype=float)[~numeric.isna().to_numpy()]).all()
    stop = ticks[ticks["mode"] != "sampling"]
    assert stop["term_path"].isna().all()
    assert stop["best_total"].isna().all()
    assert np.isfinite(ticks["best_total"].mean())


def _write_loop(path, laps=2, side=1.5, speed=0.3):
    """A robot driving a square of ``side`` m ``laps`` times in a 6 m room, turning in place at
    the corners; odometry 20 Hz, scans 10 Hz. Returns the path."""
    room = [(-2.5, -2.5, 4.0, -2.3), (-2.5, 3.8, 4.0, 4.0), (-2.5, -2.5, -2.3, 4.0),
            (3.8, -2.5, 4.0, 4.0)]  # fmt: skip
    poses, x, y, yaw = [], 0.0, 0.0, 0.0
    for _ in range(4 * laps):
        for _ in range(round(side / speed * 20)):
            poses.append((x, y, yaw))
            x, y = x + speed / 20 * math.cos(yaw), y + speed / 20 * math.sin(yaw)
        for _ in range(20):
            poses.append((x, y, yaw))
            yaw += math.pi / 2 / 20
    poses.append((x, y, yaw))
    with RecordingWriter(path, "mcap") as w:
        w.tf("/tf_static", scenes.T0, [(scenes.T0, "base_link", "laser", scenes.LASER)])
        for k, pose in enumerate(poses):
            stamp = scenes.T0 + k * scenes.S // 20
            w.odometry("/odom", stamp, stamp_ns=stamp, frame_id="odom",
                       child_frame_id="base_link", pose=pose, twist=(0.0, 0.0, 0.0))  # fmt: skip
            w.tf("/tf", stamp, [(stamp, "odom", "base_link", pose)])
            if k % 2 == 0:
                c, s = math.cos(pose[2]), math.sin(pose[2])
                origin = (pose[0] + c * scenes.LASER[0], pose[1] + s * scenes.LASER[0], pose[2])
                w.laser_scan("/scan", stamp, stamp_ns=stamp, frame_id="laser",
                             angle_min=scenes.ANGLE_MIN, angle_increment=scenes.ANGLE_INC,
                             range_min=0.05, range_max=scenes.RANGE_MAX,
                             ranges=scenes.ray_cast(origin, room))  # fmt: skip
    return path, len(poses) / 20


def test_odom_future_of_a_loop_drive_reaches_the_goal_only_at_the_end(tmp_path):
    path, duration = _write_loop(tmp_path / "loop.mcap")
    options = ReplayOptions(plan="odom-future", velocity_from="poses")
    ticks = run_replay([path], "dwa", [DWA], options=options).ticks
    reached = ticks.loc[ticks["status"] == "goal_reached", "time_s"]
    # the robot drives until the last second; only there is the recording's last pose near
    assert len(ticks) > 20 * (duration - 1)
    assert reached.empty or reached.min() > ticks["time_s"].max() - 1.5
    assert (ticks["cmd_vx"].abs() + ticks["cmd_omega"].abs() > 0.05).mean() > 0.9


def test_future_horizon_and_velocity_from_reach_the_replay(corridor, tmp_path):
    out = tmp_path / "run"
    result = runner.invoke(app, ["replay", str(corridor), "--planner", "dwa", "--profile", DWA,
                                 "--plan", "odom-future", "--future-horizon", "1.5",
                                 "--velocity-from", "poses", "--cmd-hold", "0",
                                 "--out", str(out), "--quiet"])  # fmt: skip
    assert result.exit_code == 0, result.output
    options = read_run(out).manifest["options"]
    assert options["future_horizon_m"] == 1.5
    assert options["velocity_from"] == "poses"
    assert options["cmd_hold_s"] == 0.0
    bad = runner.invoke(app, ["replay", str(corridor), "--planner", "dwa",
                              "--velocity-from", "twist", "--out", str(out)])  # fmt: skip
    assert bad.exit_code == 2
    assert "--velocity-from 'twist': expected one of odometry, poses" in bad.output
