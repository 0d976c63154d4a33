"""The local-minimum scenario (figure 5.12): a cup open toward the robot, the plan round it,
the local goal on the costmap's edge behind it.

revisited-dwa with the goal distance along the plan reaches the goal. With the original goal
distance (TrajectoryPlanner's, seeded at the local goal alone) it does not fall into the cup
either: MapGrid's goal distance is a breadth-first distance from one seed through the
costmap, which has no minimum but the seed, and the cup is in the costmap, so the gradient
leads round it too. What changes is how it drives: nothing in that cost prefers moving along
x, and it crosses most of the way sideways at MAX_Vy, passing the cup's top back corner closer
(7 cm against 25 cm along the plan) but without touching it.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from dwatune.simulate.scenarios import load_scenario, run_scenario

CUP = Path(__file__).resolve().parents[1] / "recordings" / "scenarios" / "local_minimum"


def test_along_plan_goal_distance_reaches_the_goal() -> None:
    sc = load_scenario(CUP)
    (along,) = run_scenario(sc, runs=["revisited-dwa, along plan"])
    assert along.row["status"] == "succeeded", along.row
    assert along.row["min_clearance_m"] > 0.1
    poses = np.asarray(along.result.trace.pose)
    assert poses[:, 1].max() > 1.2  # round the cup's top arm (y 1.1 to 1.2)


def test_the_original_goal_distance_goes_round_the_cup_sideways() -> None:
    # The first 12 s: past the cup, no longer near it.
    sc = dataclasses.replace(load_scenario(CUP), timeout=12.0)
    (local,) = run_scenario(sc, runs=["revisited-dwa, local goal"])
    assert local.row["status"] == "timed_out"
    assert 0.05 < local.row["min_clearance_m"] < 0.1  # side-on past the cup's top back corner
    poses = np.asarray(local.result.trace.pose)
    assert poses[-1, 0] > 3.0
    assert poses[:, 1].max() > 1.2
    cmd = np.asarray(local.result.trace.command)
    past = np.asarray(local.result.trace.time_s) > 8.0
    assert np.mean(np.abs(cmd[past, 1])) > 0.4 > np.mean(np.abs(cmd[past, 0]))


def test_goal_distance_setting_picks_the_goal_grid() -> None:
    """``goal_distance: local_goal`` scores each sample on TrajectoryPlanner's goal grid (the
    local goal's breadth-first distance), ``along_plan`` on the chapter's: on an L-shaped plan
    round a corner the two differ, and local_goal's goal term is that grid's value."""
    from dwatune.errors import PlannerError
    from dwatune.planners.shared.grids import densify_plan, goal_distance_grid
    from dwatune.types import Costmap, SampleStatus
    from tests.test_revisited import line_plan, make, tick

    free = np.zeros((120, 120), dtype=np.uint8)
    plan = np.concatenate([line_plan(3.0, 4.5)[:-1], line_plan(3.025, 5.0, y=4.5)[:, [1, 0, 2]]])
    plan[len(line_plan(3.0, 4.5)) - 1 :, 2] = np.pi / 2
    terms = {}
    for setting in ("along_plan", "local_goal"):
        d = tick(make(keep=True, goal_distance=setting), free, plan, v=(0.3, 0.0, 0.0))
        s = d.samples
        assert s is not None
        kept = s.status == SampleStatus.KEPT
        goal_col = list(s.term_names).index("goal_dist")
        terms[setting] = s.terms[kept, goal_col]
        if setting == "local_goal":
            grid, _ = goal_distance_grid(Costmap(free, 0.05, 0.0, 0.0), densify_plan(plan, 0.05))
            ends = np.array([r[-1] for r, k in zip(s.rollouts or (), kept, strict=True) if k])
            cells = np.floor(ends[:, :2] / 0.05).astype(int)
            np.testing.assert_allclose(terms[setting], grid[cells[:, 1], cells[:, 0]])
    assert not np.allclose(terms["along_plan"], terms["local_goal"])
    with pytest.raises(PlannerError, match="RevisitedDWAPlannerROS/goal_distance"):
        make(goal_distance="straight")
