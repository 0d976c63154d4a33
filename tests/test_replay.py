"""Replay: generated scenes whose decisions are known, agreement by hand, the output files."""

import json
import math

import numpy as np
import pandas as pd
import pytest
from mcap.reader import make_reader
from typer.testing import CliRunner

from dwatune.cli.app import app
from dwatune.geometry import compose, inverse
from dwatune.replay import ReplayOptions, prepare_replay, read_run, run_replay
from dwatune.replay.summary import agreement
from tests import scenes

runner = CliRunner()
PROFILES = {
    p: f"profiles/ridgeback_{p}.yaml" for p in ("trajectory", "dwa", "eband", "revisited-dwa")
}
PLUGIN = "tests.plugins.straight:StraightPlanner"
COLUMNS = {
    "tick", "time_s", "x", "y", "yaw", "vx", "vy", "omega", "cmd_vx", "cmd_vy", "cmd_omega",
    "rec_vx", "rec_vy", "rec_omega", "status", "samples_tried", "samples_within_limits",
    "samples_collision_free", "best_total", "predicted_collision", "clearance_m", "plan_ms",
}  # fmt: skip


def run(*args):
    return runner.invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def corridor(tmp_path_factory):
    return scenes.write_scene(tmp_path_factory.mktemp("scene") / "corridor.mcap", speed=0.3)


@pytest.fixture(scope="module")
def blocked(tmp_path_factory):
    path = tmp_path_factory.mktemp("scene") / "blocked.bag"
    # The wall's face 3 cm ahead of the padded footprint: every forward or turning motion hits it.
    return scenes.write_scene(path, "ros1", wall_x=0.52, speed=0.0, duration_s=2.0)


@pytest.mark.parametrize("planner", list(PROFILES))
def test_open_corridor_gives_a_straight_command(corridor, planner):
    result = run_replay([corridor], planner, [PROFILES[planner]])
    ticks = result.ticks
    assert len(ticks) == 61
    assert (ticks["status"] == "ok").all()
    # Past the first ticks (accelerating from the odometry's 0.3 m/s), straight ahead.
    steady = ticks.iloc[5:]
    assert (steady["cmd_vx"] > 0.2).all()
    assert steady["cmd_vy"].abs().max() < 0.05
    assert steady["cmd_omega"].abs().max() < 0.15
    assert not ticks["predicted_collision"].any()
    assert result.summary["no_valid_trajectory"] == 0


# eband drives on the costmap its setPlan retry cleared, as the original: test_eband_reset.py.
@pytest.mark.parametrize("planner", [p for p in PROFILES if p != "eband"])
def test_a_wall_across_the_corridor_gives_no_forward_motion(blocked, planner):
    ticks = run_replay([blocked], planner, [PROFILES[planner]]).ticks
    assert len(ticks) == 41
    assert (ticks["cmd_vx"] <= 1e-9).all()
    assert not ticks["predicted_collision"].any()


def test_plan_in_map_follows_the_moving_map_to_odom(tmp_path):
    def drift(t):
        return (0.1 * t, 0.05 * t, 0.02 * t)

    path = scenes.write_scene(tmp_path / "drift.mcap", speed=0.3, map_odom=drift)
    replay = prepare_replay([path], "trajectory", [PROFILES["trajectory"]])
    line = np.stack([np.arange(-1.0, 12.0001, 0.1), np.zeros(131), np.zeros(131)], axis=1)
    checked = 0
    for tick in replay.ticks():
        t = (tick.frame.time_ns - scenes.T0) / 1e9
        t_plan = math.floor(t + 1e-9)  # plans are published every second
        # move_base's transform: the plan stays put in map; map -> odom at the tick.
        expected = compose(inverse(drift(t)), compose(drift(t_plan), line))
        got = tick.input.plan
        assert got is not None
        np.testing.assert_allclose(got[:, :2], expected[:, :2], atol=1e-9)
        # One plan message is one plan to the planner, however it moves in odom.
        assert tick.input.plan_id == scenes.T0 + round(t_plan * 1e9)
        checked += 1
    assert checked == 61


