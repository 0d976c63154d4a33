"""The command line as a user meets it: real files, one-line errors, exit codes."""

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest
from typer.testing import CliRunner

from dwatune.cli.app import app
from tests import scenario

runner = CliRunner()


def run(*args):
    return runner.invoke(app, [str(a) for a in args])


def test_info_prints_topics_roles_and_frames(recording):
    result = run("info", recording)
    assert result.exit_code == 0, result.output
    out = result.stdout
    for text in ("/odom", "/scan", "/plan", "/cmd_vel"):
        assert text in out
    tree = out[out.index("tf frames") :].splitlines()
    assert [line.strip("└─│├ ") for line in tree[1:5]] == [
        "map", "odom", "base_link", "laser (static)"
    ]  # fmt: skip
    assert "plan from /plan" in out


def test_info_json(recording):
    result = run("info", "--json", recording)
    assert result.exit_code == 0, result.output
    [data] = json.loads(result.stdout)
    assert data["roles"]["odom"] == "/odom"
    assert data["roles"]["scans"] == ["/scan"]
    counts = {t["name"]: t["count"] for t in data["topics"]}
    assert counts == {
        "/cmd_vel": 31, "/move_base_simple/goal": 1, "/odom": 31, "/plan": 2, "/scan": 16,
        "/tf": 31, "/tf_static": 1,
    }  # fmt: skip
    rates = {t["name"]: t["rate_hz"] for t in data["topics"]}
    assert rates["/odom"] == pytest.approx(10.0)
    assert data["tf_frames"]["odom"]["parent"] == "map"
    assert data["clock"]["reference"] == "/odom"
    assert data["clock"]["stamp_minus_receive_s"] == pytest.approx(-scenario.DELTA / 1e9)


def test_info_without_plan_says_how_to_replay(tmp_path):
    path = scenario.write(tmp_path / "noplan.mcap", "mcap", with_plan=False)
    result = run("info", path)
    assert result.exit_code == 0
    assert "no plan: replay with --plan odom-future" in result.stdout


def test_ticks_writes_every_tick(tmp_path, recording):
    out = tmp_path / "ticks.parquet"
    result = run("ticks", recording, "--frequency", 10, "--out", out)
    assert result.exit_code == 0, result.output
    table = pd.read_parquet(out)
    assert len(table) == 26
    assert table.cmd_vx.notna().all()
    assert (table.scan_points == 2).all()
    assert table.t_s.iloc[0] == pytest.approx(0.5)


