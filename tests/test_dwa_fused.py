"""The fused findBestPath (planners/dwa/fused.py) against the critic list's general path.

The built-in critic list runs in one kernel call; any other list, or ``fused=False``, through
score_samples. On random costmaps, states, flags and parameters both must give the same
samples, statuses, reasons, raw terms and totals (bit for bit, NaN where the same), rollouts,
decision and state after the cycle, and the stop-rotate checks that read the last grids after
it. The plain sequential reference (tests/reference/dwa.py) is checked against the planner in
tests/test_dwa_kernels.py; the walk's Manhattan shortcut for single-seed searches against the
plain breadth-first search (tests/reference/grids.py) here.
"""

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from dwatune.footprint import Footprint
from dwatune.planners.base import PlannerConfig
from dwatune.planners.dwa import DWAParams, DWAPlanner
from dwatune.planners.dwa.critics import DWA_CRITICS
from dwatune.planners.dwa.critics.map_grid import _monotone_kernel
from dwatune.planners.dwa.critics.oscillation import ONLY_FLAGS
from dwatune.planners.shared.bfs import LazyGrids
from dwatune.planners.shared.plan import plan_key
from dwatune.types import Costmap, Decision, PlannerInput, SampleStatus
from tests.reference import grids as ref_grids

pytestmark = pytest.mark.kernels

SIZE, RES, ORIGIN = 40, 0.1, -2.0
FOOTPRINTS = (
    Footprint.build([[-0.25, -0.2], [-0.25, 0.2], [0.25, 0.2], [0.25, -0.2]]),
    Footprint.build(None, robot_radius=0.18),
)


@st.composite
def cases(draw):
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))
    data = np.zeros((SIZE, SIZE), dtype=np.uint8)
    for _ in range(draw(st.integers(0, 14))):
        x, y = rng.integers(0, SIZE, 2)
        r = rng.integers(0, 4)
        data[max(0, y - r) : y + r + 1, max(0, x - r) : x + r + 1] = rng.choice(
            [60, 140, 200, 253, 254, 255]
        )
    pose = (draw(st.floats(-1.9, 1.9)), draw(st.floats(-1.9, 1.9)), draw(st.floats(-3.2, 3.2)))
    heading = draw(st.floats(-math.pi, math.pi))
    t = np.arange(0.0, draw(st.floats(0.05, 2.5)), 0.1)
    plan = np.stack(
        [pose[0] + t * math.cos(heading), pose[1] + t * math.sin(heading), np.zeros_like(t)], 1
    )
    params = replace(
        DWAParams(),
        vx_samples=draw(st.integers(0, 4)),
        vy_samples=draw(st.integers(1, 4)),
        vth_samples=draw(st.integers(1, 7)),
        use_dwa=draw(st.booleans()),
        sim_time=draw(st.sampled_from([0.0, 0.6, 1.2])),
        sim_granularity=draw(st.sampled_from([0.05, 0.1])),
        angular_sim_granularity=draw(st.sampled_from([0.1, 0.3])),
        min_vel_x=draw(st.sampled_from([0.0, -0.2])),
        max_vel_y=draw(st.sampled_from([0.0, 0.1])),
        min_vel_y=draw(st.sampled_from([0.0, -0.1])),
        max_vel_trans=draw(st.sampled_from([0.55, 0.3, 0.25])),
        min_vel_trans=draw(st.sampled_from([0.1, -1.0])),
        min_vel_theta=draw(st.sampled_from([0.4, -1.0])),
        occdist_scale=draw(st.sampled_from([0.01, 0.0, 2.0])),
        path_distance_bias=draw(st.sampled_from([0.6, 0.0])),
        goal_distance_bias=draw(st.sampled_from([0.8, 0.0])),
        twirling_scale=draw(st.sampled_from([0.0, 0.5])),
        forward_point_distance=draw(st.sampled_from([0.325, 0.0, 1.0])),
        scaling_speed=draw(st.sampled_from([0.25, 0.55])),
        sum_scores=draw(st.booleans()),
        prune_plan=draw(st.booleans()),
    )
    vel = (draw(st.floats(-0.2, 0.6)), draw(st.floats(-0.1, 0.1)), draw(st.floats(-4.0, 4.0)))
    flags = {f: draw(st.booleans()) for f in ONLY_FLAGS} if draw(st.booleans()) else {}
    footprint = draw(st.sampled_from(FOOTPRINTS))
    return data, pose, plan, params, vel, flags, footprint


