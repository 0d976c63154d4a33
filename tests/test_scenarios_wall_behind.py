"""The wall-behind scenario: the Ridgeback shut in a corridor (a block 6 cm ahead, a wall 8 cm
behind, an opening beside it narrower than the robot is long, no room to turn).

The chapter: TrajectoryPlanner's escape backs into the wall; revisited-dwa's escape search does
not. Run here, both back into it with the Ridgeback's front laser, which never sees the wall
behind, so the local costmap has nothing there for any search to avoid; with a 360-degree
laser neither does: TrajectoryPlanner's escape sample is rolled out like any other, its
rollout meets the wall in the costmap (cost -1) and TrajectoryPlannerROS refuses a negative
cost, so no command is sent. With the shipped profile's min_vel_x 0 TrajectoryPlanner never
escapes: the standing sample (vx 0, omega 0) is legal and wins.
"""

from __future__ import annotations

from pathlib import Path

from dwatune.simulate.scenarios import findings, load_scenario, run_scenario

WALL = Path(__file__).resolve().parents[1] / "recordings" / "scenarios" / "wall_behind"


def test_who_backs_into_the_wall() -> None:
    sc = load_scenario(WALL)
    ran = run_scenario(sc)
    outcomes = {o.run: o.row for o in ran}
    for run in ("trajectory, front laser", "revisited-dwa, front laser"):
        row = outcomes[run]
        assert row["status"] == "collided", row
        assert row["backed_into_wall"]
        assert row["min_cmd_vx"] < 0.0
        assert row["time_s"] < 1.5
    # The blind escape: TrajectoryPlanner's escape_vel straight back.
    assert outcomes["trajectory, front laser"]["min_cmd_vx"] == -0.1
    for run in ("trajectory, 360 laser", "revisited-dwa, 360 laser", "trajectory, min_vel_x 0"):
        row = outcomes[run]
        assert row["status"] == "timed_out", row
        assert row["min_clearance_m"] > 0.0
        assert not row["backed_into_wall"]
    # TrajectoryPlanner stands still, 6 cm from the block; revisited-dwa's escape wriggles a few
    # centimetres and comes closer, without a touch.
    for run in ("trajectory, 360 laser", "trajectory, min_vel_x 0"):
        assert outcomes[run]["path_length_m"] == 0.0
        assert outcomes[run]["min_clearance_m"] > 0.05
    wriggle = outcomes["revisited-dwa, 360 laser"]
    assert 0.0 < wriggle["path_length_m"] < 0.3
    assert wriggle["min_clearance_m"] < outcomes["trajectory, 360 laser"]["min_clearance_m"]
    backed = {f["run"]: f["value"] for f in findings(sc, ran)}
    assert backed == {
        "trajectory, front laser": True, "revisited-dwa, front laser": True,
        "trajectory, 360 laser": False, "revisited-dwa, 360 laser": False,
        "trajectory, min_vel_x 0": False,
    }  # fmt: skip
