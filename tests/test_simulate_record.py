"""`simulate --record`: the run as a recording, and its replay planning the same commands."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from typer.testing import CliRunner

from dwatune.cli.app import app
from dwatune.recording import open_recording
from dwatune.replay import run_replay
from dwatune.simulate.run import run_simulation
from tests.test_simulate_run import ROOT, room, write_room

COMMAND = ["cmd_vx", "cmd_vy", "cmd_omega"]


def ridgeback(planner: str) -> list[Path]:
    return [ROOT / "profiles" / f"ridgeback_{planner}.yaml", ROOT / "profiles/sim/ridgeback.yaml"]


NOISY = """controller_frequency: 15.0
dwatune:
  realism: {odometry_noise: 0.05, scan_noise: 0.01, command_delay: 0.02, seed: 3}
"""


@pytest.mark.parametrize(
    ("planner", "suffix", "noisy"), [("dwa", ".bag", True), ("trajectory", ".mcap", False)]
)
def test_the_replay_of_a_recorded_run_commands_what_the_simulation_did(
    tmp_path: Path, planner: str, suffix: str, noisy: bool
) -> None:
    out = tmp_path / f"run{suffix}"
    files = ridgeback(planner)
    if noisy:  # realism knobs on, and a control period the 5 ms step does not divide
        (tmp_path / "noisy.yaml").write_text(NOISY)
        files.append(tmp_path / "noisy.yaml")
    result = run_simulation(room(), [0.0, 2.0, 0.0], [1.5, 2.3], planner, files, record=out)
    assert result.outcome.status == "succeeded", result.outcome
    sim = pd.DataFrame(result.rows)
    assert len(sim) == result.outcome.ticks
    replay = run_replay([out], planner, files)
    assert replay.stopped is None
    ticks = replay.ticks
    # Every tick the planner drove, on the same stamps, up to the last scan (10 Hz): with
    # ticks at 15 Hz the last one may come after it.
    assert len(sim) - (1 if noisy else 0) <= len(ticks) <= len(sim)
    sim = sim.iloc[: len(ticks)]
    assert ticks["stamp_ns"].tolist() == sim["stamp_ns"].tolist()
    for columns in (COMMAND, ["x", "y", "yaw", "vx", "vy", "omega"], ["status"]):
        np.testing.assert_array_equal(ticks[columns].to_numpy(), sim[columns].to_numpy())
    # The robot moved: the commands compared are not all zero.
    assert float(np.abs(sim["cmd_vx"]).max()) > 0.2


def test_the_recording_has_the_robots_topics_and_the_decisions(tmp_path: Path) -> None:
    out = tmp_path / "run.bag"
    result = run_simulation(
        room(), [0.0, 2.0, 0.0], [1.0, 2.0], "dwa", ridgeback("dwa"), record=out
    )
    rec = open_recording([out])
    assert rec.roles.odom == "/odom"
    assert rec.roles.scans == ("/scan",)
    assert (rec.roles.plan, rec.roles.cmd, rec.roles.map) == ("/plan", "/cmd_vel", "/map")
    assert rec.roles.goal == "/move_base_simple/goal"
    for topic in ("/tf", "/tf_static", "/dwatune/cmd_vel", "/dwatune/status"):
        assert rec.topics[topic].count > 0, topic
    assert rec.topics["/dwatune/status"].count == result.outcome.ticks
    assert rec.map is not None
    np.testing.assert_array_equal(rec.map.data, room().data)
    # map -> odom -> base_link -> front_laser: the last odometry pose is the true pose.
    last = result.trace.pose[-1]
    odom = rec.require_odom()
    in_map = rec.tf.lookup("map", "base_link", int(odom.t[-1]))
    np.testing.assert_allclose(in_map, last, atol=1e-9)
    assert rec.goal is not None
    np.testing.assert_allclose(rec.goal.stream.poses[0][0, :2], [1.0, 2.0])


def test_cli_record_and_its_errors(tmp_path: Path) -> None:
    args = ["simulate", "--map", str(write_room(tmp_path)), "--start", "0,2,0", "--goal", "1,2"]
    args += ["--planner", "dwa", *(a for p in ridgeback("dwa") for a in ("--profile", str(p)))]
    out = tmp_path / "run.mcap"
    result = CliRunner().invoke(app, [*args, "--record", str(out)])
    assert result.exit_code == 0, result.output
    assert out.stat().st_size > 0
    assert f"recording      {out}" in result.output
    for bad, match in ((out, "exists already"), (tmp_path / "run.db3", "expected a .bag or .mcap")):
        again = CliRunner().invoke(app, [*args, "--record", str(bad)])
        assert again.exit_code == 2
        assert match in again.output
        assert len(again.output.strip().splitlines()) == 1