def test_an_odometry_gap_is_counted_and_its_ticks_keep_the_last_pose(tmp_path, caplog):
    path = scenes.write_scene(tmp_path / "gap.mcap", speed=0.3, odom_gap=(1.0, 1.6))
    result = run_replay([path], "dwa", [PROFILES["dwa"]])
    ticks = result.ticks.set_index(result.ticks["time_s"].round(3))
    # odometry at 0.95 s, then none until 1.6 s: ticks 1.20 ... 1.55 s are over 0.2 s old
    assert ticks.loc[1.55, "odom_age_s"] == pytest.approx(0.6)
    assert ticks.loc[1.55, "x"] == pytest.approx(0.3 * 0.95)
    assert ticks.loc[1.6, "odom_age_s"] == 0.0
    assert result.summary["stale_odometry_ticks"] == 8
    assert result.summary["max_odometry_age_s"] == pytest.approx(0.6)
    assert "8 ticks saw odometry older than 0.2 s" in caplog.text


def test_agreement_by_hand():
    commanded = np.array([0.1, 0.2, 0.3, np.nan, 0.5])
    recorded = np.array([0.0, 0.2, 0.5, 0.4, np.nan])
    got = agreement(commanded, recorded)
    # Pairs (0.1, 0), (0.2, 0.2), (0.3, 0.5): errors 0.1, 0, -0.2.
    assert got["ticks"] == 3
    assert got["rmse"] == pytest.approx(math.sqrt((0.01 + 0.0 + 0.04) / 3))
    # Pearson: a = (-0.1, 0, 0.1), b = (-7/30, -1/30, 8/30); r = sum(ab) / sqrt(sum a2 sum b2).
    a = np.array([-0.1, 0.0, 0.1])
    b = np.array([0.0, 0.2, 0.5]) - 0.7 / 3
    assert got["pearson"] == pytest.approx(float(a @ b / math.sqrt((a @ a) * (b @ b))))
    assert agreement(np.ones(4), np.arange(4.0))["pearson"] is None
    assert agreement(np.array([np.nan]), np.array([1.0])) == {
        "ticks": 0,
        "rmse": None,
        "pearson": None,
    }


def test_summary_agreement_against_recorded_commands(tmp_path):
    def rec(k):
        return (0.2 + 0.01 * (k % 5), 0.0, 0.1 * (-1) ** k)

    path = scenes.write_scene(tmp_path / "cmds.mcap", speed=0.3, rec_cmd=rec)
    result = run_replay([path], PLUGIN, sets=["StraightPlannerROS.speed=0.3"])
    ticks = result.ticks
    recorded = np.array([rec(k) for k in range(len(ticks))])
    np.testing.assert_allclose(ticks[["rec_vx", "rec_vy", "rec_omega"]], recorded)
    vx = result.summary["agreement"]["vx"]
    assert vx["ticks"] == 61
    assert vx["rmse"] == pytest.approx(math.sqrt(np.mean((0.3 - recorded[:, 0]) ** 2)))
    assert vx["pearson"] is None  # the plugin's command is constant
    omega = result.summary["agreement"]["omega"]
    assert omega["rmse"] == pytest.approx(0.1)


def test_cli_writes_every_file(tmp_path, corridor):
    out = tmp_path / "run"
    result = run("replay", corridor, "--planner", "dwa", "--profile", PROFILES["dwa"],
                 "--out", out, "--csv", "--mcap", "--to", "1.0")  # fmt: skip
    assert result.exit_code == 0, result.output
    assert "Pearson" in result.stdout
    ticks = pd.read_parquet(out / "ticks.parquet")
    assert len(ticks) == 21
    assert set(ticks.columns) >= COLUMNS
    assert len(pd.read_csv(out / "ticks.csv")) == 21
    summary = json.loads((out / "summary.json").read_text())
    assert summary["ticks"] == 21
    manifest = json.loads((out / "manifest.json").read_text())
    assert manifest["planner"] == "dwa"
    assert manifest["recordings"][0]["sha256"]
    assert manifest["profile"]["DWAPlannerROS.max_vel_x"]["value"] == pytest.approx(1.1)
    with (out / "replay.mcap").open("rb") as fh:
        summary_section = make_reader(fh).get_summary()
    topics = {
        c.topic: summary_section.schemas[c.schema_id].name
        for c in summary_section.channels.values()
    }
    assert topics == {
        "/dwatune/cmd_vel": "geometry_msgs/msg/TwistStamped",
        "/dwatune/local_plan": "nav_msgs/msg/Path",
        "/dwatune/samples": "visualization_msgs/msg/MarkerArray",
        "/dwatune/costmap": "nav_msgs/msg/OccupancyGrid",
        "/tf": "tf2_msgs/msg/TFMessage",
    }
    counts = summary_section.statistics.channel_message_counts
    by_topic = {summary_section.channels[i].topic: n for i, n in counts.items()}
    assert by_topic["/dwatune/cmd_vel"] == 21
    run_files = read_run(out)
    assert run_files.summary == summary


