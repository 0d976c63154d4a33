"""eband's setPlan retry on a cleared costmap (EBandPlannerROS::setPlan, resetLayers).

A plan through an obstacle cannot become a band; the original clears the local costmap, sets the
plan on the cleared map and drives that cycle; the next costmap update marks the obstacle again
from the scans, the band fails on it, and the cycle after resets again.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml
from typer.testing import CliRunner

from dwatune.cli.app import app
from dwatune.costmap import LocalCostmap, RecordedCostmaps
from dwatune.costmap.params import CostmapParams
from dwatune.footprint import Footprint
from dwatune.planners.base import PlannerConfig
from dwatune.planners.eband import EBandPlanner
from dwatune.planners.eband.params import EBandParams
from dwatune.recording.streams import GridMessage
from dwatune.recording.writer import RecordingWriter
from dwatune.replay import ReplayOptions, prepare_replay, run_replay
from dwatune.types import Cost, Costmap, DecisionStatus, PlannerInput, Scan
from tests import scenes
from tests.test_shared_recordings import shared

FOOTPRINT = Footprint.build(robot_radius=0.2, padding=0.0)
COSTMAP = dataclasses.replace(
    CostmapParams(),
    width=4,
    height=4,
    robot_radius=0.2,
    footprint_padding=0.0,
    inflation_radius=0.4,
    obstacle_range=3.0,
    raytrace_range=3.5,
    clearing=True,
    update_frequency=10.0,
)
POST_X = 1.0  # a post on the plan, 1 m ahead
PERIOD_NS = 100_000_000  # a 10 Hz controller beside the 10 Hz costmap updates


def post_scan(time_ns: int) -> Scan:
    """A scan from the robot's centre: the post's face at 1 m within +-0.05 rad, else nothing."""
    angles = np.linspace(-math.pi / 2, math.pi / 2, 181)
    ranges = np.where(np.abs(angles) <= 0.05, POST_X, np.inf).astype(np.float32)
    return Scan(
        "/scan", "base_link", time_ns, np.zeros(3), -math.pi / 2, math.pi / 180, 0.1, 10.0, ranges
    )


def plan_through_the_post() -> np.ndarray:
    xs = np.linspace(0.0, 3.0, 61)
    return np.column_stack([xs, np.zeros_like(xs), np.zeros_like(xs)])


def run_ticks(n: int) -> tuple[list, LocalCostmap]:
    local = LocalCostmap(COSTMAP, FOOTPRINT)
    planner = EBandPlanner(PlannerConfig(EBandParams(), FOOTPRINT, controller_frequency=10.0))
    pose, plan = np.zeros(3), plan_through_the_post()
    out = []
    for k in range(n):
        t = k * PERIOD_NS
        costmap = local.update(pose, [post_scan(t)], t)
        resets: list[Costmap] = []

        def reset(resets: list[Costmap] = resets) -> Costmap:
            resets.append(local.reset())
            return resets[-1]

        inp = PlannerInput(costmap, pose, np.zeros(3), plan, t, 1, reset)
        out.append((costmap, planner.plan(inp), resets))
    return out, local


def test_the_plan_frames_lie_in_the_posts_lethal_and_inscribed_cells() -> None:
    (costmap, _, _), *_ = run_ticks(1)[0]
    cell = costmap.world_to_cell(POST_X, 0.0)
    assert cell is not None
    assert costmap.data[cell[1], cell[0]] >= Cost.INSCRIBED


def test_the_cleared_costmap_drives_then_the_rebuilt_one_fails_alternating() -> None:
    ticks, local = run_ticks(6)
    statuses = [d.status for _, d, _ in ticks]
    assert statuses == [DecisionStatus.OK, DecisionStatus.NO_VALID_TRAJECTORY] * 3
    for k, (costmap, decision, resets) in enumerate(ticks):
        if k % 2 == 0:
            # setPlan failed on the marked post, the retry ran on the cleared map and drove.
            assert len(resets) == 1
            assert not resets[0].data.any()
            assert decision.extras["costmap_reset"] is True
            assert decision.command[0] > 0.0
            assert costmap.data.max() >= Cost.LETHAL  # what the tick was given
        else:
            # The next update marked the post again; the band fails on it; no reset here.
            assert resets == []
            assert "costmap_reset" not in decision.extras
            assert decision.command.tolist() == [0.0, 0.0, 0.0]
            assert costmap.data.max() == Cost.LETHAL
    assert local.costmap is ticks[-1][0]


def test_without_a_reset_callback_every_tick_fails() -> None:
    local = LocalCostmap(COSTMAP, FOOTPRINT)
    planner = EBandPlanner(PlannerConfig(EBandParams(), FOOTPRINT, controller_frequency=10.0))
    pose, plan = np.zeros(3), plan_through_the_post()
    for k in range(3):
        costmap = local.update(pose, [post_scan(k * PERIOD_NS)], k * PERIOD_NS)
        d = planner.plan(PlannerInput(costmap, pose, np.zeros(3), plan, k * PERIOD_NS, 1))
        assert d.status is DecisionStatus.NO_VALID_TRAJECTORY


def test_a_reset_lasts_until_the_next_due_update_then_the_scans_mark_again() -> None:
    local = LocalCostmap(COSTMAP, FOOTPRINT)
    pose = np.zeros(3)
    marked = local.update(pose, [post_scan(0)], 0)
    assert marked.data.max() == Cost.LETHAL
    cleared = local.reset()
    assert not cleared.data.any()
    assert not local.obstacles.any()
    assert local.update(pose, [post_scan(50_000_000)], 50_000_000) is cleared  # not yet due
    rebuilt = local.update(pose, [post_scan(PERIOD_NS)], PERIOD_NS)
    np.testing.assert_array_equal(rebuilt.data, marked.data)


@pytest.mark.parametrize("track_unknown", [False, True])
def test_reset_restores_the_default_value(track_unknown: bool) -> None:
    params = dataclasses.replace(COSTMAP, track_unknown_space=track_unknown)
    local = LocalCostmap(params, FOOTPRINT)
    local.update(np.zeros(3), [post_scan(0)], 0)
    cleared = local.reset()
    assert set(np.unique(cleared.data).tolist()) == {255 if track_unknown else 0}


# --- in the replay -----------------------------------------------------------------------

PROFILE = """\
controller_frequency: 10.0
robot_radius: 0.2
footprint_padding: 0.0
local_costmap:
  width: 4
  height: 4
  resolution: 0.05
  update_frequency: 10.0
  inflation_radius: 0.4
  obstacle_range: 3.0
  raytrace_range: 3.5
  clearing: true
