"""The tick engine: prepared inputs planned many times equal fresh replays; every rejected sample
is attributed to its reason."""

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dwatune.engine import REJECTIONS, CostmapSequence, Engine
from dwatune.planners.base import load_planner
from dwatune.profiles import resolve_profile
from dwatune.replay import ReplayOptions, open_for_replay, prepare_inputs, run_config, run_replay
from dwatune.types import Cost, Costmap, Frame, Path2D
from tests import golden, scenes

DOOR = golden.RECORDINGS / "door_ridgeback.bag"
# The door passage, read half a second at a time (windows and their seams are exercised).
OPTIONS = ReplayOptions(start_s=4.0, end_s=9.0, window_s=0.5)
CONFIGS = [
    {},
    {"DWAPlannerROS.sim_time": 1.0},
    {"DWAPlannerROS.vx_samples": 6, "DWAPlannerROS.sim_time": 2.2},
    {"DWAPlannerROS.path_distance_bias": 8.0},
    {"DWAPlannerROS.path_distance_bias": 60.0, "DWAPlannerROS.vx_samples": 12},
]


def _values(manifest):
    return {k: v["value"] for k, v in manifest["profile"].items()}


def _sets(values):
    return [f"{k}={v}" for k, v in values.items()]


@pytest.fixture(scope="module")
def door():
    return open_for_replay([DOOR], OPTIONS)


@pytest.fixture(scope="module")
def base():
    return resolve_profile(load_planner("dwa").Params, [golden.profile("dwa")])


@pytest.mark.parametrize("memory_mb", [512.0, 0.0])
def test_five_configurations_through_prepared_inputs_equal_five_fresh_replays(
    door, base, memory_mb
):
    # memory_mb 0 spills every prepared window to a file and reads it back (two configurations
    # are enough for that).
    configs = CONFIGS if memory_mb else CONFIGS[:2]
    decided = set()
    with prepare_inputs(door, base, OPTIONS, memory_mb=memory_mb) as prepared:
        assert bool(prepared._spilled) == (memory_mb == 0.0)
        for values in configs:
            variant = base.with_values(values)
            assert prepared.shares(variant)
            shared = run_config(prepared, "dwa", variant)
            fresh = run_replay([DOOR], "dwa", [golden.profile("dwa")], _sets(values), OPTIONS)
            assert len(shared.ticks) == len(fresh.ticks) == 101
            assert golden.digests(shared.ticks) == golden.digests(fresh.ticks)
            assert _values(shared.manifest) == _values(fresh.manifest)
            mine, theirs = shared.obstacles.grid(), fresh.obstacles.grid()
            assert np.array_equal(mine[0], theirs[0])
            assert mine[1:] == theirs[1:]
            assert shared.manifest["recordings"] == fresh.manifest["recordings"]
            decided.add(golden.digests(fresh.ticks)["cmd_vx"])
    # The configurations decide differently (the comparison above is not vacuous).
    assert len(decided) == len(configs)


def test_another_costmap_key_shares_no_costmap_and_still_equals_a_fresh_replay(door, base):
    values = {"local_costmap.inflation_radius": 0.3, "DWAPlannerROS.sim_time": 1.2}
    variant = base.with_values(values)
    assert variant.costmap_key() != base.costmap_key()
    with prepare_inputs(door, base, OPTIONS) as prepared:
        assert not prepared.shares(variant)
        shared = run_config(prepared, "dwa", variant)
    fresh = run_replay([DOOR], "dwa", [golden.profile("dwa")], _sets(values), OPTIONS)
    assert golden.digests(shared.ticks) == golden.digests(fresh.ticks)
    same_costmap = run_replay(
        [DOOR], "dwa", [golden.profile("dwa")], ["DWAPlannerROS.sim_time=1.2"], OPTIONS
    )
    assert golden.digests(shared.ticks) != golden.digests(same_costmap.ticks)


