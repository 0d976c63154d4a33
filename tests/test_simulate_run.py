"""Closed-loop runs: outcomes, the supervisor, placement errors and the CLI."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from PIL import Image
from typer.testing import CliRunner

from dwatune.cli.app import app
from dwatune.simulate.metrics import barn_score, smoothness
from dwatune.simulate.navfn import NoPathError
from dwatune.simulate.run import PlacementError, run_simulation
from dwatune.simulate.world import OccupancyMap, load_map

ROOT = Path(__file__).resolve().parents[1]
RIDGEBACK_DWA = [
    ROOT / "profiles" / "ridgeback_dwa.yaml",
    ROOT / "profiles" / "sim" / "ridgeback.yaml",
]
STRAIGHT = "tests.plugins.straight:StraightPlanner"


def room(inner_wall: bool = False) -> OccupancyMap:
    """An 8 m x 8 m room at 5 cm from (-1, -2), walls one cell thick; with ``inner_wall``, a
    wall across it at x in [3.0, 3.1)."""
    data = np.zeros((160, 160), dtype=np.int8)
    data[0, :] = data[-1, :] = data[:, 0] = data[:, -1] = 100
    if inner_wall:
        data[:, 80:82] = 100
    return OccupancyMap(data, 0.05, np.array([-1.0, -2.0, 0.0]), "room")


def straight_profile(tmp_path: Path, patience: float = 0.5, **keys: object) -> list[Path]:
    f = tmp_path / "straight.yaml"
    extra = "".join(f"{k}: {v}\n" for k, v in keys.items())
    f.write_text(
        f"controller_patience: {patience}\n{extra}robot_radius: 0.3\n"
        "dwatune: {kinematics: differential, acceleration: [1.0, 0.0, 2.0]}\n"
    )
    return [f]


def test_dwa_reaches_a_goal_in_an_open_room() -> None:
    result = run_simulation(room(), [0.0, 2.0, 0.0], [3.0, 2.3, 0.0], "dwa", RIDGEBACK_DWA)
    o = result.outcome
    assert o.status == "succeeded", o
    assert 2.9 < o.path_length_m < 3.6
    assert 0.0 < o.time_s < 20.0
    assert o.min_clearance_m > 0.3
    assert 0.0 < o.barn_score <= 0.5  # at best twice the optimal time at 2 m/s
    assert o.recoveries == 0
    assert result.trace.status[-1] == "goal_reached"
    # The plan runs from the start to the goal.
    np.testing.assert_allclose(result.plan[-1], [3.0, 2.3, 0.0])
    assert np.hypot(*(result.plan[0, :2] - [0.0, 2.0])) < 0.1


def test_a_blind_planner_collides(tmp_path: Path) -> None:
    result = run_simulation(
        room(), [5.0, 2.0, 0.0], [6.5, 2.0], STRAIGHT, straight_profile(tmp_path),
        sets=["StraightPlannerROS.lookahead=0.0", "StraightPlannerROS.speed=0.5"],
    )  # fmt: skip
    o = result.outcome
    assert o.status == "collided", o
    assert o.min_clearance_m == 0.0
    # The wall's cells start at x = 6.95: the robot's front (0.3 m) got there.
    assert result.trace.pose[-1][0] > 6.95 - 0.3 - 0.05


def test_stuck_after_every_recovery(tmp_path: Path) -> None:
    # Facing the wall 0.4 m away: the straight planner is blocked, so no valid command.
    files = straight_profile(tmp_path)
    result = run_simulation(room(), [6.2, 2.0, 0.0], [6.2, 4.0], STRAIGHT, files)
    o = result.outcome
    assert o.status == "stuck", o
    assert o.recoveries == 4  # reset, rotation, reset, rotation
    assert "no valid command for 0.5 s" in o.reason
    yaw = np.unwrap([p[2] for p in result.trace.pose])
    assert yaw.max() - yaw.min() > 2 * 2 * np.pi - 0.5  # two full clearing rotations
    quiet = run_simulation(room(), [6.2, 2.0, 0.0], [6.2, 4.0], STRAIGHT, files, recovery=False)
    assert (quiet.outcome.status, quiet.outcome.recoveries) == ("stuck", 0)
    assert quiet.outcome.time_s < 1.0


def test_no_progress_for_the_oscillation_timeout_is_stuck(tmp_path: Path) -> None:
    files = straight_profile(
        tmp_path, patience=100.0, oscillation_timeout=1.0, recovery_behavior_enabled="false"
    )
    result = run_simulation(room(), [6.2, 2.0, 0.0], [6.2, 4.0], STRAIGHT, files)
    assert result.outcome.status == "stuck"
    assert "no progress of 0.5 m in 1 s" in result.outcome.reason
    assert 1.0 < result.outcome.time_s < 1.2


def test_timeout(tmp_path: Path) -> None:
    result = run_simulation(
        room(), [0.0, 2.0, 0.0], [6.0, 2.0], STRAIGHT, straight_profile(tmp_path),
        sets=["StraightPlannerROS.speed=0.1"], timeout_s=2.0,
    )  # fmt: skip
    assert result.outcome.status == "timed_out"
    assert result.outcome.time_s == pytest.approx(1.95)
    assert result.outcome.path_length_m == pytest.approx(0.1 * 2.0 - 0.1**2 / 2, abs=0.01)


@pytest.mark.parametrize(
    ("start", "goal", "error", "match"),
    [
        ([9.0, 2.0, 0.0], [3.0, 2.0], PlacementError, r"the start \(9, 2\) is off the map"),
        (
            [0.0, 2.0, 0.0],
            [3.0, -1.99],
            PlacementError,
            r"the goal \(3, -1.99\) is inside an obstacle",
        ),
        (
            [-0.8, 2.0, 0.0],
            [2.0, 2.0],
            PlacementError,
            "footprint at start .* overlaps an obstacle",
        ),
        ([0.0, 2.0, 0.0], [5.0, 2.0], NoPathError, r"no path .* to the goal \(5, 2\)"),
        ([0.0, 2.0, 0.0], [2.7, 2.0], NoPathError, "within the robot's inscribed radius"),
    ],
)
def test_placement_and_path_errors(
    start: list[float], goal: list[float], error: type, match: str
) -> None:
    with pytest.raises(error, match=match):
        run_simulation(room(inner_wall=True), start, goal, "dwa", RIDGEBACK_DWA)


def test_barn_score_and_smoothness() -> None:
    assert barn_score(True, 10.0, 10.0) == pytest.approx(5.0 / 10.0)
    assert barn_score(True, 5.0, 10.0) == pytest.approx(0.5)  # clipped at twice the optimum
    assert barn_score(True, 100.0, 10.0) == pytest.approx(5.0 / 40.0)
    assert barn_score(False, 10.0, 10.0) == 0.0
    v = np.array([[0.0, 0.0, 0.0], [0.1, 0.0, 0.0], [0.3, 0.0, 0.1]])
    acc, jerk, acc_w, jerk_w = smoothness(v, 0.1)
    assert (acc, jerk) == pytest.approx((1.5, 10.0))
    assert (acc_w, jerk_w) == pytest.approx((0.5, 10.0))


def write_room(folder: Path) -> Path:
    img = np.full((160, 160), 255, dtype=np.uint8)
    img[0, :] = img[-1, :] = img[:, 0] = img[:, -1] = 0
    Image.fromarray(img, "L").save(folder / "room.pgm")
    (folder / "room.yaml").write_text(
        "image: room.pgm\nresolution: 0.05\norigin: [-1.0, -2.0, 0.0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n"
    )
    assert load_map(folder / "room.yaml").data.shape == (160, 160)
    return folder / "room.yaml"


def test_cli_prints_the_outcome(tmp_path: Path) -> None:
    args = ["simulate", "--map", str(write_room(tmp_path)), "--start", "0,2,0", "--goal", "3,2.3,0"]
    args += ["--planner", "dwa", *(a for p in RIDGEBACK_DWA for a in ("--profile", str(p)))]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    assert "outcome        succeeded" in result.output
    assert "BARN score" in result.output
    as_json = CliRunner().invoke(app, [*args, "--json"])
    assert '"status": "succeeded"' in as_json.output


@pytest.mark.parametrize(
    ("change", "match"),
    [
        (["--goal", "3"], "--goal '3': expected x,y or x,y,yaw"),
        (["--start", "0,2"], "--start '0,2': expected x,y,yaw"),
        (["--goal", "30,2"], r"the goal \(30, 2\) is off the map"),
        (["--map", "missing.yaml"], "no such map file"),
        (["--timeout", "0"], "--timeout must be positive"),
    ],
)
def test_cli_errors_are_one_line(tmp_path: Path, change: list[str], match: str) -> None:
    opts = {
        "--map": str(write_room(tmp_path)),
        "--start": "0,2,0",
        "--goal": "3,2",
        "--timeout": "5",
    }
    opts.update(dict(zip(change[::2], change[1::2], strict=True)))
    args = ["simulate", *(x for kv in opts.items() for x in kv), "--planner", "dwa"]
    args += [a for p in RIDGEBACK_DWA for a in ("--profile", str(p))]
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 2
    assert re.search(match, result.output), result.output
    assert len(result.output.strip().splitlines()) == 1
