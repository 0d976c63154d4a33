"""Profiles: move_base files resolve to typed parameters with provenance, as the originals read."""

import math
from pathlib import Path

import pytest

from dwatune.costmap.params import CostmapParams
from dwatune.errors import ProfileError
from dwatune.params import param_infos
from dwatune.planners.dwa.params import DWAParams
from dwatune.planners.eband.params import EBandParams
from dwatune.planners.revisited_dwa.params import RevisitedParams
from dwatune.planners.trajectory.params import TrajectoryParams
from dwatune.profiles import (
    BUILTIN_PARAMS,
    on_defaults,
    params_class,
    planner_table,
    resolve_profile,
)

ROOT = Path(__file__).parent.parent
BARN = Path(__file__).parent / "data" / "barn_params"
SHIPPED = sorted((ROOT / "profiles").glob("*.yaml"))


def _planner_of(path: Path) -> str:
    name = path.stem.removeprefix("ridgeback_").removeprefix("turtlebot3_burger_")
    assert name in BUILTIN_PARAMS, path
    return name


def write(tmp_path: Path, text: str, name: str = "p.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def test_defaults_are_the_effective_ones():
    p = resolve_profile(TrajectoryParams)
    assert p.params == TrajectoryParams()
    assert p.costmap == CostmapParams()
    assert p.controller_frequency == 20.0
    [defaults] = p.warnings  # no file: one warning says so
    assert defaults == on_defaults(p)
    assert defaults.startswith("no --profile: TrajectoryPlannerROS and the local costmap run")
    assert "(robot_radius 0.46, max_vel_x 0.55, a holonomic window)" in defaults
    # .cfg defaults win over the wrapper's C++ ones (navigation issue 212)
    assert (p.params.sim_time, p.params.vx_samples, p.params.dwa) == (1.7, 20, False)
    assert p.params.escape_reset_theta == pytest.approx(math.pi / 2)
    assert p.params.heading_scoring_timestep == 0.1
    assert p.params.y_vels == "-0.3,-0.1,0.1,-0.3"
    assert all(e.source == "default" for e in p.entries)
    # a 16-gon of robot_radius 0.46 padded by 0.01 along each axis
    assert p.footprint.vertices.shape == (16, 2)
    assert p.footprint.circumscribed_radius == pytest.approx(0.46 + 0.01 * math.sqrt(2))
    config = p.config()
    assert config.params is p.params
    assert config.sim_period == pytest.approx(0.05)


def test_ranges_match_the_cfg_files():
    t = param_infos(TrajectoryParams)
    assert t["max_vel_theta"].range == (0.0, 20.0)
    assert t["min_vel_theta"].range == (-20.0, 0.0)
    assert t["angular_sim_granularity"].range == (0.0, pytest.approx(math.pi / 2))
    assert t["xy_goal_tolerance"].range is None  # wrapper only: never clamped
    d = param_infos(DWAParams)
    assert d["max_vel_x"].range is None
    assert d["min_vel_y"].range is None
    assert d["acc_lim_x"].range == (0.0, 20.0)
    assert d["sim_time"].range == (0.0, math.inf)
    assert d["vx_samples"].range[0] == 1.0
    e = param_infos(EBandParams)
    assert e["num_iterations_eband_optimization"].range[0] == 1.0
    assert e["costmap_weight"].range == (0.0, math.inf)
    c = param_infos(CostmapParams)
    assert c["inflation_radius"].range == (0.0, 50.0)
    assert c["cost_scaling_factor"].range == (0.0, 100.0)


@pytest.mark.parametrize("path", SHIPPED, ids=lambda p: p.stem)
def test_every_shipped_profile_resolves_without_warning(path):
    p = resolve_profile(params_class(_planner_of(path)), [path])
    assert p.warnings == ()
    assert sum(e.source != "default" for e in p.entries) >= 5


def test_shipped_robots():
    ridgeback = resolve_profile(DWAParams, [ROOT / "profiles" / "ridgeback_dwa.yaml"])
    assert ridgeback.costmap.footprint == (
        (-0.48, -0.3965), (-0.48, 0.3965), (0.48, 0.3965), (0.48, -0.3965)
    )  # fmt: skip
    assert ridgeback.params.max_vel_x == 1.1
    assert ridgeback.params.max_vel_y > 0
    assert ridgeback.costmap.clearing is True
    assert (ridgeback.costmap.width, ridgeback.costmap.resolution) == (10, 0.05)
    assert (ridgeback.costmap.inflation_radius, ridgeback.costmap.cost_scaling_factor) == (
        0.55, 10.0
    )  # fmt: skip
    burger = resolve_profile(DWAParams, [ROOT / "profiles" / "turtlebot3_burger_dwa.yaml"])
    assert burger.costmap.footprint is None
    assert burger.costmap.robot_radius == 0.105
    assert burger.params.max_vel_y == burger.params.min_vel_y == 0.0
    assert burger.params.vy_samples == 1
    assert burger.controller_frequency == 10.0
    trajectory = resolve_profile(
        TrajectoryParams, [ROOT / "profiles" / "turtlebot3_burger_trajectory.yaml"]
    )
    assert trajectory.params.holonomic_robot is False


def test_barn_files_load_as_they_are():
    files = sorted(BARN.glob("*.yaml"))
    assert len(files) == 5
    p = resolve_profile(TrajectoryParams, files)
    [warning] = p.warnings
    for key in ("global_costmap", "controller_patience", "meter_scoring", "move_base_params.yaml"):
        assert key in warning
    assert p.params.path_distance_bias == 0.75
    assert p.entry("TrajectoryPlannerROS.path_distance_bias").key.endswith("pdist_scale")
    assert p.params.goal_distance_bias == 1.0
    assert p.params.meter_scoring is True
    assert p.params.holonomic_robot is False
    assert p.costmap.footprint_padding == 0.1
    inflation = p.entry("local_costmap.inflation_radius")
    assert inflation.value == 0.30
    assert inflation.key == "inflater_layer.inflation_radius"
    assert inflation.source == f"file {BARN / 'costmap_common_params.yaml'}"
    assert p.entry("local_costmap.clearing").key == "obstacles_layer.scan.clearing"
    assert p.costmap.min_obstacle_height == -2.0
    assert p.costmap.update_frequency == 20.0
    assert p.footprint.inscribed_radius == pytest.approx(0.265)
    # the namespace's controller_frequency wins over the root's (searchParam finds it first)
    assert p.entry("controller_frequency").key == "TrajectoryPlannerROS.controller_frequency"


def test_precedence_defaults_files_inline_sets(tmp_path):
    a = write(
        tmp_path, "DWAPlannerROS: {sim_time: 1.0, vx_samples: 5}\ninflation_radius: 0.4\n", "a.yaml"
    )
    b = write(tmp_path, "DWAPlannerROS: {sim_time: 2.0}\n", "b.yaml")
    inline = {"DWAPlannerROS": {"sim_time": 3.0}, "footprint_padding": 0.05}
    p = resolve_profile(DWAParams, [a, b])
    assert p.params.sim_time == 2.0
    assert p.params.vx_samples == 5
    assert p.entry("DWAPlannerROS.sim_time").source == f"file {b}"
    p = resolve_profile(DWAParams, [a, b], inline=inline, inline_name="tick.yaml")
    assert p.params.sim_time == 3.0
    assert p.entry("DWAPlannerROS.sim_time").source == "tick.yaml"
    assert p.costmap.footprint_padding == 0.05
    sets = [
        "DWAPlannerROS.sim_time=4",
        "controller_frequency=10",
        "local_costmap.inflation_radius=0.3",
    ]
    p = resolve_profile(DWAParams, [a, b], sets, inline=inline)
    assert p.params.sim_time == 4.0
    assert isinstance(p.params.sim_time, float)
    assert p.controller_frequency == 10.0
    assert p.config().sim_period == pytest.approx(0.1)
    assert p.costmap.inflation_radius == 0.3
    assert {
        e.source for e in p.entries if e.name in {"controller_frequency", "DWAPlannerROS.sim_time"}
    } == {"--set"}
    assert (
        resolve_profile(DWAParams, sets=["footprint_padding=0.02"]).costmap.footprint_padding
        == 0.02
    )
    # of two --set the later wins; a --set beats a more specific key in a file
    p = resolve_profile(DWAParams, sets=["DWAPlannerROS.sim_time=1", "DWAPlannerROS.sim_time=5"])
    assert p.params.sim_time == 5.0
    layered = write(tmp_path, "inflation_layer: {inflation_radius: 0.7}\n", "c.yaml")
    assert resolve_profile(DWAParams, [layered]).costmap.inflation_radius == 0.7
    p = resolve_profile(DWAParams, [layered], ["inflation_radius=0.2"])
    assert p.costmap.inflation_radius == 0.2


def test_specific_keys_win_over_general_ones(tmp_path):
    common = write(
        tmp_path,
        "obstacle_range: 2.0\nplugins:\n- {name: obs, type: 'costmap_2d::VoxelLayer'}\n"
        "- {name: infl, type: 'costmap_2d::InflationLayer'}\n"
        "obs: {obstacle_range: 2.2, observation_sources: front rear,"
        " front: {obstacle_range: 2.4, clearing: true}, rear: {clearing: false}}\n"
        "infl: {inflation_radius: 0.35}\n",
        "common.yaml",
    )
    # a later file's general key does not override the layer's own block
    later = write(
        tmp_path, "local_costmap: {obstacle_range: 9.0, inflation_radius: 0.9}\n", "l.yaml"
    )
    p = resolve_profile(TrajectoryParams, [common, later])
    assert p.costmap.obstacle_range == 2.4
    assert p.costmap.clearing is True
    assert p.costmap.inflation_radius == 0.35
    assert p.warnings == ()


def test_old_style_observation_sources_at_the_costmap_level(tmp_path):
    path = write(
        tmp_path,
        "observation_sources: laser\nlaser: {topic: scan, marking: false, clearing: true}\n"
        "local_costmap: {width: 6.0, height: 4}\n",
    )
    p = resolve_profile(TrajectoryParams, [path])
    assert (p.costmap.marking, p.costmap.clearing) == (False, True)
    assert (p.costmap.width, p.costmap.height) == (6, 4)
    assert isinstance(p.costmap.width, int)
    assert p.warnings == ()


def test_aliases_map_to_the_ros_name_which_wins(tmp_path):
    old = write(
        tmp_path, "TrajectoryPlannerROS: {gdist_scale: 0.5, min_in_place_rotational_vel: 0.2}\n"
    )
    p = resolve_profile(TrajectoryParams, [old])
    assert (p.params.goal_distance_bias, p.params.min_in_place_vel_theta) == (0.5, 0.2)
    both = write(
        tmp_path, "TrajectoryPlannerROS: {pdist_scale: 0.9, path_distance_bias: 0.4}\n", "b.yaml"
    )
    assert resolve_profile(TrajectoryParams, [both]).params.path_distance_bias == 0.4
    # across files too: the parameter server holds both names, the ROS one is read
    later_alias = write(tmp_path, "TrajectoryPlannerROS: {pdist_scale: 0.9}\n", "c.yaml")
    first = write(tmp_path, "TrajectoryPlannerROS: {path_distance_bias: 0.4}\n", "d.yaml")
    assert resolve_profile(TrajectoryParams, [first, later_alias]).params.path_distance_bias == 0.4
    assert (
        resolve_profile(
            TrajectoryParams, [first], ["TrajectoryPlannerROS.pdist_scale=0.9"]
        ).params.path_distance_bias
        == 0.9
    )


def test_names_the_original_does_not_load_warn_and_change_nothing(tmp_path):
    path = write(tmp_path, "DWAPlannerROS: {max_rot_vel: 2.75, latch_xy_goal_tolerance: true}\n")
    p = resolve_profile(DWAParams, [path])
    assert p.params.max_vel_theta == 1.0
    assert p.params.latch_xy_goal_tolerance is False
    assert len(p.warnings) == 2
    assert "max_rot_vel has no effect" in p.warnings[0]
    assert "max_vel_theta" in p.warnings[0]
    assert "root" in p.warnings[1]
    root = write(tmp_path, "latch_xy_goal_tolerance: true\n", "root.yaml")
    assert resolve_profile(DWAParams, [root]).params.latch_xy_goal_tolerance is True
    backup = write(tmp_path, "TrajectoryPlannerROS: {backup_vel: -0.3}\n", "t.yaml")
    p = resolve_profile(TrajectoryParams, [backup])
    assert p.params.escape_vel == -0.1
    assert "escape_vel" in p.warnings[0]
    with pytest.raises(ProfileError, match=r"--set 'DWAPlannerROS\.max_rot_vel=2'.*no effect"):
        resolve_profile(DWAParams, sets=["DWAPlannerROS.max_rot_vel=2"])


def test_values_outside_the_cfg_range_are_clamped_with_one_warning_each(tmp_path):
    path = write(
        tmp_path,
        "TrajectoryPlannerROS:\n"
        "  {min_vel_x: -0.2, min_vel_theta: 0.5, vx_samples: 0, acc_lim_x: 25}\n",
    )
    p = resolve_profile(TrajectoryParams, [path])
    assert (p.params.min_vel_x, p.params.min_vel_theta) == (0.0, 0.0)
    assert p.params.vx_samples == 1
    assert isinstance(p.params.vx_samples, int)
    assert p.params.acc_lim_x == 20.0
    assert len(p.warnings) == 4
    assert all(str(path) in w and "clamped" in w for w in p.warnings)
    [min_x] = [w for w in p.warnings if "TrajectoryPlannerROS.min_vel_x" in w]
    assert "-0.2 is outside the .cfg range [0, 20]; clamped to 0.0" in min_x
    # a value overridden later is not warned about
    fixed = resolve_profile(TrajectoryParams, [path], ["TrajectoryPlannerROS.vx_samples=3"])
    assert len(fixed.warnings) == 3
    assert fixed.params.vx_samples == 3


def test_misspelt_key_of_the_planner_is_an_error_with_a_suggestion(tmp_path):
    path = write(tmp_path, "DWAPlannerROS:\n  max_vel_thetta: 1.0\n")
    with pytest.raises(
        ProfileError, match=r"p\.yaml: DWAPlannerROS\.max_vel_thetta.*'max_vel_theta'"
    ):
        resolve_profile(DWAParams, [path])
    with pytest.raises(ProfileError, match="did you mean 'vth_samples'"):
        resolve_profile(DWAParams, sets=["DWAPlannerROS.vth_sample=3"])


def test_type_errors_name_file_key_expected_and_found(tmp_path):
    cases = [
        (
            "TrajectoryPlannerROS: {sim_time: fast}\n",
            "TrajectoryPlannerROS.sim_time: expected a number, found 'fast'",
        ),
        ("TrajectoryPlannerROS: {holonomic_robot: 1}\n", "expected true or false, found 1"),
        ("TrajectoryPlannerROS: {vx_samples: '7'}\n", "expected an integer"),
        ("TrajectoryPlannerROS: {y_vels: [-0.3, 0.3]}\n", "y_vels: expected a string"),
        ("TrajectoryPlannerROS: {occdist_scale: 1e-3}\n", "write it with a '.'"),
        ("TrajectoryPlannerROS: 3\n", "expected a mapping of TrajectoryPlannerROS"),
        ("footprint: [[0, 0], [1, 1]]\n", "footprint: expected at least 3 [x, y] points"),
        (
            "local_costmap: {inflation_radius: [1]}\n",
            "local_costmap.inflation_radius: expected a number",
        ),
        ("controller_frequency: ten\n", "controller_frequency: expected a number"),
        ("plugins: obstacle_layer\n", "plugins: expected a list of {name"),
    ]
    for text, needle in cases:
        path = write(tmp_path, text)
        with pytest.raises(ProfileError) as info:
            resolve_profile(TrajectoryParams, [path])
        assert str(path) in str(info.value)
        assert needle in str(info.value)


def test_footprint_as_a_string_and_rounded_integers(tmp_path):
    path = write(
        tmp_path,
        "footprint: '[[-0.5, -0.4], [-0.5, 0.4], [0.5, 0.4], [0.5, -0.4]]'\n"
        "footprint_padding: 0.0\n"
        "DWAPlannerROS: {vx_samples: 4.0, vy_samples: 2.5}\n",
    )
    p = resolve_profile(DWAParams, [path])
    assert p.footprint.vertices.tolist() == [[-0.5, -0.4], [-0.5, 0.4], [0.5, 0.4], [0.5, -0.4]]
    assert (p.params.vx_samples, p.params.vy_samples) == (4, 3)
    [warning] = p.warnings  # 4.0 is an integer; 2.5 rounds half up, as roscpp does
    assert "vy_samples" in warning
    assert "3 is used" in warning


def test_yaml_and_file_errors_name_the_file(tmp_path):
    bad = write(tmp_path, "DWAPlannerROS:\n  sim_time: 1.0\n   vx_samples: 3\n")
    with pytest.raises(ProfileError, match=r"p\.yaml line 3: not valid YAML"):
        resolve_profile(DWAParams, [bad])
    with pytest.raises(ProfileError, match=r"missing\.yaml: no such file"):
        resolve_profile(DWAParams, [tmp_path / "missing.yaml"])
    listed = write(tmp_path, "- DWAPlannerROS\n", "list.yaml")
    with pytest.raises(ProfileError, match=r"list\.yaml: the top level must be a mapping"):
        resolve_profile(DWAParams, [listed])
    assert resolve_profile(DWAParams, [write(tmp_path, "", "empty.yaml")]).warnings == ()


@pytest.mark.parametrize(
    ("text", "needle"),
    [
        ("sim_time", "expected KEY=VALUE"),
        ("=3", "expected KEY=VALUE"),
        ("DWAPlannerROS.sim_time=", "no VALUE"),
        ("DWAPlannerROS..sim_time=1", "dot-separated"),
        ("DWAPlannerROS.sim_time=[1, 2", "not a YAML scalar or list"),
        ("DWAPlannerROS.sim_time={a: 1}", "must be a number"),
        ("DWAPlannerROS.sim_time=slow", "expected a number, found 'slow'"),
        ("sim_time=2.0", "did you mean DWAPlannerROS.sim_time?"),
        ("TrajectoryPlannerROS.sim_time=2.0", "the planner replayed reads DWAPlannerROS"),
        ("local_costmap.inflation_radiuss=0.3", "did you mean local_costmap.inflation_radius?"),
        ("global_costmap.width=3", "not read by DWAPlannerROS"),
    ],
)
def test_set_errors(text, needle):
    with pytest.raises(ProfileError) as info:
        resolve_profile(DWAParams, sets=[text])
    message = str(info.value)
    assert message.startswith(f"--set {text!r}")
    assert needle in message


def test_notes_surface_the_quirks(tmp_path):
    t = resolve_profile(TrajectoryParams)
    assert "-0.3 twice" in t.entry("TrajectoryPlannerROS.y_vels").note
    assert "undefined" in t.entry("TrajectoryPlannerROS.meter_scoring").note
    d = resolve_profile(DWAParams, sets=["DWAPlannerROS.occdist_scale=0"])
    assert "footprint check off" in d.entry("DWAPlannerROS.occdist_scale").note
    assert "0.03" in d.entry("DWAPlannerROS.path_distance_bias").note  # 0.6 x 0.05
    assert "root" in d.entry("DWAPlannerROS.latch_xy_goal_tolerance").note
    barn = resolve_profile(TrajectoryParams, sorted(BARN.glob("*.yaml")))
    assert "max_vel_theta is 1.57" in barn.entry("TrajectoryPlannerROS.max_rotational_vel").note


def test_base_local_planner_mismatch_warns(tmp_path):
    path = write(tmp_path, "base_local_planner: dwa_local_planner/DWAPlannerROS\n")
    assert resolve_profile(DWAParams, [path]).warnings == ()
    [warning] = resolve_profile(TrajectoryParams, [path]).warnings
    assert "DWAPlannerROS" in warning
    assert "TrajectoryPlannerROS" in warning


def test_revisited_accepts_a_copied_trajectory_block(tmp_path):
    path = write(
        tmp_path,
        "RevisitedDWAPlannerROS:\n"
        "  {holonomic_robot: true, dwa: true, min_vel_x: -0.3, pdist_scale: 0.7}\n",
    )
    p = resolve_profile(RevisitedParams, [path])
    assert (p.params.min_vel_x, p.params.path_distance_bias) == (-0.3, 0.7)
    assert p.params.min_vel_y is None
    assert p.warnings == ()


def test_planner_table_and_params_class():
    rows = {r["name"]: r for r in planner_table()}
    assert rows["dwa"]["namespace"] == "DWAPlannerROS"
    assert rows["trajectory"]["target"] == "dwatune.planners.trajectory:TrajectoryPlanner"
    assert rows["eband"]["about"].startswith("eband_local_planner")
    assert params_class("revisited-dwa") is RevisitedParams
    plugin = params_class("tests.plugins.straight:StraightPlanner")
    assert plugin.NAMESPACE == "StraightPlannerROS"
    p = resolve_profile(plugin, sets=["StraightPlannerROS.speed=0.5"])
    assert p.params.speed == 0.5
