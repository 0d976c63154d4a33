"""DWA's critics as a list: a toy critic added in one line shows its term, scale, rejections
and state; the built-in list keeps today's totals and statuses; reasons add up."""

from __future__ import annotations

import json
from dataclasses import replace
from types import MappingProxyType
from typing import Any

import numpy as np
import pytest
from numpy.typing import NDArray

from dwatune.footprint import Footprint
from dwatune.planners.base import PlannerConfig
from dwatune.planners.dwa import DWAParams, DWAPlanner
from dwatune.planners.dwa.critics import DWA_CRITICS, Batch, Critic, Tick
from dwatune.planners.dwa.generator import F32
from dwatune.types import F64, STATUS_NAMES, Costmap, Decision, PlannerInput, SampleStatus

SQUARE = Footprint.build([[-0.2, -0.2], [-0.2, 0.2], [0.2, 0.2], [0.2, -0.2]], padding=0.0)


class NoReverse(Critic):
    """Rejects every backward command, else costs its forward speed; counts its debriefs."""

    name = "no_reverse"

    def __init__(self, params: DWAParams) -> None:
        super().__init__(params)
        self.chosen = 0

    def scale(self, tick: Tick) -> float:
        return 2.0

    def score(self, batch: Batch, alive: NDArray[np.bool_]) -> F64:
        vx = batch.rollouts.commands[:, 0].astype(np.float64)
        return np.where(vx < 0.0, -1.0, vx)

    def debrief(self, tick: Tick, command: F32) -> None:
        self.chosen += 1

    def get_state(self) -> dict[str, Any]:
        return {"chosen": self.chosen}

    def set_state(self, state: dict[str, Any] | None) -> None:
        self.chosen = int((state or {}).get("chosen", 0))


class Listed(NoReverse):
    """NoReverse whose rejection is tallied under a reason it names."""

    name = "listed"
    rejections = MappingProxyType({-1.0: "backward"})


class Unlisted(Listed):
    """Rejects with a cost its list does not hold."""

    name = "unlisted"

    def score(self, batch: Batch, alive: NDArray[np.bool_]) -> F64:
        return np.full(alive.shape[0], -9.0)


def _planner(critics=DWA_CRITICS, **overrides) -> DWAPlanner:
    params = replace(DWAParams(), min_vel_x=-0.3, **overrides)
    return DWAPlanner(PlannerConfig(params, SQUARE, 20.0), critics=critics)


def _input(vel=(0.0, 0.0, 0.0), wall: bool = False) -> PlannerInput:
    data = np.zeros((100, 100), dtype=np.uint8)
    if wall:
        data[40:60, 57:60] = 254  # 0.35 m ahead of the robot's front edge
    xs = np.arange(0.0, 2.0 + 1e-9, 0.05)
    plan = np.stack([xs, np.zeros_like(xs), np.zeros_like(xs)], axis=1)
    cm = Costmap(data, 0.05, -2.5, -2.5)
    return PlannerInput(cm, np.zeros(3), np.array(vel, dtype=float), plan)


def _samples(d: Decision):
    assert d.samples is not None
    return d.samples


@pytest.mark.parametrize("wall", [False, True])
def test_a_toy_critic_in_the_list_adds_its_term_its_scale_and_its_rejections(wall) -> None:
    inp = _input((0.1, 0.0, 0.0), wall)
    base = _samples(_planner().plan(inp))
    toy = _samples(_planner((*DWA_CRITICS, NoReverse)).plan(inp))
    assert toy.term_names == (*base.term_names, "no_reverse")
    assert toy.term_scales.tolist() == [*base.term_scales.tolist(), 2.0]
    assert toy.reason_names == (*STATUS_NAMES, "no_reverse")
    reached = base.status == SampleStatus.KEPT  # every sample the toy critic scores
    backward = reached & (toy.vx < 0.0)
    assert backward.any()
    assert (reached & ~backward).any()
    assert (toy.status[backward] == SampleStatus.RULE).all()
    assert (toy.reasons()[backward] == len(STATUS_NAMES)).all()
    assert (toy.total[backward] == -1.0).all()
    forward = reached & ~backward
    term = toy.terms[:, -1]
    # the toy's term is added last, after the built-in sum: same doubles, same order
    scaled = np.where(term != 0.0, term * 2.0, term)
    np.testing.assert_array_equal(toy.total[forward], base.total[forward] + scaled[forward])
    np.testing.assert_array_equal(toy.status[~backward], base.status[~backward])
    np.testing.assert_array_equal(toy.terms[:, :-1], base.terms)
    counts = toy.rejection_counts()
    assert counts["no_reverse"] == int(backward.sum())
    for name in STATUS_NAMES[1:]:
        assert counts[name] == base.rejection_counts()[name]
    assert toy.chosen < 0 or toy.vx[toy.chosen] >= 0.0


