"""`dwatune simulate --out DIR` writes a simulation folder; `dwatune plot-run DIR` draws it."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from PIL import Image
from typer.testing import CliRunner

from dwatune.cli.app import app
from dwatune.simulate.runfolder import read_run
from dwatune.simulate.scenario_worlds import grid, write_map

ROOT = Path(__file__).resolve().parents[1]
STRAIGHT = "tests.plugins.straight:StraightPlanner"


def cli(*args: object) -> object:
    return CliRunner().invoke(app, [str(a) for a in args])


@pytest.fixture(scope="module")
def crash(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A simulation folder: the blind straight planner driving into a wall 1.5 m ahead (the
    plan goes round it, through the opening at y > 0.6)."""
    tmp = tmp_path_factory.mktemp("crash")
    write_map(tmp, "room", grid((-1.0, -1.5, 3.0, 1.5), 0.05, [(1.5, -1.5, 1.6, 0.6)]), 0.05,
              (-1.0, -1.5))  # fmt: skip
    profile = tmp / "straight.yaml"
    profile.write_text("robot_radius: 0.3\ndwatune: {kinematics: differential}\n")
    out = tmp / "run"
    result = cli(
        "simulate", "--map", tmp / "room.yaml", "--start", "0,0,0", "--goal", "2.5,0",
        "--planner", STRAIGHT, "--profile", profile, "--set", "StraightPlannerROS.lookahead=0.0",
        "--set", "StraightPlannerROS.speed=0.5", "--timeout", "10", "--out", out,
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    return out


def test_simulate_out_writes_the_trace_world_and_outcome(crash: Path) -> None:
    trace = pd.read_parquet(crash / "trace.parquet")
    assert list(trace.columns[:4]) == ["time_s", "x", "y", "yaw"]
    assert {"cmd_vx", "cmd_vy", "cmd_omega", "vx", "odom_x", "status"} <= set(trace.columns)
    assert trace["status"].iloc[-1] == "collided"
    # The last row is where the footprint (0.3 m round) met the wall at x = 1.5.
    assert 1.5 - 0.3 - 0.05 < trace["x"].iloc[-1] < 1.5
    assert np.all(np.diff(trace["time_s"]) > 0)
    doc = json.loads((crash / "outcome.json").read_text())
    assert doc["outcome"]["status"] == "collided"
    assert doc["planner"] == STRAIGHT
    run = read_run(crash)
    assert run.world.data.shape == (60, 80)
    assert run.plan.shape[1] == 3
    assert run.footprint.shape[1] == 2
    np.testing.assert_allclose(run.goal[:2], [2.5, 0.0])


def test_plot_run_draws_a_png(crash: Path, tmp_path: Path) -> None:
    result = cli("plot-run", crash)
    assert result.exit_code == 0, result.output
    target = crash / "run.png"
    assert result.stdout.strip() == f"wrote {target}"
    with Image.open(target) as img:
        assert img.format == "PNG"
        pixels = np.asarray(img.convert("RGB"))
    # The collision cross is drawn in matplotlib's tab:red (214, 39, 40).
    red = np.all(np.abs(pixels.astype(int) - [214, 39, 40]) < 12, axis=2)
    assert red.sum() > 30
    dense = tmp_path / "dense.png"
    assert cli("plot-run", crash, "--out", dense, "--every", "0.25").exit_code == 0
    assert dense.stat().st_size > 0


def test_plot_run_errors_are_one_line(crash: Path, tmp_path: Path) -> None:
    result = cli("plot-run", tmp_path / "nowhere")
    assert result.exit_code == 2
    assert "no such simulation folder" in result.stderr
    partial = tmp_path / "partial"
    partial.mkdir()
    (partial / "trace.parquet").write_bytes((crash / "trace.parquet").read_bytes())
    result = cli("plot-run", partial)
    assert result.exit_code == 2
    assert "no world.npz" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
    result = cli("plot-run", crash, "--every", "0")
    assert result.exit_code == 2
    assert "--every must be positive" in result.stderr