def test_another_controller_frequency_is_a_fresh_replay(door, base):
    variant = base.with_values({"controller_frequency": 10.0})
    with prepare_inputs(door, base, OPTIONS) as prepared:
        assert not prepared.shares(variant)
        shared = run_config(prepared, "dwa", variant)
    fresh = run_replay([DOOR], "dwa", [golden.profile("dwa")], ["controller_frequency=10"], OPTIONS)
    assert len(shared.ticks) == 51
    assert golden.digests(shared.ticks) == golden.digests(fresh.ticks)


def test_the_prepared_key_names_the_recording_and_the_costmap(door, base):
    with prepare_inputs(door, base, OPTIONS) as prepared:
        key = prepared.key
    assert key.recording == door.files.key
    assert key.costmap == base.costmap_key()
    assert door.files.files[0].sha256 == golden_sha256(DOOR)


def golden_sha256(path):
    import hashlib

    return hashlib.sha256(path.read_bytes()).hexdigest()


@pytest.mark.parametrize("planner", golden.PLANNERS)
def test_rejections_add_up_on_every_tick_of_a_replay(planner):
    result = run_replay([DOOR], planner, [golden.profile(planner)], options=OPTIONS)
    ticks = result.ticks
    assert set(REJECTIONS) <= set(ticks.columns)
    tally = ticks[list(REJECTIONS)].sum(axis=1)
    assert (tally == ticks["samples_tried"] - ticks["samples_kept"]).all()
    total = result.summary["rejected_samples"]
    assert sum(total.values()) == int((ticks["samples_tried"] - ticks["samples_kept"]).sum())
    if planner != "eband":
        assert total["collision"] > 0  # the door's jambs
    # Skipped samples (never rolled out) are not counted collision-free.
    illegal = ticks[[f"rejected_{r}" for r in ("collision", "off_map", "no_path", "oscillation")]]
    unjudged = illegal.sum(axis=1) + ticks["rejected_skipped"]
    assert (ticks["samples_collision_free"] == ticks["samples_within_limits"] - unjudged).all()
    if planner == "revisited-dwa":
        assert total["skipped"] > 0


def test_a_planner_that_resets_the_costmap_gets_its_own_and_equals_a_fresh_replay(tmp_path):
    from tests.test_eband_reset import PROFILE, standing_recording

    rec = standing_recording(tmp_path / "post.mcap")
    (tmp_path / "eband.yaml").write_text(PROFILE)
    profile = resolve_profile(load_planner("eband").Params, [tmp_path / "eband.yaml"])
    opts = ReplayOptions()
    with prepare_inputs(open_for_replay([rec], opts), profile, opts) as prepared:
        assert prepared.shares(profile)
        first = run_config(prepared, "eband", profile)
        again = run_config(prepared, "eband", profile)
    fresh = run_replay([rec], "eband", [tmp_path / "eband.yaml"], options=opts)
    assert fresh.summary["costmap_resets"] > 0
    assert golden.digests(first.ticks) == golden.digests(fresh.ticks)
    assert golden.digests(again.ticks) == golden.digests(fresh.ticks)


def test_prepared_costmaps_refuse_a_reset():
    costmap = Costmap(np.zeros((4, 4), np.uint8), 0.05, 0.0, 0.0, "odom")
    with pytest.raises(RuntimeError, match="cannot be reset"):
        CostmapSequence([(0, costmap, 0.0)]).reset()


SIZE = 60
SAMPLED = ("trajectory", "dwa", "revisited-dwa")


