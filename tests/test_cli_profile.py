"""`dwatune profile show` and `dwatune planners` as a user meets them."""

import json
from pathlib import Path

import pytest
from typer.testing import CliRunner

from dwatune.cli.app import app

runner = CliRunner()
ROOT = Path(__file__).parent.parent
BARN = Path(__file__).parent / "data" / "barn_params"


def run(*args):
    return runner.invoke(app, [str(a) for a in args], env={"COLUMNS": "200"})


def one_line_error(result, *needles):
    assert result.exit_code == 2, result.output
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1, result.stderr
    assert "Traceback" not in result.output
    for needle in needles:
        assert needle in lines[0], lines[0]


def test_show_prints_every_parameter_with_source_and_notes():
    result = run(
        "profile", "show", "--planner", "trajectory",
        "--profile", BARN / "base_local_planner_params.yaml",
        "--profile", BARN / "costmap_common_params.yaml",
        "--set", "TrajectoryPlannerROS.sim_time=2.5",
    )  # fmt: skip
    assert result.exit_code == 0, result.output
    out = result.stdout
    lines = {line.split()[0]: line for line in out.splitlines() if line.strip()}
    assert "0.75" in lines["path_distance_bias"]
    assert "base_local_planner_params.yaml as pdist_scale" in lines["path_distance_bias"]
    assert "--set" in lines["sim_time"]
    assert "2.5" in lines["sim_time"]
    assert "default" in lines["acc_lim_y"]
    assert "-0.3 twice" in lines["y_vels"]
    assert "inflater_layer.inflation_radius" in lines["inflation_radius"]
    assert "controller_frequency 20 Hz" in out
    assert "inscribed radius 0.265 m" in out
    assert "[-0.31, -0.265]" in out  # padded by 0.1
    # the costmap file's top-level meter_scoring is no costmap key: one summary warning
    warnings = result.stderr.strip().splitlines()
    assert len(warnings) == 1
    assert "meter_scoring" in warnings[0]


def test_show_json(tmp_path):
    result = run(
        "profile", "show", "--planner", "dwa", "--json", "--set", "DWAPlannerROS.vx_samples=0"
    )
    assert result.exit_code == 0, result.output
    data = json.loads(result.stdout)
    assert data["planner"] == "dwa"
    assert data["namespace"] == "DWAPlannerROS"
    params = {p["name"]: p for p in data["parameters"]}
    assert params["DWAPlannerROS.vx_samples"]["value"] == 1
    assert params["DWAPlannerROS.vx_samples"]["source"] == "--set"
    assert params["DWAPlannerROS.sim_time"]["range"] == "[0, inf]"
    assert params["local_costmap.width"]["value"] == 10
    assert data["controller_frequency"] == 20.0
    assert len(data["footprint"]["vertices"]) == 16
    assert data["footprint"]["from"] == "robot_radius"
    [defaults, warning] = data["warnings"]
    assert defaults.startswith("no --profile: DWAPlannerROS and the local costmap run on their")
    assert "clamped to 1" in warning
    assert "clamped to 1" in result.stderr
    assert "no --profile" not in result.stderr  # showing the defaults is what it is asked for


@pytest.mark.parametrize("path", sorted((ROOT / "profiles").glob("*.yaml")), ids=lambda p: p.stem)
def test_shipped_profiles_show_cleanly(path):
    planner = path.stem.removeprefix("ridgeback_").removeprefix("turtlebot3_burger_")
    result = run("profile", "show", "--planner", planner, "--profile", path)
    assert result.exit_code == 0, result.output
    assert result.stderr == ""


