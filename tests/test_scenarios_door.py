"""The door scenario (figure 5.10): which doors the Ridgeback passes, planner by planner.

The chapter: eband cannot pass a door narrower than the circle around the robot (1.245 m
across, 1.273 m padded); a planner that checks the real footprint can. Run here, the planners
that check the footprint pass a door 0.95 m wide (the robot is 0.793 m wide), and eband fails
there too, but not for the circle: it drives into the door and its controller turns the robot
inside it (nothing in eband checks the footprint), then passes from 1.15 m, below the circle.
"""

from __future__ import annotations

from pathlib import Path

from dwatune.simulate.scenarios import findings, load_scenario, run_scenario

DOOR = Path(__file__).resolve().parents[1] / "recordings" / "scenarios" / "door"


def test_footprint_planners_pass_a_door_eband_does_not() -> None:
    sc = load_scenario(DOOR)
    outcomes = run_scenario(sc, worlds=["0.95 m"])
    status = {o.run: o.row["status"] for o in outcomes}
    assert status == {"trajectory": "succeeded", "revisited-dwa": "succeeded", "eband": "collided"}
    eband = next(o for o in outcomes if o.run == "eband")
    # It got into the door (x 1.5 to 1.6) and turned there.
    poses = eband.result.trace.pose
    assert poses[-1][0] > 1.0
    assert max(abs(p[2]) for p in poses) > 0.1
    lines = {f["run"]: f for f in findings(sc, outcomes)}
    assert lines["trajectory"]["value"] == 0.95
    assert lines["eband"]["value"] is None


def test_eband_passes_a_door_narrower_than_its_circle() -> None:
    sc = load_scenario(DOOR)
    (eband,) = run_scenario(sc, worlds=["1.15 m"], runs=["eband"])
    assert eband.row["status"] == "succeeded", eband.row
    assert eband.row["door_width"] < 2 * 0.6367  # the padded circumscribed circle
