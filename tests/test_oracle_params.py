"""``trajectory`` and ``dwa`` against the original C++ at 200 random parameter sets.

tests/data/cpp-decisions-params.npz (see cpp-decisions.README.md): each tick has its own
parameter set, resolved under TrajectoryPlannerROS / DWAPlannerROS as a user's YAML would be
(deprecated ``pdist_scale`` / ``gdist_scale`` included), a fresh planner, and must give the
original's command to 1e-4.
"""

from typing import Any

import numpy as np
import pytest

from dwatune.types import DecisionStatus, PlannerInput
from tests import oracle

GRIDS, META = oracle.load("cpp-decisions-params.npz")


def test_the_set_covers_both_planners_drives_and_old_names() -> None:
    kinds = {(m["planner"], m["holonomic"]) for m in META}
    assert kinds == {("tp", False), ("tp", True), ("dwa", False), ("dwa", True)}
    assert any("pdist_scale" in m["params"] or "gdist_scale" in m["params"] for m in META)
    assert 0 < sum(not m["cpp_valid"] for m in META) < len(META)


@pytest.mark.parametrize("index", range(len(META)), ids=[f"tick{i}" for i in range(len(META))])
def test_tick_matches_cpp(index: int) -> None:
    meta: dict[str, Any] = META[index]
    inp = PlannerInput(
        oracle.costmap(GRIDS[index], meta),
        np.array(meta["pose"], dtype=np.float64),
        np.array(meta["vel"], dtype=np.float64),
        oracle.plan(meta["plan"]),
    )
    decision = oracle.planner(meta).plan(inp)
    np.testing.assert_allclose(decision.command, meta["cpp"], rtol=0, atol=1e-4)
    if meta["cpp_valid"]:
        assert decision.status is DecisionStatus.OK
        assert decision.cost == pytest.approx(meta["cpp_cost"], abs=1e-4)
    else:
        assert decision.status is DecisionStatus.NO_VALID_TRAJECTORY
