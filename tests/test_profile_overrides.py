"""Profile.with_values: typed overrides checked exactly as --set strings are, without reading
any file again; costmap_key tells which overrides change the costmap."""

import pytest

from dwatune.errors import ProfileError
from dwatune.planners.dwa.params import DWAParams
from dwatune.planners.trajectory.params import TrajectoryParams
from dwatune.profiles import resolve_profile

PROFILE = (
    "DWAPlannerROS:\n  sim_time: 1.7\n  vx_samples: 8\nlocal_costmap:\n  inflation_radius: 0.55\n"
)


@pytest.fixture
def base(tmp_path):
    path = tmp_path / "p.yaml"
    path.write_text(PROFILE)
    profile = resolve_profile(DWAParams, [path])
    path.unlink()  # with_values must not read it again
    return profile


VALUES = {
    "DWAPlannerROS.sim_time": 2.5,
    "DWAPlannerROS.vx_samples": 12,
    "DWAPlannerROS.path_distance_bias": 40,
    "local_costmap.inflation_radius": 0.3,
    "controller_frequency": 10,
}


def test_typed_values_resolve_as_the_same_set_strings_do(tmp_path, base):
    path = tmp_path / "q.yaml"
    path.write_text(PROFILE)
    sets = [f"{k}={v}" for k, v in VALUES.items()]
    via_sets = resolve_profile(DWAParams, [path], sets)
    typed = base.with_values(VALUES, source="--set")
    assert typed.params == via_sets.params
    assert typed.costmap == via_sets.costmap
    assert typed.controller_frequency == via_sets.controller_frequency == 10.0
    assert [e.value for e in typed.entries] == [e.value for e in via_sets.entries]
    assert [e.source for e in typed.entries] == [e.source for e in via_sets.entries]
    assert typed.params.sim_time == 2.5
    assert isinstance(typed.params.path_distance_bias, float)
    assert typed.entry("DWAPlannerROS.sim_time").source == "--set"
    assert base.with_values(VALUES).entry("DWAPlannerROS.sim_time").source == "override"
    # The base is unchanged, and later overrides win over earlier ones.
    assert base.params.sim_time == 1.7
    again = typed.with_values({"DWAPlannerROS.sim_time": 1.1})
    assert (again.params.sim_time, again.params.vx_samples) == (1.1, 12)


def test_out_of_range_values_are_clamped_with_a_warning(base):
    p = base.with_values({"DWAPlannerROS.vx_samples": 0, "DWAPlannerROS.sim_time": -1.0})
    assert p.params.vx_samples == 1
    assert p.params.sim_time == 0.0
    clamped = [w for w in p.warnings if "clamped" in w]
    assert len(clamped) == 2
    assert any(w.startswith("override 'DWAPlannerROS.vx_samples=0'") for w in clamped)
    by_set = resolve_profile(DWAParams, sets=["DWAPlannerROS.vx_samples=0"]).warnings
    said = next(w for w in by_set if "clamped" in w).replace("--set", "override")
    assert said in base.with_values({"DWAPlannerROS.vx_samples": 0}).warnings


@pytest.mark.parametrize(
    ("values", "needle"),
    [
        ({"DWAPlannerROS.vth_sample": 3}, "did you mean 'vth_samples'"),
        ({"sim_time": 2.0}, "did you mean DWAPlannerROS.sim_time?"),
        ({"local_costmap.inflation_radiuss": 0.3}, "did you mean local_costmap.inflation_radius?"),
        ({"DWAPlannerROS.sim_time": "slow"}, "expected a number, found 'slow'"),
        ({"DWAPlannerROS.vx_samples": True}, "expected an integer"),
        ({"DWAPlannerROS..sim_time": 1.0}, "dot-separated"),
    ],
)
def test_bad_values_are_errors_as_for_set(base, values, needle):
    with pytest.raises(ProfileError) as info:
        base.with_values(values)
    [(key, value)] = values.items()
    assert str(info.value).startswith(f"override {f'{key}={value}'!r}")
    assert needle in str(info.value)


def test_costmap_key_changes_only_with_the_costmap_parameters(base):
    planner_only = base.with_values({"DWAPlannerROS.sim_time": 3.0, "controller_frequency": 5})
    assert planner_only.costmap_key() == base.costmap_key()
    assert hash(planner_only.costmap_key()) == hash(base.costmap_key())
    for values in (
        {"local_costmap.inflation_radius": 0.3},
        {"local_costmap.footprint_padding": 0.05},
        {"local_costmap.robot_radius": 0.3},
    ):
        assert base.with_values(values).costmap_key() != base.costmap_key()


def test_with_values_works_for_any_planner_namespace():
    p = resolve_profile(TrajectoryParams).with_values({"TrajectoryPlannerROS.sim_time": 2.0})
    assert p.params.sim_time == 2.0