def test_show_bad_input_is_one_line_exit_2(tmp_path):
    misspelt = tmp_path / "bad.yaml"
    misspelt.write_text("DWAPlannerROS:\n  sim_tme: 2.0\n")
    broken = tmp_path / "broken.yaml"
    broken.write_text("DWAPlannerROS: [1, 2\n")
    typed = tmp_path / "typed.yaml"
    typed.write_text("DWAPlannerROS: {sim_time: fast}\n")
    cases = [
        (("--profile", misspelt), ("bad.yaml", "DWAPlannerROS.sim_tme", "'sim_time'")),
        (("--profile", broken), ("broken.yaml", "line 2", "not valid YAML")),
        (("--profile", typed), ("typed.yaml", "expected a number", "'fast'")),
        (("--profile", tmp_path / "none.yaml"), ("none.yaml", "no such file")),
        (("--set", "sim_time"), ("--set 'sim_time'", "KEY=VALUE")),
        (("--set", "sim_time=2"), ("did you mean DWAPlannerROS.sim_time",)),
    ]
    for args, needles in cases:
        one_line_error(run("profile", "show", "--planner", "dwa", *args), *needles)
    one_line_error(run("profile", "show", "--planner", "dwaa"), "unknown planner 'dwaa'", "'dwa'")


def test_show_a_plugin_by_module_and_class():
    result = run("profile", "show", "--planner", "tests.plugins.straight:StraightPlanner", "--json")
    assert result.exit_code == 0, result.output
    names = [p["name"] for p in json.loads(result.stdout)["parameters"]]
    assert "StraightPlannerROS.speed" in names


def test_debug_shows_the_traceback_of_a_profile_error(tmp_path):
    result = run("--debug", "profile", "show", "--planner", "dwa", "--profile", tmp_path / "x.yaml")
    assert result.exit_code == 2
    assert "Traceback" in result.stderr


def test_planners_lists_names_targets_namespaces():
    result = run("planners")
    assert result.exit_code == 0, result.output
    for text in (
        "trajectory", "TrajectoryPlannerROS",
        "dwa", "DWAPlannerROS", "eband", "EBandPlannerROS", "revisited-dwa",
        "RevisitedDWAPlannerROS", "base_local_planner's TrajectoryPlanner",
    ):  # fmt: skip
        assert text in result.stdout
    data = json.loads(run("planners", "--json").stdout)
    assert {row["name"] for row in data} >= {"trajectory", "dwa", "eband", "revisited-dwa"}
    targets = {row["name"]: row["target"] for row in data}
    assert targets["trajectory"] == "dwatune.planners.trajectory:TrajectoryPlanner"


SHIPPED = sorted((ROOT / "profiles").glob("*.yaml"))


def test_every_shipped_robot_has_a_profile_per_planner():
    from dwatune.profiles import BUILTIN_PARAMS

    names = {p.stem for p in SHIPPED}
    robots = {name.rsplit("_", 1)[0] for name in names}
    assert robots == {"ridgeback", "turtlebot3_burger"}
    for robot in robots:
        assert {f"{robot}_{planner}" for planner in BUILTIN_PARAMS} <= names, robot


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_shipped_profiles_build_their_planner(path):
    from dwatune.planners.base import build_planner, load_planner
    from dwatune.profiles import resolve_profile

    planner = path.stem.rsplit("_", 1)[1]
    cls = load_planner(planner)
    profile = resolve_profile(cls.Params, [path])
    assert profile.warnings == ()
    assert build_planner(cls, profile.config()) is not None
    # Every value says where it comes from: a header naming the sources.
    assert "Where the values come from" in path.read_text().split("\n\n", 1)[0]


def test_a_profile_for_another_planner_is_an_error_naming_both(tmp_path):
    dwa = ROOT / "profiles" / "turtlebot3_burger_dwa.yaml"
    one_line_error(
        run("profile", "show", "--planner", "trajectory", "--profile", dwa),
        "turtlebot3_burger_dwa.yaml sets DWAPlannerROS (--planner dwa)",
        "but not TrajectoryPlannerROS, the namespace this planner reads",
    )
    costmap_only = tmp_path / "costmap.yaml"
    costmap_only.write_text("robot_radius: 0.2\n")
    both = tmp_path / "both.yaml"
    both.write_text("TrajectoryPlannerROS: {max_vel_x: 0.3}\n")
    # A costmap file with it, or a second file with this planner's block, is fine.
    for extra in ([costmap_only], [dwa, both]):
        args = [a for p in extra for a in ("--profile", p)]
        result = run("profile", "show", "--planner", "trajectory", *args)
        assert result.exit_code == 0, result.output