"""
S = 1_000_000_000


def standing_recording(path: Path) -> Path:
    """1.5 s of a robot standing at the odom origin before the post, one plan through it."""
    with RecordingWriter(path, "mcap") as w:
        w.tf("/tf_static", 0, [(0, "base_link", "laser", (0.0, 0.0, 0.0))])
        for k in range(31):
            t = S + k * 50_000_000
            w.odometry("/odom", t, stamp_ns=t, frame_id="odom", child_frame_id="base_link",
                       pose=(0.0, 0.0, 0.0), twist=(0.0, 0.0, 0.0))  # fmt: skip
            w.tf("/tf", t, [(t, "odom", "base_link", (0.0, 0.0, 0.0))])
            if k == 0:
                w.path("/plan", t, stamp_ns=t, frame_id="odom", poses=plan_through_the_post())
            if k % 2 == 0:
                scan = post_scan(t)
                w.laser_scan("/scan", t, stamp_ns=t, frame_id="laser", angle_min=scan.angle_min,
                             angle_increment=scan.angle_increment, range_min=scan.range_min,
                             range_max=scan.range_max, ranges=scan.ranges.tolist())  # fmt: skip
    return path


def test_the_replay_resets_its_costmap_and_counts_the_resets(tmp_path: Path) -> None:
    rec = standing_recording(tmp_path / "post.mcap")
    (tmp_path / "eband.yaml").write_text(PROFILE)
    result = run_replay([rec], "eband", [tmp_path / "eband.yaml"])
    ticks = result.ticks
    assert ticks["costmap_reset"].dtype == bool
    status = ticks["status"].tolist()
    reset = ticks["costmap_reset"].tolist()
    assert len(status) >= 10
    # Drive on the cleared map (a reset), fail on the rebuilt one, and again.
    assert reset == [s == "ok" for s in status]
    assert set(status) == {"ok", "no_valid_trajectory"}
    assert all(a != b for a, b in itertools.pairwise(status))
    assert (ticks.loc[ticks["costmap_reset"], "cmd_vx"] > 0.0).all()
    assert result.summary["costmap_resets"] == sum(reset)
    assert result.summary["no_valid_trajectory"] == len(status) - sum(reset)


def test_a_neato_recording_drives_after_its_resets_instead_of_failing() -> None:
    # Without the retry, eband had no valid trajectory from 3.4 s to 24.8 s of this recording
    # (214 of 325 ticks): a plan frame in an inscribed cell fails every setPlan.
    rec = shared("neato_obstacle_avoider_ros2")
    profile = Path(__file__).resolve().parents[1] / "profiles" / "turtlebot3_burger_eband.yaml"
    opts = ReplayOptions(start_s=3.0, end_s=9.5, plan="odom-future")
    result = run_replay([rec], "eband", [profile], options=opts)
    ticks = result.ticks
    assert result.summary["no_valid_trajectory"] == 0
    # How many resets depends on the odom-future plans (3 since they are cut at the horizon).
    assert result.summary["costmap_resets"] == int(ticks["costmap_reset"].sum()) >= 1
    assert (ticks.loc[ticks["costmap_reset"], "status"] == "ok").all()


def test_a_tick_file_drives_on_its_cleared_costmap(tmp_path: Path) -> None:
    # dwatune tick: one cycle; a reset clears the file's costmap for the rest of that cycle.
    local = LocalCostmap(COSTMAP, FOOTPRINT)
    costmap = local.update(np.zeros(3), [post_scan(0)], 0)
    np.save(tmp_path / "costmap.npy", costmap.data)
    doc = {
        "costmap": {
            "file": "costmap.npy",
            "resolution": costmap.resolution,
            "origin": [costmap.origin_x, costmap.origin_y],
        },
        "robot_radius": 0.2,
        "footprint_padding": 0.0,
        "pose": [0.0, 0.0, 0.0],
        "velocity": [0.0, 0.0, 0.0],
        "plan": plan_through_the_post()[:, :2].tolist(),
        "controller_frequency": 10.0,
    }
    path = tmp_path / "tick.yaml"
    path.write_text(yaml.safe_dump(doc))
    result = CliRunner().invoke(app, ["tick", str(path), "--planner", "eband", "--json"])
    assert result.exit_code == 0, result.output
    got = json.loads(result.stdout)
    assert got["status"] == "ok"
    assert got["command"]["vx"] > 0.0
    assert got["extras"]["costmap_reset"] is True


def test_at_a_wall_eband_drives_only_on_the_cleared_costmap(tmp_path: Path) -> None:
    # The wall 3 cm ahead of the footprint, across the plan: every setPlan fails on it. The
    # cleared costmap lasts until the next update (5 Hz beside a 20 Hz controller).
    path = scenes.write_scene(
        tmp_path / "blocked.bag", "ros1", wall_x=0.52, speed=0.0, duration_s=2.0
    )
    replay = prepare_replay([path], "eband", ["profiles/ridgeback_eband.yaml"])
    ticks = list(replay.ticks())
    assert len(ticks) == 41
    for t in ticks:
        cleared = t.row["costmap_reset"] or not (t.input.costmap.data == Cost.LETHAL).any()
        if t.row["cmd_vx"] > 0.0:
            assert t.row["status"] == "ok"
            assert cleared, t.row["tick"]
        else:
            assert t.row["status"] == "no_valid_trajectory"
            assert not cleared
    resets = sum(t.row["costmap_reset"] for t in ticks)
    fails = sum(t.row["status"] == "no_valid_trajectory" for t in ticks)
    assert resets >= 10
    assert fails >= 8


def test_a_recorded_costmap_stays_cleared_until_the_next_recorded_message() -> None:
    data = np.zeros((20, 20), dtype=np.int8)
    data[10, 10] = 100  # lethal
    grids = [GridMessage(t, t, "odom", 0.05, np.zeros(3), data) for t in (0, PERIOD_NS)]
    recorded = RecordedCostmaps.from_grids(grids, np.array([0, PERIOD_NS]))
    first = recorded.update(np.zeros(3), [], 0)
    assert first.data[10, 10] == Cost.LETHAL
    cleared = recorded.reset()
    assert not cleared.data.any()
    assert (cleared.origin_x, cleared.resolution) == (first.origin_x, first.resolution)
    assert recorded.update(np.zeros(3), [], PERIOD_NS // 2) is cleared  # the same message
    assert recorded.update(np.zeros(3), [], PERIOD_NS).data[10, 10] == Cost.LETHAL


def test_the_printed_summary_counts_the_resets(tmp_path: Path) -> None:
    rec = standing_recording(tmp_path / "post.mcap")
    (tmp_path / "eband.yaml").write_text(PROFILE)
    args = ["replay", str(rec), "--planner", "eband", "--profile", str(tmp_path / "eband.yaml")]
    result = CliRunner().invoke(app, [*args, "--out", str(tmp_path / "run")])
    assert result.exit_code == 0, result.output
    resets = json.loads((tmp_path / "run" / "summary.json").read_text())["costmap_resets"]
    assert resets > 0
    assert f"costmap resets {resets} (eband's setPlan retry" in result.stdout