def test_the_built_in_list_reports_reasons_as_statuses() -> None:
    s = _samples(_planner().plan(_input(wall=True)))
    assert s.reason_names == STATUS_NAMES
    np.testing.assert_array_equal(s.reasons(), s.status)
    counts = s.rejection_counts()
    assert counts["collision"] > 0
    assert sum(counts.values()) + s.count(SampleStatus.KEPT) == len(s)


def test_a_critic_may_name_the_reasons_of_its_rejecting_costs() -> None:
    s = _samples(_planner((*DWA_CRITICS, Listed)).plan(_input()))
    assert s.term_names[-1] == "listed"
    assert s.reason_names == (*STATUS_NAMES, "backward")
    assert s.rejection_counts()["backward"] == int(np.count_nonzero(s.status == SampleStatus.RULE))
    assert s.rejection_counts()["backward"] > 0


def test_a_rejecting_cost_a_critic_does_not_list_is_an_error() -> None:
    with pytest.raises(ValueError, match="does not list"):
        _planner((*DWA_CRITICS, Unlisted)).plan(_input())


def test_a_critic_state_survives_get_and_set_state_as_json() -> None:
    planner = _planner((*DWA_CRITICS, NoReverse))
    inp = _input()
    planner.plan(inp)
    planner.plan(inp)
    state = json.loads(json.dumps(planner.get_state()))
    assert state["no_reverse"] == {"chosen": 2}
    assert "flags" in state["oscillation"]
    other = _planner((*DWA_CRITICS, NoReverse))
    other.set_state(state)
    assert other.critic("no_reverse").chosen == 2
    assert other.get_state() == planner.get_state()
    other.set_state({})
    assert other.critic("no_reverse").chosen == 0


def test_critic_names_must_be_unique_and_not_planner_state_keys() -> None:
    with pytest.raises(ValueError, match="unique"):
        _planner((*DWA_CRITICS, NoReverse, NoReverse))

    class Pruned(NoReverse):
        name = "pruned"

    with pytest.raises(ValueError, match="unique"):
        _planner((*DWA_CRITICS, Pruned))


def test_a_shorter_list_drops_the_critic_and_its_term() -> None:
    inp = _input(wall=True)
    no_twirl = tuple(c for c in DWA_CRITICS if c.__name__ != "TwirlingCritic")
    full = _samples(_planner().plan(inp))
    short = _samples(_planner(no_twirl).plan(inp))
    assert short.term_names == full.term_names[:-1]
    # twirling_scale is 0 by default: the same totals without it
    np.testing.assert_array_equal(short.total, full.total)
    np.testing.assert_array_equal(short.status, full.status)


def test_a_critic_of_its_own_gets_its_own_rejection_column_in_the_row() -> None:
    from dwatune.costmap.clearance import ObstacleDistance
    from dwatune.engine import REJECTIONS, tick_row
    from dwatune.types import Frame, Path2D

    inp = _input((0.1, 0.0, 0.0))
    decision = _planner((*DWA_CRITICS, NoReverse)).plan(inp)
    frame = Frame(0, 0, inp.pose, inp.velocity, (), Path2D(inp.plan, "odom", 1), None, None)
    row = tick_row(0, frame, decision, ObstacleDistance(inp.costmap), SQUARE, 0.05, 0.0, 0.0)
    counts = _samples(decision).rejection_counts()
    assert counts["no_reverse"] > 0
    assert row["rejected_no_reverse"] == counts["no_reverse"]
    assert row["rejected_rule"] == counts["rule"]
    columns = [*REJECTIONS, "rejected_no_reverse"]
    assert [c for c in row if c.startswith("rejected_")] == columns
    assert sum(row[c] for c in columns) == row["samples_tried"] - row["samples_kept"]