def _planners(params, footprint, flags, inp):
    config = PlannerConfig(params, footprint, 20.0)
    fast = DWAPlanner(config, keep_rollouts=True)
    general = DWAPlanner(config, keep_rollouts=True, fused=False)
    assert fast._static is not None
    assert general._static is None
    for planner in (fast, general):
        state = planner.get_state()
        state["oscillation"]["flags"].update(flags)
        state["plan_key"] = plan_key(inp)  # not a new plan: the flags stay
        planner.set_state(state)
    return fast, general


def _same(a: Decision, b: Decision) -> None:
    assert (a.status, a.mode) == (b.status, b.mode)
    np.testing.assert_array_equal(a.command, b.command)
    np.testing.assert_array_equal(a.cost, b.cost)
    if a.samples is None or b.samples is None:
        assert a.samples is b.samples
        return
    s, r = a.samples, b.samples
    for name in ("vx", "vy", "omega", "status", "reason", "terms", "total", "term_scales"):
        np.testing.assert_array_equal(getattr(s, name), getattr(r, name), err_msg=name)
        assert getattr(s, name).dtype == getattr(r, name).dtype, name
    assert (s.chosen, s.term_names, s.reason_names) == (r.chosen, r.term_names, r.reason_names)
    np.testing.assert_array_equal(s.chosen_rollout, r.chosen_rollout)
    assert (s.rollouts is None) == (r.rollouts is None)
    for x, y in zip(s.rollouts or (), r.rollouts or (), strict=True):
        np.testing.assert_array_equal(x, y)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cases())
def test_the_fused_cycle_is_the_general_one(case) -> None:
    data, pose, plan, params, vel, flags, footprint = case
    inp = PlannerInput(Costmap(data, RES, ORIGIN, ORIGIN), np.array(pose), np.array(vel), plan)
    fast, general = _planners(params, footprint, flags, inp)
    _same(fast.plan(inp), general.plan(inp))
    assert fast.get_state() == general.get_state()
    # the next cycle from where the chosen command leads, and a stop-rotate check on the grids
    # of this one (the goal under the robot)
    moved = PlannerInput(
        inp.costmap, np.array(pose) + np.array([0.02, -0.01, 0.05]), inp.velocity, plan
    )
    _same(fast.plan(moved), general.plan(moved))
    assert fast.get_state() == general.get_state()
    here = replace(inp, plan=np.array([[pose[0], pose[1], pose[2] + 1.0]]))
    _same(fast.plan(here), general.plan(here))


def test_the_fused_cycle_reports_collisions_off_map_and_no_path_as_the_list_does() -> None:
    data = np.zeros((SIZE, SIZE), dtype=np.uint8)
    data[:, 28] = 254  # a wall at x = 0.8, crossed by the plan
    data[10:14, 18:22] = 255
    t = np.arange(0.0, 2.0, 0.1)
    plan = np.stack([-0.5 + t, np.zeros_like(t), np.zeros_like(t)], 1)
    params = replace(
        DWAParams(), vx_samples=5, vy_samples=3, vth_samples=9, max_vel_x=1.0, max_vel_trans=1.0
    )
    seen = set()
    blind = replace(params, occdist_scale=0.0)  # off the map before any footprint check
    for p, pose, vel in (
        (params, (0.3, 0.0, 0.0), (0.8, 0.0, 0.0)),
        (blind, (1.7, 1.7, 0.8), (0.5, 0.1, 0.0)),
    ):
        inp = PlannerInput(Costmap(data, RES, ORIGIN, ORIGIN), np.array(pose), np.array(vel), plan)
        fast, general = _planners(p, FOOTPRINTS[0], {"rot_neg_only": True}, inp)
        a = fast.plan(inp)
        _same(a, general.plan(inp))
        assert a.samples is not None
        seen |= {SampleStatus(int(v)) for v in np.unique(a.samples.status)}
    assert {SampleStatus.COLLISION, SampleStatus.OFF_MAP, SampleStatus.OSCILLATION} <= seen


