"""TrajectoryPlanner with ``vx_samples: 1`` / ``vtheta_samples: 1``, as the original runs it.

BaseLocalPlanner.cfg allows 1; createTrajectories' step ``(max - min) / (samples - 1)`` is then
infinite, one sample is kept (the window's lowest value), and the in-place test
``vtheta_samp > dvtheta || vtheta_samp < -dvtheta`` is never true, so an in-place turn is never
chosen: where the forward samples are blocked, the planner escapes instead of turning.
"""

import math
from dataclasses import replace

import numpy as np
import pytest

from dwatune.footprint import Footprint
from dwatune.planners.base import PlannerConfig
from dwatune.planners.trajectory import TrajectoryPlanner
from dwatune.planners.trajectory.candidates import sampling_window
from dwatune.planners.trajectory.params import TrajectoryParams
from dwatune.profiles import resolve_profile
from dwatune.types import Costmap, DecisionStatus, PlannerInput, SampleStatus

SQUARE = Footprint(np.array([[-0.2, -0.2], [-0.2, 0.2], [0.2, 0.2], [0.2, -0.2]]))


def _decide(vtheta_samples: int, vx_samples: int = 1):
    params = replace(
        TrajectoryParams(),
        holonomic_robot=False,
        min_vel_x=0.15,
        sim_time=1.0,
        vx_samples=vx_samples,
        vtheta_samples=vtheta_samples,
    )
    data = np.zeros((60, 60), dtype=np.uint8)
    data[:, 36:] = 254  # a wall 0.1 m ahead of the front: every forward rollout hits it
    cm = Costmap(data, 0.05, -1.5, -1.5)
    plan = np.column_stack([np.zeros(13), np.linspace(0.0, 1.2, 13), np.zeros(13)])  # to the left
    zero = np.zeros(3)
    planner = TrajectoryPlanner(PlannerConfig(params, SQUARE, 20.0))
    return planner.plan(PlannerInput(cm, zero.copy(), zero.copy(), plan))


def test_the_step_is_infinite_or_nan_as_in_c() -> None:
    p = replace(TrajectoryParams(), vx_samples=1, vtheta_samples=1)
    win = sampling_window(p, 0.05, 0.0, 0.0, 0.0, 0.0, (2.0, 0.0))
    assert (win.dvx, win.dw) == (math.inf, math.inf)
    still = replace(p, min_vel_theta=-1.0, max_vel_theta=1.0, acc_lim_theta=0.0)
    assert math.isnan(sampling_window(still, 0.05, 0.0, 0.0, 0.0, 0.0, (2.0, 0.0)).dw)


def test_one_vtheta_sample_never_turns_in_place_and_escapes() -> None:
    turning = _decide(vtheta_samples=4)  # the fewest with |w| > dvtheta
    assert turning.status is DecisionStatus.OK
    assert turning.mode == "sampling"
    assert turning.command[0] == 0.0
    assert abs(turning.command[2]) > 0.0  # an in-place turn

    d = _decide(vtheta_samples=1)
    assert d.status is DecisionStatus.OK
    assert d.mode == "escape"
    np.testing.assert_allclose(d.command, [-0.1, 0.0, 0.0])
    s = d.samples
    assert s is not None
    groups = [s.group_names[g] for g in s.group]
    assert groups == ["forward", "in_place", "escape"]  # one forward, one in-place sample
    assert s.vx[0] == pytest.approx(0.15)  # the window's lowest vx, kept alone
    assert s.status[0] == SampleStatus.COLLISION
    assert s.status[1] == SampleStatus.RULE  # legal, refused by the in-place test


def test_profile_show_says_one_sample_is_degenerate() -> None:
    prof = resolve_profile(TrajectoryParams, sets=["TrajectoryPlannerROS.vx_samples=1"])
    assert "degenerate" in prof.entry("TrajectoryPlannerROS.vx_samples").note
    assert "degenerate" not in prof.entry("TrajectoryPlannerROS.vtheta_samples").note
