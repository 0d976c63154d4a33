"""`dwatune replay` and `plot-replay` as a user meets them: what is said, where, and when."""

import json
import os
import pty
import re
import select
import subprocess
import sys
import time
from pathlib import Path

import pytest
from typer.testing import CliRunner

from dwatune.cli.app import app

ROOT = Path(__file__).resolve().parent.parent
DOOR = ROOT / "recordings" / "door_ridgeback.mcap"
PROFILES = ROOT / "profiles"
SHORT = ("--from", "1", "--to", "1.5")


def run(*args):
    return CliRunner().invoke(app, [str(a) for a in args])


def one_line_error(result, *needles):
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.output
    for needle in needles:
        assert needle in lines[0], lines[0]


def test_no_profile_is_said_once_and_in_the_summary(tmp_path):
    out = tmp_path / "run"
    result = run("replay", DOOR, "--planner", "dwa", *SHORT, "--out", out)
    assert result.exit_code == 0, result.output
    [warning] = [line for line in result.stderr.splitlines() if "no --profile" in line]
    assert warning.startswith("warning: no --profile: DWAPlannerROS and the local costmap run")
    assert "(robot_radius 0.46, max_vel_x 0.55, max_vel_y 0.1, a holonomic window)" in warning
    note = json.loads((out / "summary.json").read_text())["profile_note"]
    assert note.startswith("no --profile: DWAPlannerROS")
    assert note in result.stdout
    given = run("replay", DOOR, "--planner", "dwa", "--profile", PROFILES / "ridgeback_dwa.yaml",
                *SHORT, "--out", tmp_path / "given")  # fmt: skip
    assert given.exit_code == 0, given.output
    assert "no --profile" not in given.output
    assert json.loads((tmp_path / "given" / "summary.json").read_text())["profile_note"] is None


def test_a_profile_for_another_planner_is_refused():
    result = run("replay", DOOR, "--planner", "trajectory", "--profile",
                 PROFILES / "turtlebot3_burger_dwa.yaml")  # fmt: skip
    one_line_error(result, "turtlebot3_burger_dwa.yaml", "sets DWAPlannerROS (--planner dwa)",
                   "not TrajectoryPlannerROS")  # fmt: skip


def test_reversed_span_says_so():
    one_line_error(run("replay", DOOR, "--planner", "dwa", "--from", "20", "--to", "10"),
                   "--to 10.0 must be after --from 20.0 (the order is reversed)")  # fmt: skip
    one_line_error(run("replay", DOOR, "--planner", "dwa", "--from", "5", "--to", "5"),
                   "(the span is empty)")  # fmt: skip


def test_plot_replay_on_what_is_not_a_run_is_one_line(tmp_path):
    (tmp_path / "notes.txt").write_text("not a run\n")
    half = tmp_path / "half"
    half.mkdir()
    (half / "summary.json").write_text("{}\n")
    broken = tmp_path / "broken"
    broken.mkdir()
    for name in ("ticks.parquet", "summary.json", "manifest.json"):
        (broken / name).write_text("garbage\n")
    cases = [
        (tmp_path, "is not a replay folder", "ticks.parquet, summary.json, manifest.json missing"),
        (half, "half is not a replay folder", "ticks.parquet, manifest.json missing"),
        (tmp_path / "nope", "nope does not exist"),
        (tmp_path / "notes.txt", "notes.txt is a file"),
        (broken, "cannot read the replay folder", "broken"),
    ]
    for folder, *needles in cases:
        one_line_error(run("plot-replay", folder), *needles)


def _env(**extra):
    env = {k: v for k, v in os.environ.items() if k not in ("NUMBA_DISABLE_JIT", "COLUMNS")}
    return {**env, **extra}