def test_plot_replay_draws_from_the_files(tmp_path, blocked):
    out = tmp_path / "run"
    # eband cannot build its band through the wall: it drives on the costmap its setPlan retry
    # cleared, and has no valid trajectory whenever the next update marks the wall again.
    replay = run(
        "replay", blocked, "--planner", "eband", "--profile", PROFILES["eband"], "--out", out
    )
    assert replay.exit_code == 0, replay.output
    result = run("plot-replay", out, "--out", tmp_path / "replay.png")
    assert result.exit_code == 0, result.output
    assert (tmp_path / "replay.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    from dwatune.plots.replay import replay_figure

    fig = replay_figure(read_run(out))
    ticks = pd.read_parquet(out / "ticks.parquet")
    no_valid = int((ticks["status"] == "no_valid_trajectory").sum())
    assert 0 < no_valid < len(ticks) == 41
    marked = [
        c for ax in fig.axes[:3] for c in ax.collections if c.get_label() == "no valid trajectory"
    ]
    assert [len(c.get_offsets()) for c in marked] == [no_valid] * 3


@pytest.mark.parametrize(
    ("args", "message"),
    [
        (["--planner", "dwaa"], "unknown planner 'dwaa' (did you mean 'dwa'?)"),
        (
            ["--planner", "dwa", "--plan", "future"],
            "--plan 'future': expected one of recorded, odom-future",
        ),
        (["--planner", "dwa", "--profile", "nope.yaml"], "nope.yaml"),
    ],
)
def test_cli_errors_are_one_line(corridor, args, message):
    result = run("replay", corridor, *args)
    assert result.exit_code == 2
    assert message in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_missing_plan_says_how_to_supply_it(tmp_path):
    from tests import scenario

    path = scenario.write(tmp_path / "noplan.mcap", "mcap", with_plan=False)
    result = run("replay", path, "--planner", "dwa")
    assert result.exit_code == 2
    assert "no global plan" in result.stderr
    assert "--plan odom-future" in result.stderr


def test_missing_odometry_names_the_topic_to_give(tmp_path):
    from tests import scenario

    path = scenario.write(tmp_path / "noodom.mcap", "mcap", with_odom=False)
    result = run("replay", path, "--planner", "dwa")
    assert result.exit_code == 2
    assert "odom" in result.stderr
    assert "--odom-topic" in result.stderr


def test_options_span(corridor):
    result = run_replay([corridor], PLUGIN, options=ReplayOptions(start_s=1.0, end_s=2.0))
    assert len(result.ticks) == 21
    assert result.ticks["time_s"].iloc[0] == pytest.approx(1.0)


@pytest.mark.parametrize(("how", "code"), [("interrupt", 130), ("error", 2)])
def test_a_replay_stopped_part_way_keeps_the_finished_ticks(tmp_path, corridor, how, code):
    out = tmp_path / "run"
    result = run("replay", corridor, "--planner", "tests.plugins.failing:FailingPlanner",
                 "--set", "FailingPlannerROS.fail_at=12", "--set", f"FailingPlannerROS.how={how}",
                 "--out", out)  # fmt: skip
    assert result.exit_code == code
    assert "Traceback" not in result.output
    assert "12 ticks" in result.stderr
    ticks = pd.read_parquet(out / "ticks.parquet")
    assert ticks["tick"].tolist() == list(range(12))
    summary = json.loads((out / "summary.json").read_text())
    assert summary["ticks"] == 12
    assert summary["stopped"] == (
        "interrupted" if how == "interrupt" else "tick 12: the planner met bad data"
    )


def test_progress_callback_does_not_change_results(corridor):
    from dwatune.replay import collect

    seen = []
    plain = collect(prepare_replay([corridor], "dwa", [PROFILES["dwa"]]))
    shown = collect(prepare_replay([corridor], "dwa", [PROFILES["dwa"]]), progress=seen.append)
    assert len(seen) == len(plain.ticks) == 61
    timing = [c for c in plain.ticks.columns if c.endswith("_ms")]
    pd.testing.assert_frame_equal(
        plain.ticks.drop(columns=timing), shown.ticks.drop(columns=timing)
    )
