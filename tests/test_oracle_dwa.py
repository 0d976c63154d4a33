"""The ``dwa`` planner decides what the original C++ DWAPlanner decided, on every oracle tick.

tests/data/cpp-decisions.npz (see its README) holds 200 ticks decided by the unmodified
ros-planning/navigation noetic planners; the ``dwa`` ones run here through the library with a
fresh planner each, the Ridgeback footprint (padding 0.01) and 20 Hz.
"""

import json
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from dwatune.footprint import Footprint
from dwatune.planners.base import PlannerConfig
from dwatune.planners.dwa import DWAPlanner
from dwatune.planners.dwa.params import DWAParams
from dwatune.types import Costmap, DecisionStatus, PlannerInput

ORACLE = Path(__file__).parent / "data" / "cpp-decisions.npz"
FOOTPRINT = [[-0.48, -0.3965], [-0.48, 0.3965], [0.48, 0.3965], [0.48, -0.3965]]


def _oracle() -> tuple[np.ndarray, list[dict]]:
    data = np.load(ORACLE)
    return data["grids"], json.loads(str(data["meta"]))


GRIDS, META = _oracle()
DWA_TICKS = [i for i, tick in enumerate(META) if tick["planner"] == "dwa"]


def _decide(index: int):
    tick = META[index]
    costmap = Costmap(GRIDS[index], 0.05, -3.0, -3.0)
    footprint = Footprint.build(FOOTPRINT, padding=0.01)
    params = replace(DWAParams(), **tick["params"])
    planner = DWAPlanner(PlannerConfig(params, footprint, controller_frequency=20.0))
    plan = np.zeros((len(tick["plan"]), 3))
    plan[:, :2] = tick["plan"]
    inp = PlannerInput(costmap, np.array(tick["pose"]), np.array(tick["vel"]), plan)
    return planner.plan(inp)


def test_the_oracle_has_both_dwa_configurations() -> None:
    assert len(DWA_TICKS) == 100
    holonomic = [META[i]["holonomic"] for i in DWA_TICKS]
    assert 0 < sum(holonomic) < len(holonomic)
    assert any(not META[i]["cpp_valid"] for i in DWA_TICKS)


@pytest.mark.parametrize("index", DWA_TICKS)
def test_dwa_reproduces_the_cpp_decision(index: int) -> None:
    tick = META[index]
    decision = _decide(index)
    assert decision.mode == "sampling"
    if not tick["cpp_valid"]:
        assert decision.status == DecisionStatus.NO_VALID_TRAJECTORY
        assert decision.command.tolist() == [0.0, 0.0, 0.0]
        assert decision.samples is not None
        assert decision.samples.chosen == -1
        return
    assert decision.status == DecisionStatus.OK
    np.testing.assert_allclose(decision.command, tick["cpp"], rtol=0.0, atol=1e-4)
    assert decision.cost == pytest.approx(tick["cpp_cost"], abs=1e-6)
