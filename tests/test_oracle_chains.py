"""``trajectory`` and ``dwa`` over the 48 chains of consecutive C++ cycles, state carried over.

tests/data/cpp-chains.npz (see cpp-decisions.README.md): one planner object per chain, fed each
cycle's pose and velocity with the same plan (one setPlan), must give the original's command on
every cycle to 1e-4 and decide in the same branch of the wrapper's cycle (plan, stop, rotate to
goal, goal reached), so oscillation flags, escape, the latched goal and rotate-to-goal carry
over as in the original.
"""

from typing import Any

import numpy as np
import pytest

from dwatune.types import DecisionStatus, PlannerInput
from tests import oracle

GRIDS, META = oracle.load("cpp-chains.npz")

#: The oracle's branch of the wrapper's cycle -> the modes dwatune reports for it.
BRANCH_MODES = {
    "plan": {"sampling", "escape"},
    "stop": {"stop"},
    "rotate_to_goal": {"rotate_to_goal"},
    "goal": {"stop", "rotate_to_goal"},  # dwa's latched stop-and-rotate controller
    "goal_reached": {"goal_reached"},
}


def test_the_chains_cover_every_kind_and_branch() -> None:
    kinds = {(m["planner"], m["holonomic"], m["kind"]) for m in META}
    assert len(kinds) == 12  # {tp, dwa} x {differential, holonomic} x {far, near, tight}
    branches = {c["branch"] for m in META for c in m["cycles"]}
    assert branches == set(BRANCH_MODES)


@pytest.mark.parametrize("index", range(len(META)), ids=[f"chain{i}" for i in range(len(META))])
def test_chain_matches_cpp_on_every_cycle(index: int) -> None:
    meta: dict[str, Any] = META[index]
    planner = oracle.planner(meta)
    costmap = oracle.costmap(GRIDS[index], meta)
    plan = oracle.plan(meta["plan"])
    for n, cycle in enumerate(meta["cycles"]):
        inp = PlannerInput(
            costmap,
            np.array(cycle["pose"], dtype=np.float64),
            np.array(cycle["vel"], dtype=np.float64),
            plan,
            plan_id=0,
        )
        decision = planner.plan(inp)
        where = f"chain {index} cycle {n} ({cycle['branch']})"
        np.testing.assert_allclose(decision.command, cycle["cpp"], rtol=0, atol=1e-4, err_msg=where)
        assert decision.mode in BRANCH_MODES[cycle["branch"]], where
        if cycle["branch"] == "goal_reached":
            assert decision.status is DecisionStatus.GOAL_REACHED, where
        elif cycle["cpp_valid"]:
            assert decision.status is DecisionStatus.OK, where
        else:
            assert decision.status is DecisionStatus.NO_VALID_TRAJECTORY, where
