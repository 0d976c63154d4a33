"""The door scenario (figure 5.10): which doors the Ridgeback passes, planner by planner.

The chapter: eband cannot pass a door narrower than the circle around the robot (1.245 m
across, 1.273 m padded); a planner that checks the real footprint can. Run here, the planners
that check the footprint pass a door 0.95 m wide (the robot is 0.793 m wide), and eband fails
there too, but not for the circle: its band fits, it drives into the door and stalls there,
its controller commanding the full max_vel_th one way then the other each tick and turning the
robot inside the door (nothing in eband checks the footprint); it passes from 1.05 m, below the
circle.
"""

from __future__ import annotations

from pathlib import Path

from dwatune.simulate.scenarios import findings, load_scenario, run_scenario

DOOR = Path(__file__).resolve().parents[1] / "recordings" / "scenarios" / "door"


def test_footprint_planners_pass_a_door_eband_does_not() -> None:
    sc = load_scenario(DOOR)
    outcomes = run_scenario(sc, worlds=["0.95 m"])
    status = {o.run: o.row["status"] for o in outcomes}
    assert status == {"trajectory": "succeeded", "revisited-dwa": "succeeded", "eband": "timed_out"}
    eband = next(o for o in outcomes if o.run == "eband")
    assert not eband.row["passed"]
    # It got into the door (x 1.5 to 1.6, the front 0.48 m ahead of the centre), turned there
    # and stayed, short of pass_x.
    xs = [p[0] for p in eband.result.trace.pose]
    assert xs[-1] > 1.0
    assert max(xs) < 1.5
    assert max(abs(p[2]) for p in eband.result.trace.pose) > 0.1
    # The turn: max_vel_th (2 rad/s) commanded one way, then the other.
    omega = [c[2] for c in eband.result.trace.command]
    assert max(omega) == 2.0
    assert min(omega) == -2.0
    lines = {f["run"]: f for f in findings(sc, outcomes)}
    assert lines["trajectory"]["value"] == 0.95
    assert lines["eband"]["value"] is None


def test_eband_passes_a_door_narrower_than_its_circle() -> None:
    sc = load_scenario(DOOR)
    (eband,) = run_scenario(sc, worlds=["1.15 m"], runs=["eband"])
    assert eband.row["status"] == "succeeded", eband.row
    assert eband.row["door_width"] < 2 * 0.6367  # the padded circumscribed circle