@settings(max_examples=30, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cases(), st.integers(0, 2**32 - 1))
def test_tables_kept_between_cycles_follow_a_costmap_changed_in_place(case, seed) -> None:
    # The fused planner keeps what it derives from a costmap (search flags, block maxima) while
    # the cells stay the same: a costmap whose cells change in place must not be read stale.
    data, pose, plan, params, vel, flags, footprint = case
    inp = PlannerInput(
        Costmap(data.copy(), RES, ORIGIN, ORIGIN), np.array(pose), np.array(vel), plan
    )
    fast, general = _planners(params, footprint, flags, inp)
    _same(fast.plan(inp), general.plan(inp))
    rng = np.random.default_rng(seed)
    x, y = rng.integers(0, SIZE, 2)
    inp.costmap.data[max(0, y - 3) : y + 4, max(0, x - 3) : x + 4] = rng.choice([0, 200, 254])
    _same(fast.plan(inp), general.plan(inp))
    assert fast.get_state() == general.get_state()


def test_a_plugin_list_or_a_reordered_one_takes_the_general_path() -> None:
    config = PlannerConfig(DWAParams(), FOOTPRINTS[0], 20.0)
    assert DWAPlanner(config)._static is not None
    assert DWAPlanner(config, critics=list(DWA_CRITICS))._static is not None
    assert DWAPlanner(config, critics=DWA_CRITICS[::-1])._static is None
    assert DWAPlanner(config, critics=DWA_CRITICS[:-1])._static is None


@settings(max_examples=40, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(0.0, 0.5))
def test_a_staircase_of_free_cells_gives_the_manhattan_distance(seed, density) -> None:
    rng = np.random.default_rng(seed)
    size_y, size_x = rng.integers(1, 25, 2)
    data = np.where(rng.random((size_y, size_x)) < density, 254, 0).astype(np.uint8)
    sx, sy = int(rng.integers(0, size_x)), int(rng.integers(0, size_y))
    grids = LazyGrids.search(data >= 253, [np.array([[sx, sy]])])
    width = size_x + 2
    x0, x1 = sorted([*rng.integers(0, size_x, 2).tolist(), sx])[::2]
    y0, y1 = sorted([*rng.integers(0, size_y, 2).tolist(), sy])[::2]
    box = np.array([x0 + 1, y0 + 1, x1 + 1, y1 + 1], dtype=np.int64)
    out = np.zeros(grids.flags.shape[1], dtype=np.bool_)
    _monotone_kernel(grids.flags[0], width, (sy + 1) * width + sx + 1, box, out)
    expected = ref_grids.bfs(data, np.array([[sx, sy]]))
    known = out.reshape(size_y + 2, size_x + 2)[1:-1, 1:-1]
    assert not known[:y0].any()
    assert not known[y1 + 1 :].any()
    assert not known[:, :x0].any()
    assert not known[:, x1 + 1 :].any()
    ys, xs = np.nonzero(known)
    np.testing.assert_array_equal(expected[ys, xs], np.abs(xs - sx) + np.abs(ys - sy))
    # every free cell of the box that the Manhattan distance reaches is found
    for y in range(y0, y1 + 1):
        for x in range(x0, x1 + 1):
            staircase = expected[y, x] == abs(x - sx) + abs(y - sy) and data[y, x] < 253
            inside = all(
                data[yy, xx] < 253 or (xx, yy) == (sx, sy)
                for yy in range(min(y, sy), max(y, sy) + 1)
                for xx in range(min(x, sx), max(x, sx) + 1)
            )
            if inside:
                assert known[y, x]
            if known[y, x]:
                assert staircase or (x, y) == (sx, sy)
