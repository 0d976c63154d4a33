"""``dwatune tick``: one planning cycle from a file, as a user reproduces a decision."""

import json

import numpy as np
import pytest
import yaml
from PIL import Image
from typer.testing import CliRunner

from dwatune.cli.app import app
from dwatune.planners.base import available, load_planner
from dwatune.tickfile import load_tick_file
from tests.plugins.straight import StraightPlanner

runner = CliRunner()
PLUGIN = "tests.plugins.straight:StraightPlanner"
FOOTPRINT = [[-0.48, -0.3965], [-0.48, 0.3965], [0.48, 0.3965], [0.48, -0.3965]]


def run(*args):
    return runner.invoke(app, [str(a) for a in args])


def write_tick(tmp_path, grid, name="tick.yaml", **extra):
    np.save(tmp_path / "costmap.npy", grid)
    doc = {
        "costmap": {"file": "costmap.npy", "resolution": 0.05, "origin": [-2.0, -2.0]},
        "footprint": FOOTPRINT,
        "footprint_padding": 0.01,
        "pose": [0.0, 0.0, 0.0],
        "velocity": [0.0, 0.0, 0.0],
        "plan": [[0.0, 0.0], [1.0, 0.0]],
        "controller_frequency": 20.0,
        **extra,
    }
    path = tmp_path / name
    path.write_text(yaml.safe_dump(doc))
    return path


def free(n=80):
    return np.zeros((n, n), dtype=np.uint8)


def test_builtins_register_through_the_entry_point_group():
    assert {"trajectory", "dwa", "eband", "revisited-dwa"} <= set(available())
    for name in ("trajectory", "dwa", "eband", "revisited-dwa"):
        assert load_planner(name).name == name


def test_plugin_from_a_module_path_runs_with_its_own_namespace(tmp_path):
    path = write_tick(tmp_path, free(), params={"StraightPlannerROS": {"speed": 0.4}})
    result = run(
        "tick", path, "--planner", PLUGIN, "--json", "--set", "StraightPlannerROS.lookahead=0.3"
    )
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert data["command"] == {"vx": 0.4, "vy": 0.0, "omega": 0.0}
    assert data["status"] == "ok"
    assert data["mode"] == "straight"


def test_plugin_decision_sees_the_costmap_in_row_major_layout(tmp_path):
    grid = free()
    # origin -2 m, 0.05 m cells: 0.5 m ahead of (0, 0) is cell (50, 40), row 40.
    grid[40, 50] = 254
    path = write_tick(tmp_path, grid)
    result = run("tick", path, "--planner", PLUGIN, "--json")
    assert result.exit_code == 0, result.output
    assert json.loads(result.stdout)["status"] == "no_valid_trajectory"


def test_state_file_chains_ticks(tmp_path):
    path = write_tick(tmp_path, free())
    state = tmp_path / "state.json"
    for expected in (1, 2, 3):
        result = run("tick", path, "--planner", PLUGIN, "--state", state)
        assert result.exit_code == 0, result.output
        assert json.loads(state.read_text()) == {"ticks": expected}


def test_raw_costmap_file_needs_its_size(tmp_path):
    grid = free(40)
    grid[5, 7] = 254
    grid.tofile(tmp_path / "grid.raw")
    doc = {
        "costmap": {
            "file": "grid.raw",
            "size_x": 40,
            "size_y": 40,
            "resolution": 0.1,
            "origin": [1.0, 2.0],
        },
        "pose": [2.0, 3.0, 0.5],
        "robot_radius": 0.2,
    }
    path = tmp_path / "raw.yaml"
    path.write_text(yaml.safe_dump(doc))
    tick = load_tick_file(path)
    assert tick.input.costmap.data[5, 7] == 254
    assert (tick.input.costmap.origin_x, tick.input.costmap.origin_y) == (1.0, 2.0)
    assert tick.input.plan is None
    assert tick.params == {"robot_radius": 0.2}
    doc["costmap"]["size_x"] = 41
    path.write_text(yaml.safe_dump(doc))
    result = run("tick", path, "--planner", PLUGIN)
    assert result.exit_code == 2
    assert "1600 bytes, expected size_x * size_y = 1640" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_pgm_costmap_top_row_is_the_highest_y(tmp_path):
    image = np.zeros((30, 20), dtype=np.uint8)
    image[0, 3] = 254
    Image.fromarray(image).save(tmp_path / "grid.pgm")
    path = tmp_path / "pgm.yaml"
    path.write_text(
        yaml.safe_dump({"costmap": {"file": "grid.pgm", "resolution": 0.05}, "pose": [0, 0, 0]})
    )
    data = load_tick_file(path).input.costmap.data
    assert data.shape == (30, 20)
    assert data[29, 3] == 254
    assert np.count_nonzero(data) == 1


@pytest.mark.parametrize(
    ("change", "message"),
    [
        ({"pose": None}, "'pose' is missing"),
        ({"velocity": [0, 0]}, "'velocity' must be 3 finite numbers"),
        ({"plan": [[0, 0, 0, 0]]}, "plan' points must be [x, y] or [x, y, yaw]"),
        ({"colour": "red"}, "unknown key(s) colour"),
        ({"costmap": {"file": "nope.npy", "resolution": 0.05}}, "nope.npy does not exist"),
    ],
)
def test_bad_tick_files_are_one_line_and_exit_2(tmp_path, change, message):
    path = write_tick(tmp_path, free())
    doc = yaml.safe_load(path.read_text())
    for key, value in change.items():
        if value is None:
            del doc[key]
        else:
            doc[key] = value
    path.write_text(yaml.safe_dump(doc))
    result = run("tick", path, "--planner", PLUGIN)
    assert result.exit_code == 2
    assert message in result.stderr
    assert "Traceback" not in result.output


def test_unknown_planner_lists_the_available_ones(tmp_path):
    path = write_tick(tmp_path, free())
    result = run("tick", path, "--planner", "dwaa")
    assert result.exit_code == 2
    assert "unknown planner 'dwaa' (did you mean 'dwa'?)" in result.stderr
    for name in ("trajectory", "dwa", "eband", "revisited-dwa"):
        assert name in result.stderr


def test_a_module_without_the_class_is_a_planner_error(tmp_path):
    path = write_tick(tmp_path, free())
    result = run("tick", path, "--planner", "tests.plugins.straight:Nope")
    assert result.exit_code == 2
    assert "has no 'Nope'" in result.stderr


def test_plugin_class_satisfies_the_protocol():
    assert load_planner(PLUGIN) is StraightPlanner


def test_json_samples_name_what_rejected_each_one(tmp_path):
    # A wall across the robot's way: dwa's obstacle critic rejects the samples that reach it.
    grid = free()
    grid[:, 61:64] = 254
    path = write_tick(tmp_path, grid, velocity=[0.3, 0.0, 0.0])
    result = run("tick", path, "--planner", "dwa", "--json", "--samples")
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    reasons = data["samples"]["reason"]
    assert len(reasons) == data["samples_tried"]
    kept = [r for r, s in zip(reasons, data["samples"]["status"], strict=True) if s == "kept"]
    assert kept
    assert set(kept) == {"kept"}
    assert data["rejected_by"]["collision"] > 0
    tally = {name: reasons.count(name) for name in set(reasons) - {"kept"}}
    assert tally == {k: v for k, v in data["rejected_by"].items() if v}
    assert sum(data["rejected_by"].values()) + len(kept) == data["samples_tried"]