def _truncated(src, dst):
    data = src.read_bytes()
    dst.write_bytes(data[: len(data) * 2 // 3])
    return dst


def _one_line_error(result, *needles):
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.output
    for needle in needles:
        assert needle in lines[0]


@pytest.mark.parametrize("command", ["info", "ticks"])
def test_bad_input_is_one_line_exit_2(tmp_path, command):
    bag = scenario.write(tmp_path / "good.bag", "ros1")
    mcap = scenario.write(tmp_path / "good.mcap", "mcap")
    folder = scenario.write(tmp_path / "good_ros2", "ros2-mcap")
    cut_folder = tmp_path / "cut_ros2"
    shutil.copytree(folder, cut_folder)
    storage = next(cut_folder.glob("*.mcap"))
    _truncated(storage, storage)
    text = tmp_path / "notes.bag"
    text.write_text("this is not a bag\n")
    empty = tmp_path / "empty_folder"
    empty.mkdir()
    cases = [
        (tmp_path / "missing.bag", ("missing.bag", "no such file")),
        (_truncated(bag, tmp_path / "cut.bag"), ("cut.bag", "rosbag reindex")),
        (_truncated(mcap, tmp_path / "cut.mcap"), ("cut.mcap", "mcap recover")),
        (cut_folder, ("cut_ros2", "mcap recover")),
        (empty, ("empty_folder", "no metadata.yaml")),
        (text, ("notes.bag", "not a ROS 1 bag")),
    ]
    for path, needles in cases:
        _one_line_error(run(command, path), *needles)


def test_recording_without_odometry(tmp_path):
    path = scenario.write(tmp_path / "noodom.bag", "ros1", with_odom=False)
    assert run("info", path).exit_code == 0
    _one_line_error(run("ticks", path), "noodom.bag", "no odometry", "--odom-topic")


def test_missing_transform_and_bad_override(tmp_path):
    path = scenario.write(tmp_path / "nolaser.bag", "ros1", with_laser_tf=False)
    _one_line_error(run("ticks", path), "'laser'", "'odom'", "--static-tf")
    ok = run("ticks", path, "--static-tf", "base_link,laser,0.2,0,3.14159")
    assert ok.exit_code == 0, ok.output
    _one_line_error(run("ticks", path, "--static-tf", "base_link,laser"), "PARENT,CHILD,X,Y,YAW")
    _one_line_error(run("info", path, "--odom-topic", "/odm"), "/odm", "did you mean /odom")


def test_debug_shows_the_traceback(tmp_path):
    result = run("--debug", "info", tmp_path / "missing.bag")
    assert result.exit_code == 2
    assert "Traceback" in result.stderr


def test_python_m_dwatune_in_a_real_process(tmp_path):
    import subprocess
    import sys

    bad = tmp_path / "notes.bag"
    bad.write_text("not a bag")
    proc = subprocess.run(
        [sys.executable, "-m", "dwatune", "info", str(bad)],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.count("\n") == 1
    assert "notes.bag: not a ROS 1 bag" in proc.stderr
    ok = subprocess.run(
        [
            sys.executable,
            "-m",
            "dwatune",
            "info",
            "--json",
            str(scenario.write(tmp_path / "s.mcap", "mcap")),
        ],
        capture_output=True,
        text=True,
        check=True,
    )
    assert json.loads(ok.stdout)[0]["format"] == "mcap-ros2"


@pytest.mark.parametrize("name", ["door_ridgeback.bag", "door_ridgeback.mcap"])
def test_corrupt_chunk_part_way_is_one_line(tmp_path, name):
    shipped = Path(__file__).resolve().parent.parent / "recordings" / name
    data = bytearray(shipped.read_bytes())
    middle = len(data) // 2
    data[middle : middle + 16] = b"\xff" * 16
    corrupt = tmp_path / name
    corrupt.write_bytes(bytes(data))
    _one_line_error(run("ticks", corrupt), name, "damaged")


def test_bad_option_values_are_one_line(tmp_path):
    path = scenario.write(tmp_path / "s.bag", "ros1")
    _one_line_error(run("ticks", path, "--from", "nan"), "--from nan")
    _one_line_error(run("ticks", path, "--from", "2", "--to", "1"), "--to 1.0 must be after")
    _one_line_error(run("ticks", path, "--clock", "wall"), "--clock 'wall'")
    _one_line_error(run("ticks", path, "--plan", "straight"), "--plan 'straight'")
    _one_line_error(run("ticks", path, "--out", "/proc/no/such/t.csv"), "--out", "cannot write")
    _one_line_error(run("ticks", path, "--static-tf", "a,b,nan,0,0"), "must be finite")
    late = run("ticks", path, "--from", "50")
    _one_line_error(late, "--from 50.000 s is outside", "0.500 to 3.000 s after the start")
    _one_line_error(run("ticks", path, "--frequency", "3e9"), "expected 0.001 to 1000000 Hz")
    for tolerance in ("inf", "-1", "nan"):
        _one_line_error(run("ticks", path, "--tf-tolerance", tolerance), "tf tolerance")
    assert run("ticks", path, "--rows", "-1").exit_code == 2


def test_non_standard_definition_is_one_line(tmp_path):
    data = scenario.write(tmp_path / "s.mcap", "mcap").read_bytes()
    assert data.count(b"float32 angle_min") == 1
    odd = tmp_path / "odd.mcap"
    odd.write_bytes(data.replace(b"float32 angle_min", b"float32 anMle_min"))
    _one_line_error(run("ticks", odd), "odd.mcap", "/scan", "not the standard one")


@pytest.mark.parametrize("fmt", scenario.FORMATS)
def test_damaged_bytes_never_crash(tmp_path, fmt):
    """Random bytes changed anywhere past the header: a result or one line, never a traceback."""
    import random

    good = scenario.write(tmp_path / f"good{scenario.SUFFIX[fmt]}", fmt)
    storage = (
        next(p for p in good.iterdir() if p.suffix in (".db3", ".mcap")) if good.is_dir() else good
    )
    original = storage.read_bytes()
    for seed in range(8):
        rng = random.Random(seed)
        data = bytearray(original)
        for _ in range(3):
            data[rng.randrange(len(data) // 4, len(data))] = rng.randrange(256)
        storage.write_bytes(bytes(data))
        for command in ("info", "ticks"):
            result = run(command, good)
            assert result.exit_code in (0, 2), (seed, command, result.output)
            assert "Traceback" not in result.output
            if result.exit_code == 2:
                assert len(result.stderr.strip().splitlines()) == 1
