"""move_base's recoveries and global costmap as the originals document them: the clearing
rotation of rotate_recovery, clear_costmap_recovery's resets, and a global costmap without a
static layer (BARN's) marked from the laser."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from dwatune.costmap import LocalCostmap
from dwatune.costmap.params import CostmapParams
from dwatune.footprint import Footprint
from dwatune.recording import open_recording
from dwatune.simulate.global_costmap import SensedCostmap, clear_outside
from dwatune.simulate.run import run_simulation
from dwatune.simulate.world import OccupancyMap
from dwatune.types import Scan
from tests.test_simulate_run import RIDGEBACK_DWA, ROOT, STRAIGHT, room

BARN = sorted((ROOT / "tests" / "data" / "barn_params").glob("*.yaml"))


def straight(tmp_path: Path, body: str, extra: str = "") -> list[Path]:
    f = tmp_path / "straight.yaml"
    f.write_text(
        f"controller_patience: 0.5\n{body}\n{extra}"
        "dwatune: {kinematics: differential, acceleration: [1.0, 0.0, 2.0]}\n"
    )
    return [f]


def test_the_clearing_rotation_runs_at_trajectory_planners_rates(tmp_path: Path) -> None:
    # rotate_recovery reads TrajectoryPlannerROS's rates: a constant 0.6 rad/s here.
    rates = "StraightPlannerROS: {speed: 0.3}\n"
    rates += "TrajectoryPlannerROS: {max_vel_theta: 0.6, min_in_place_vel_theta: 0.6}\n"
    files = straight(tmp_path, "robot_radius: 0.3", rates)
    result = run_simulation(room(), [6.2, 2.0, 0.0], [6.2, 4.0], STRAIGHT, files)
    assert (result.outcome.status, result.outcome.recoveries) == ("stuck", 4)
    trace = result.trace
    turning = [c[2] for c, s in zip(trace.command, trace.status, strict=True) if s == "recovery"]
    turning = [w for w in turning if w != 0.0]
    assert len(turning) > 40
    assert set(turning) == {0.6}


def test_the_clearing_rotation_stops_before_the_footprint_would_hit(tmp_path: Path) -> None:
    # A long robot in a corner: turning left swings its nose into the top wall. The original
    # abandons the rotation at once (the footprint checked over the turn left to do).
    body = "footprint: [[-0.25, -0.25], [0.6, -0.25], [0.6, 0.25], [-0.25, 0.25]]"
    files = straight(tmp_path, body)
    result = run_simulation(room(), [6.2, 5.4, 0.0], [6.2, 2.0], STRAIGHT, files)
    o = result.outcome
    assert (o.status, o.recoveries) == ("stuck", 4), o
    yaw = np.unwrap([p[2] for p in result.trace.pose])
    assert np.ptp(yaw) < 0.05


def _scan(ranges: list[float], t_ns: int) -> Scan:
    r = np.array(ranges, dtype=np.float32)
    return Scan("/scan", "laser", t_ns, np.zeros(3), 0.0, np.pi / 2, 0.1, 30.0, r)


def test_a_reset_clears_the_obstacle_layer_outside_its_square() -> None:
    params = CostmapParams(robot_radius=0.2, clearing=True, inflation_radius=0.3)
    cm = LocalCostmap(params, Footprint.build(None, 0.2, 0.0))
    pose = np.zeros(3)
    # One obstacle 1 m ahead, one 1.6 m to the left: a 3 m square keeps only the first.
    before = cm.update(pose, [_scan([1.0, 1.6], 0)], 0)
    assert before.data[before.world_to_cell(1.02, 0.02)[::-1]] == 254
    assert before.data[before.world_to_cell(0.02, 1.62)[::-1]] == 254
    clear_outside(cm, 0.0, 0.0, 3.0)
    after = cm.update(pose, [_scan([np.inf, np.inf], 10**9)], 10**9)
    assert after.data[after.world_to_cell(1.02, 0.02)[::-1]] == 254
    assert after.data[after.world_to_cell(0.02, 1.62)[::-1]] == 0
    assert cm.obstacles[after.world_to_cell(0.02, 1.62)[::-1]] == 255  # NO_INFORMATION


def test_a_sensed_costmap_stays_put_and_keeps_what_it_saw() -> None:
    params = CostmapParams(robot_radius=0.2, width=20, height=20)
    sensed = SensedCostmap(params, Footprint.build(None, 0.2, 0.01), (-10.0, -10.0))
    first = sensed.update(np.zeros(3), [_scan([1.0, np.inf], 0)], 0)
    assert (first.origin_x, first.origin_y) == (-10.0, -10.0)
    # Far away (the local costmap would have rolled past it) the obstacle is still there.
    later = sensed.update(np.array([8.0, 8.0, 0.0]), [_scan([np.inf] * 2, 10**9)], 10**9)
    assert (later.origin_x, later.origin_y) == (-10.0, -10.0)
    assert later.data[later.world_to_cell(1.02, 0.02)[::-1]] == 254


def walled() -> OccupancyMap:
    """A 10 m x 8 m room from (-1, -2) with a wall across at x in [4.0, 4.1) but for a gap
    at y in [4.5, 5.9)."""
    data = np.zeros((160, 200), dtype=np.int8)
    data[0, :] = data[-1, :] = data[:, 0] = data[:, -1] = 100
    data[:130, 100:102] = 100
    return OccupancyMap(data, 0.05, np.array([-1.0, -2.0, 0.0]), "walled")


def test_barns_global_costmap_plans_through_what_the_laser_has_not_seen(tmp_path: Path) -> None:
    # BARN's costmaps have no static layer: the first plan goes straight at the goal, the wall
    # 4 m ahead being beyond obstacle_range; with the static map it goes round by the gap.
    sensed, static = tmp_path / "sensed.bag", tmp_path / "static.bag"
    for planner, files, out in (("trajectory", BARN, sensed), ("dwa", RIDGEBACK_DWA, static)):
        run_simulation(walled(), [0.0, 0.0, 0.0], [6.0, 0.0], planner, files, (), 0.1, record=out)
    plans = [open_recording([f]).plan for f in (sensed, static)]
    assert plans[0] is not None
    assert plans[1] is not None
    first_sensed, first_static = plans[0].stream.poses[0], plans[1].stream.poses[0]
    assert np.abs(first_sensed[:, 1]).max() < 0.1
    assert first_static[:, 1].max() > 4.4
