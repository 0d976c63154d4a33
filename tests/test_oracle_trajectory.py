"""The `trajectory` planner against decisions of the original C++ TrajectoryPlanner.

tests/data/cpp-decisions.npz (see its README): every `tp` tick is replayed with a fresh planner,
the `.cfg` defaults plus the tick's overrides, the Ridgeback footprint padded by 0.01 m and a
20 Hz controller; the command must equal the original's to 1e-4 on every tick.
"""

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from dwatune.footprint import Footprint
from dwatune.planners.base import PlannerConfig
from dwatune.planners.trajectory import TrajectoryPlanner
from dwatune.planners.trajectory.params import TrajectoryParams
from dwatune.types import Costmap, DecisionStatus, PlannerInput

DATA = Path(__file__).parent / "data" / "cpp-decisions.npz"
RIDGEBACK = [[-0.48, -0.3965], [-0.48, 0.3965], [0.48, 0.3965], [0.48, -0.3965]]


def _ticks() -> tuple[np.ndarray, list[tuple[int, dict]]]:
    archive = np.load(DATA)
    meta = json.loads(str(archive["meta"]))
    return archive["grids"], [(i, m) for i, m in enumerate(meta) if m["planner"] == "tp"]


GRIDS, TICKS = _ticks()


def _plan(points: list[list[float]]) -> np.ndarray:
    """The oracle's plans are [x, y]: give each point its segment's bearing (goal yaw unused)."""
    xy = np.array(points, dtype=np.float64)
    seg = np.diff(xy, axis=0)
    yaw = np.arctan2(seg[:, 1], seg[:, 0])
    return np.column_stack([xy, np.append(yaw, yaw[-1])])


def _decide(index: int, meta: dict):
    costmap = Costmap(np.ascontiguousarray(GRIDS[index]), meta["res"], -3.0, -3.0)
    params = replace(TrajectoryParams(), **meta["params"])
    footprint = Footprint.build(RIDGEBACK, padding=0.01)
    planner = TrajectoryPlanner(PlannerConfig(params, footprint, controller_frequency=20.0))
    inp = PlannerInput(
        costmap,
        np.array(meta["pose"], dtype=np.float64),
        np.array(meta["vel"], dtype=np.float64),
        _plan(meta["plan"]),
    )
    return planner.plan(inp)


def test_oracle_has_tp_ticks() -> None:
    assert len(TICKS) == 100
    assert {m["holonomic"] for _, m in TICKS} == {True, False}


@pytest.mark.parametrize(("index", "meta"), TICKS, ids=[f"tick{i}" for i, _ in TICKS])
def test_tick_matches_cpp(index: int, meta: dict) -> None:
    d = _decide(index, meta)
    np.testing.assert_allclose(d.command, meta["cpp"], rtol=0, atol=1e-4)
    if meta["cpp_valid"]:
        assert d.status is DecisionStatus.OK
        assert d.cost == pytest.approx(meta["cpp_cost"], abs=0.006)  # stored to 2 decimals
    else:
        assert d.status is DecisionStatus.NO_VALID_TRAJECTORY