@st.composite
def scenes_(draw):
    """A random costmap (lethal blobs, inflation-like costs) and robot state near its centre."""
    data = np.zeros((SIZE, SIZE), dtype=np.uint8)
    for _ in range(draw(st.integers(0, 8))):
        x, y = draw(st.integers(0, SIZE - 4)), draw(st.integers(0, SIZE - 4))
        w, h = draw(st.integers(1, 12)), draw(st.integers(1, 12))
        data[y : y + h, x : x + w] = draw(st.sampled_from([Cost.LETHAL, 200, 120, Cost.UNKNOWN]))
    pose = np.array(
        [draw(st.floats(-0.3, 0.3)), draw(st.floats(-0.3, 0.3)), draw(st.floats(-3.1, 3.1))]
    )
    velocity = np.array(
        [draw(st.floats(-0.2, 0.8)), draw(st.floats(-0.3, 0.3)), draw(st.floats(-1.0, 1.0))]
    )
    heading = draw(st.floats(-3.1, 3.1))
    along = np.linspace(0.0, 1.3, 27)
    plan = np.stack(
        [along * np.cos(heading), along * np.sin(heading), np.full(27, heading)], axis=1
    )
    return data, pose, velocity, plan


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(scene=scenes_(), planner=st.sampled_from(SAMPLED), ticks=st.integers(1, 3))
def test_rejections_add_up_on_random_ticks(scene, planner, ticks):
    data, pose, velocity, plan = scene
    costmap = Costmap(data, 0.05, -1.5, -1.5, "odom")
    cls = load_planner(planner)
    profile = resolve_profile(cls.Params, [golden.profile(planner)])
    times = [(k + 1) * 50_000_000 for k in range(ticks)]
    source = CostmapSequence((t, costmap, 0.0) for t in times)
    engine = Engine.build(cls, profile, source, 0)
    for k, t in enumerate(times):
        frame = Frame(k, t, pose, velocity, (), Path2D(plan, "odom", 1), None, None)
        row = engine.step(frame).row
        rejected = sum(row[c] for c in REJECTIONS)
        assert rejected == row["samples_tried"] - row["samples_kept"]
        assert row["samples_tried"] > 0


def test_a_wall_ahead_attributes_the_no_valid_ticks_to_collisions(tmp_path):
    # A non-holonomic DWA (no vy) with a wall 3 cm ahead: forward motion and turns in place
    # both hit it, and it does not back up.
    path = scenes.write_scene(
        tmp_path / "blocked.bag", "ros1", wall_x=0.52, speed=0.0, duration_s=2.0
    )
    sets = ["DWAPlannerROS.max_vel_y=0", "DWAPlannerROS.min_vel_y=0"]
    result = run_replay([path], "dwa", [golden.profile("dwa")], sets)
    ticks = result.ticks
    stuck = ticks[ticks["status"] == "no_valid_trajectory"]
    assert len(stuck) == len(ticks) == 41
    # Every sample the limits let through was rejected for a collision, and only for that.
    assert (stuck["samples_kept"] == 0).all()
    assert (stuck["rejected_collision"] == stuck["samples_within_limits"]).all()
    assert (stuck["rejected_collision"] > 0).all()
    others = [c for c in REJECTIONS if c not in ("rejected_collision", "rejected_too_slow")]
    assert (stuck[others] == 0).all().all()
    summary = result.summary["rejected_samples"]
    assert summary["collision"] == int(stuck["rejected_collision"].sum())


def test_the_printed_summary_says_why_samples_were_rejected(tmp_path):
    import json

    from typer.testing import CliRunner

    from dwatune.cli.app import app

    path = scenes.write_scene(
        tmp_path / "blocked.bag", "ros1", wall_x=0.52, speed=0.0, duration_s=1.0
    )
    out = tmp_path / "run"
    args = ["replay", str(path), "--planner", "dwa", "--profile", str(golden.profile("dwa")),
            "--set", "DWAPlannerROS.max_vel_y=0", "--set", "DWAPlannerROS.min_vel_y=0",
            "--out", str(out)]  # fmt: skip
    result = CliRunner().invoke(app, args)
    assert result.exit_code == 0, result.output
    summary = json.loads((out / "summary.json").read_text())["rejected_samples"]
    total = sum(summary.values())
    [line] = [ln for ln in result.output.splitlines() if ln.startswith("rejected samples")]
    assert line.startswith(f"rejected samples {total}: too slow {summary['too_slow']} (")
    assert f"collision {summary['collision']} (" in line
    assert "off map" not in line  # reasons that rejected nothing are not listed