def test_a_cold_kernel_cache_is_announced(tmp_path):
    """With an empty numba cache the replay says it compiles, before it does (then stopped)."""
    cmd = [sys.executable, "-m", "dwatune", "replay", str(DOOR), "--planner", "dwa",
           "--profile", str(PROFILES / "ridgeback_dwa.yaml"), *SHORT, "--quiet",
           "--out", str(tmp_path / "run")]  # fmt: skip
    env = _env(NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    proc = subprocess.Popen(cmd, stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True,
                            env=env)  # fmt: skip
    try:
        lines = []
        for line in proc.stderr:
            lines.append(line)
            if "compiling" in line:
                break
    finally:
        proc.kill()
        proc.wait()
    assert lines[-1] == "compiling the planner kernels (first run only)\n", lines


def test_cache_cold_looks_for_the_cache_index(tmp_path):
    code = (
        "import dwatune._jit as j, dwatune.planners.trajectory.rollout as t\n"
        "print(j.cache_cold())\n"
        "t._normalize_angle_kernel(4.0)\n"
        "print(j.cache_cold())\n"
    )
    env = _env(NUMBA_CACHE_DIR=str(tmp_path / "cache"))
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, check=True)  # fmt: skip
    assert proc.stdout.split() == ["True", "False"]
    off = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**env, "NUMBA_DISABLE_JIT": "1"}, check=True)  # fmt: skip
    assert off.stdout.split() == ["False", "False"]


def _read_all(fd, proc, limit_s=600.0):
    out = b""
    end = time.monotonic() + limit_s
    while time.monotonic() < end:
        ready, _, _ = select.select([fd], [], [], 1.0)
        if ready:
            try:
                chunk = os.read(fd, 65536)
            except OSError:  # the child closed the terminal
                break
            if not chunk:
                break
            out += chunk
        elif proc.poll() is not None:
            break
    return out.decode(errors="replace")


def test_a_warning_is_printed_above_the_progress_bar_not_into_it(tmp_path):
    """In a real terminal (a pty) a warning logged while the bar is shown starts a line."""
    main, child = pty.openpty()
    cmd = [sys.executable, "-m", "dwatune", "replay", str(DOOR), "--planner", "dwa",
           "--profile", str(PROFILES / "ridgeback_dwa.yaml"), *SHORT, "--tf-tolerance", "0.01",
           "--out", str(tmp_path / "run")]  # fmt: skip
    env = _env(COLUMNS="100", TERM="xterm")
    proc = subprocess.Popen(cmd, stdin=child, stdout=child, stderr=child, env=env)
    os.close(child)
    try:
        text = _read_all(main, proc)
    finally:
        proc.kill()
        proc.wait()
        os.close(main)
    assert proc.returncode == 0, text
    found = [m.start() for m in re.finditer("WARNING: ", text)]
    assert found, text
    for at in found:
        # Since the last return to the line's start: nothing but cursor moves and erasing.
        before = re.split("[\r\n]", text[:at])[-1]
        assert re.fullmatch(r"(\x1b\[[0-9;?]*[A-Za-z])*", before), repr(text[at - 300 : at])
    assert "ticks saw odometry older than 0.01 s" in text


@pytest.mark.parametrize("command", [["--help"], ["info", str(DOOR)]])
def test_start_up_imports_no_heavy_library(command):
    code = (
        "import sys\n"
        "from dwatune.cli.app import app\n"
        f"sys.argv = ['dwatune', *{command!r}]\n"
        "try:\n"
        "    app(prog_name='dwatune')\n"
        "except SystemExit as e:\n"
        "    assert e.code in (0, None), e.code\n"
        "print(sorted(m for m in ('numba', 'matplotlib', 'pandas') if m in sys.modules))\n"
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=_env(), check=True)  # fmt: skip
    assert proc.stdout.splitlines()[-1] == "[]", proc.stdout


def test_several_recordings_say_the_profile_warning_once(tmp_path):
    bag = ROOT / "recordings" / "door_ridgeback.bag"
    result = run("replay", DOOR, bag, "--planner", "dwa", *SHORT, "--quiet", "--out", tmp_path)
    assert result.exit_code == 0, result.output
    assert result.stderr.count("no --profile") == 1
    for name in ("door_ridgeback.mcap", "door_ridgeback.bag"):
        summary = json.loads((tmp_path / name / "summary.json").read_text())
        assert summary["profile_note"].startswith("no --profile")
