"""What the commands print does not depend on the terminal: never wrapped or cut in a pipe,
tables on a terminal wrap their notes but keep every value, flags shown as flags."""

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest
from typer.testing import CliRunner

from dwatune.cli.app import app

ROOT = Path(__file__).resolve().parent.parent
DOOR = ROOT / "recordings" / "door_ridgeback.mcap"
DWA = ROOT / "profiles" / "turtlebot3_burger_dwa.yaml"
WIDTHS = [None, "40", "80", "200"]
ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")


def run(*args, columns=None, terminal=False):
    """The CLI in-process with COLUMNS set (None: unset); ``terminal`` makes rich treat its
    output as a terminal (TTY_COMPATIBLE), as it does for a user's shell."""
    env = {"COLUMNS": columns, "TTY_COMPATIBLE": "1" if terminal else None}
    result = CliRunner().invoke(app, [str(a) for a in args], env=env)
    return result


def plain(text):
    return ANSI.sub("", text)


@pytest.mark.parametrize("columns", WIDTHS)
def test_make_sample_paths_are_whole_lines(tmp_path, columns):
    out = tmp_path / ("a_rather_long_folder_name_for_the_samples" * 2) / "recordings"
    result = run("make-sample", "--out", out, columns=columns)
    assert result.exit_code == 0, result.output
    lines = result.stdout.splitlines()
    names = ["door_ridgeback.bag", "door_ridgeback_ros2/door_ridgeback_ros2.mcap",
             "door_ridgeback_ros2/metadata.yaml", "door_ridgeback.mcap"]  # fmt: skip
    assert len(lines) == len(names) + 1
    for line, name in zip(lines, names, strict=False):
        assert line.startswith(f"{out / name}  ")
        assert " bytes  sha256 " in line
        assert len(line.rsplit(" ", 1)[-1]) == 64  # the whole sha256
    assert lines[-1] == str(out / "MANIFEST.md")


@pytest.mark.parametrize("columns", WIDTHS)
def test_info_table_is_not_cut(columns):
    result = run("info", DOOR, columns=columns)
    assert result.exit_code == 0, result.output
    out = result.stdout
    assert "…" not in out
    assert out.splitlines()[0] == str(DOOR)
    rows = {line.split()[0]: line for line in out.splitlines()[1:] if line.startswith("/")}
    assert set(rows) == {
        "/cmd_vel", "/map", "/move_base_simple/goal", "/odom", "/plan", "/scan", "/tf",
        "/tf_static",
    }  # fmt: skip
    assert "geometry_msgs/PoseStamped" in rows["/move_base_simple/goal"]
    assert "sensor_msgs/LaserScan" in rows["/scan"]
    assert f"start 2023-11-14T22:13:20.001+00:00 ({1700000000001017426} ns)" in out


def _values(planner, profile):
    """Each planner parameter's name and value as `profile show` prints it (from --json)."""
    data = json.loads(run("profile", "show", "--planner", planner, "--profile", profile, "--json")
                      .stdout)  # fmt: skip
    ns = data["namespace"] + "."
    out = {}
    for p in data["parameters"]:
        value = p["value"]
        if (
            p["name"].startswith(ns)
            and isinstance(value, float | int)
            and not isinstance(value, bool)
        ):
            out[p["name"].removeprefix(ns)] = (
                f"{value:g}" if isinstance(value, float) else str(value)
            )
    return out


@pytest.mark.parametrize("columns", WIDTHS)
@pytest.mark.parametrize("terminal", [False, True], ids=["pipe", "terminal"])
def test_profile_show_keeps_every_value(columns, terminal):
    values = _values("dwa", DWA)
    result = run("profile", "show", "--planner", "dwa", "--profile", DWA, columns=columns,
                 terminal=terminal)  # fmt: skip
    assert result.exit_code == 0, result.output
    lines = plain(result.stdout).splitlines()
    assert "…" not in result.stdout
    for name, value in values.items():
        [row] = [line for line in lines if line.split() and line.split()[0] == name]
        assert row.split()[2] == value, row  # name │ value
    rows = [line for line in lines if "│" in line]
    if terminal and columns == "200":
        # The tables fit the terminal (text lines are left to the terminal to wrap).
        assert max(len(line) for line in rows) <= 200
    if terminal and columns in ("40", "80"):
        # Too narrow: the notes wrap onto rows of their own; no value is dropped (above).
        assert any(line.split()[0] == "│" for line in rows)
    if not terminal:
        # In a pipe nothing wraps: each note is on its parameter's line.
        [row] = [line for line in lines if line.startswith("path_distance_bias ")]
        assert "effective weight 1.6 (x resolution 0.05)" in row


def test_piped_output_of_a_real_process_is_not_cut(tmp_path):
    env = {**os.environ, "COLUMNS": "40"}
    info = subprocess.run(
        [sys.executable, "-m", "dwatune", "info", str(DOOR)],
        capture_output=True, text=True, check=True, env=env,
    )  # fmt: skip
    assert "…" not in info.stdout
    assert "/move_base_simple/goal" in info.stdout
    assert "geometry_msgs/PoseStamped" in info.stdout
    out = tmp_path / ("deep" * 20) / "samples"
    made = subprocess.run(
        [sys.executable, "-m", "dwatune", "make-sample", "--out", str(out)],
        capture_output=True, text=True, check=True, env={k: v for k, v in env.items()
                                                         if k != "COLUMNS"},
    )  # fmt: skip
    assert made.stdout.splitlines()[-1] == str(out / "MANIFEST.md")


@pytest.mark.parametrize("columns", ["40", None])
def test_replay_summary_names_the_folder_whole(tmp_path, columns):
    out = tmp_path / ("results_of_the_door_run_" * 3) / "door_dwa"
    result = run("replay", DOOR, "--planner", "dwa", "--profile", ROOT / "profiles" /
                 "ridgeback_dwa.yaml", "--from", "1", "--to", "1.5", "--out", out,
                 columns=columns)  # fmt: skip
    assert result.exit_code == 0, result.output
    assert f"; results in {out}\n" in result.stdout


@pytest.mark.parametrize(
    ("command", "flag"),
    [
        (["replay"], r"--csv\s+Also write ticks.csv"),
        (["info"], r"--json\s+Print a JSON list"),
        (["profile", "show"], r"--json\s+Print the profile"),
        (["tick"], r"--samples\s+Add the whole"),
        (["plot-window"], r"--animate\s+Write a GIF"),
    ],
)
def test_help_shows_flags_as_flags(command, flag):
    result = run(*command, "--help", columns="120")
    assert result.exit_code == 0, result.output
    assert "<bool>" not in result.stdout
    assert re.search(flag, result.stdout)
    assert re.search(r"--help\s+Show this message", result.stdout)


def test_top_level_help_shows_flags_as_flags():
    result = run("--help", columns="120")
    assert "<bool>" not in result.stdout
    assert re.search(r"--debug\s+Show tracebacks", result.stdout)
